// The command performer: a robot's action runs as a program of its own, one process group per
// step, without a shell unless the template asks for one (`sh -c '...'`).
//
//   --exec 'move r * *=./drive.sh {1} {2}'
//
// Left of the first `=`: a capability pattern; right: the command, split into words as a shell
// would (single and double quotes group, a backslash escapes), each word expanded: {0} the action
// name, {N} its N-th argument (from 1), {run} the run id, {step} the step id. The command's
// environment adds PAREX_RUN, PAREX_STEP, PAREX_ACTION, PAREX_ARGS (the arguments, space
// separated), PAREX_DURATION (the planned duration, plan seconds), PAREX_TIME_SCALE (wall
// seconds per plan second) and PAREX_AGENT.
//
// The command reports on its standard output: a line `progress 0.42` is the step's progress (0
// to 1), `message TEXT` its message; other lines are logged. Exit 0: the step SUCCEEDED; another
// exit code or a signal: FAILED, with the code and the end of its standard error. A command that
// cannot be started (not found, not executable) fails its step with the reason; the agent goes on.
// Cancel: SIGTERM to the group, SIGKILL after the grace; the step is CANCELLED once the group is gone.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "parex/agents/agent.hpp"

namespace parex::agents {

struct CommandRule {
  bus::Capability pattern;        // the steps it runs
  std::vector<std::string> words;  // the command template, one word each
  std::string spec;               // as written, for messages
};

// Parses 'PATTERN=COMMAND'. Throws std::invalid_argument naming what is wrong (no `=`, an empty
// pattern or command, an unclosed quote, an unknown {placeholder} or an argument index the
// pattern does not have).
CommandRule parse_command_rule(const std::string& spec);

// The command's words for a call: every placeholder replaced.
std::vector<std::string> expand_command(const CommandRule& rule, const bus::Call& call);

struct CommandOptions {
  std::string agent_id;
  double time_scale = 1.0;                     // wall seconds per plan second (PAREX_TIME_SCALE)
  std::chrono::milliseconds cancel_grace{5000};  // SIGTERM, then SIGKILL after this
  std::size_t stderr_tail = 400;               // bytes of the standard error kept for a failure's message
};

// A factory that runs the first rule matching a call as a command, and any other call with
// `otherwise` (the simulator, say; empty: such a call cannot happen, the agent only bids on what
// its capabilities match).
PerformerFactory command_performers(std::vector<CommandRule> rules, CommandOptions options, PerformerFactory otherwise = {});

}  // namespace parex::agents

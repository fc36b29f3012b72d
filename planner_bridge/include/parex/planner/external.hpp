// External planners as parex-plan solve runs them: a planner binary with its usual command line
// (popf, optic, tfd, lpg, fd) or any command template, in a temporary directory of its own, the
// time limit enforced on its whole process group, and its plan read from what it printed or
// wrote with the plan parsers of core/pddl. Its exit code and the tail of its standard error are
// reported, never swallowed.
#pragma once

#include <chrono>
#include <functional>
#include <string>

namespace parex::planner {

struct ExternalPlanner {
  std::string name;      // popf, optic, tfd, lpg, fd, or cmd
  std::string command;   // a shell command; {domain} {problem} {plan} are replaced by quoted paths
  bool plan_from_file = false;  // the plan is in {plan} (or the last {plan}.N); otherwise on stdout
};

// "popf" | "optic" | "tfd" | "lpg" | "fd" (the binary on PATH, or `binary` when given), or
// "cmd:TEMPLATE" (the plan read from {plan} when the template names it, else from stdout).
// Throws std::invalid_argument for anything else.
ExternalPlanner external_planner(const std::string& spec, const std::string& binary = "");

struct ExternalOutcome {
  enum class Kind { plan, no_plan, timed_out, failed };
  Kind kind = Kind::failed;
  std::string plan;          // the plan's lines (timed, sequential or PlanSys2 form), when kind == plan
  int exit_code = -1;        // the planner's, -1 when it was killed
  std::string stderr_tail;   // its last lines of standard error
  double seconds = 0.0;
  std::string message;       // for a user: what happened
};

// Runs the planner on the two files. `progress`, if set, is called about once a second with the
// seconds elapsed (a terminal shows them).
ExternalOutcome run_external(const ExternalPlanner& planner, const std::string& domain, const std::string& problem,
                             std::chrono::milliseconds timeout, const std::function<void(double)>& progress = {});

// The plan in a planner's output: the last block of lines that read as plan steps (POPF and
// OPTIC print improving plans one after another), LPG's "[D:d; C:c]" durations made "[d]".
// Empty when there is none.
std::string extract_plan(const std::string& output);

}  // namespace parex::planner

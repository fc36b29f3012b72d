// Vendor-neutral value types of the parex wire contract (idl/parex.idl), one per topic.
// The backends convert these to and from the generated Fast DDS and Cyclone DDS types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "parex/bus/version.hpp"

namespace parex::bus {

// Every id field (run, call, agent, action names) is bounded on the wire: string<64>.
inline constexpr std::size_t kIdMax = 64;
inline constexpr std::size_t kVersionMax = 16;  // parex_version: string<16>

// reserve: the auction's winner holds the step (it counts in its backlog) until `start`.
enum class CallKind : std::int32_t { call_for_bids = 0, assign = 1, cancel = 2, reserve = 3, start = 4 };

enum class ActionState : std::int32_t {
  pending = 0,
  bidding = 1,
  assigned = 2,
  running = 3,
  succeeded = 4,
  failed = 5,
  cancelled = 6,
};

enum class AgentState : std::int32_t { idle = 0, busy = 1, offline = 2 };

enum class PlanState : std::int32_t { pending = 0, running = 1, succeeded = 2, failed = 3, cancelled = 4 };

// parex/call: executor -> agents. Call for bids, assignment to one agent, or cancel.
struct Call {
  std::string run_id;
  std::int32_t step_id = 0;
  std::string call_id;
  CallKind kind = CallKind::call_for_bids;
  std::string action;
  std::vector<std::string> args;
  double expected_duration = 0.0;
  std::string target_agent;  // the agent addressed: always for assign / reserve / start / cancel; a call for bids has it only when written to that agent's channel

  bool operator==(const Call&) const = default;
};

// parex/bid: agent -> executor. The cost is the agent's ETA for the call.
struct Bid {
  std::string run_id;
  std::int32_t step_id = 0;
  std::string call_id;
  std::string agent_id;
  double cost = 0.0;

  bool operator==(const Bid&) const = default;
};

// parex/calls: executor -> one agent, in its channel: the calls it has for the agent at one
// moment, in the order written.
inline constexpr std::size_t kBatchMax = 1000;  // calls in a CallBatch, bids in a BidBatch
struct CallBatch {
  std::string run_id;
  std::string target_agent;
  std::vector<Call> calls;

  bool operator==(const CallBatch&) const = default;
};

// One bid of a BidBatch.
struct BidItem {
  std::int32_t step_id = 0;
  std::string call_id;
  double cost = 0.0;

  bool operator==(const BidItem&) const = default;
};

// parex/bids: agent -> executor: its bids on the calls of one batch (one run).
struct BidBatch {
  std::string run_id;
  std::string agent_id;
  std::vector<BidItem> bids;

  bool operator==(const BidBatch&) const = default;
};

// parex/status, keyed by (run_id, step_id): the state of one plan step.
struct ActionStatus {
  std::string run_id;
  std::int32_t step_id = 0;
  std::string call_id;
  ActionState state = ActionState::pending;
  std::string agent_id;
  double progress = 0.0;
  double start_time = 0.0;  // wall seconds since the epoch; 0 when unknown
  double end_time = 0.0;
  double work_time = 0.0;  // wall seconds the agent worked on it (final samples); 0 before
  std::string message;
  std::string action;  // the ground action, "(move robot1 kitchen table_a)"; empty when the writer did not say

  bool operator==(const ActionStatus&) const = default;
};

// One thing an agent can do: an action name and one pattern per argument ("*" = any).
struct Capability {
  std::string action;
  std::vector<std::string> arg_patterns;

  bool operator==(const Capability&) const = default;
};

// parex/agent, keyed by agent_id, with a liveliness lease.
struct AgentInfo {
  std::string agent_id;
  std::vector<Capability> capabilities;
  AgentState state = AgentState::idle;
  std::string run_id;  // current work, empty when idle
  std::int32_t current_step = -1;
  std::int32_t concurrency = 1;  // steps it runs at once
  std::string parex_version = kParexVersion;  // of the writer (at most 16 bytes)

  bool operator==(const AgentInfo&) const = default;
};

// parex/plan, keyed by run_id: a plan run's state and progress.
struct PlanStatus {
  std::string run_id;
  PlanState state = PlanState::pending;
  std::int32_t steps_total = 0;
  std::int32_t steps_running = 0;
  std::int32_t steps_succeeded = 0;
  std::int32_t steps_failed = 0;
  double start_time = 0.0;
  double end_time = 0.0;
  std::string message;

  bool operator==(const PlanStatus&) const = default;
};

// A failed run that was planned again names the run that continues it at the end of its final
// message: "...; replanned as run ID".
inline constexpr const char* kReplannedAs = "; replanned as run ";
inline std::string replanned_as(const PlanStatus& status) {
  const std::string marker = kReplannedAs;
  const auto at = status.message.rfind(marker);
  return at == std::string::npos ? std::string() : status.message.substr(at + marker.size());
}

// Plan texts in a PlanRequest: each at most this many bytes on the wire.
inline constexpr std::size_t kTextMax = 4194304;

// parex/request: a client asks a daemon to run a plan. Re-sent with the same request_id
// until a reply comes; the daemon runs a request once, whatever is repeated.
struct PlanRequest {
  std::string request_id;
  std::string daemon;
  std::string client;
  std::string domain_name, domain;
  std::string problem_name, problem;
  std::string plan_name, plan;
  std::string mode;     // empty = bt
  std::string builder;  // empty = compact
  double time_scale = 0.0;  // 0 = the daemon's default
  double deadline = 0.0;    // wall seconds since the epoch; 0 = none
  bool concurrent = false;  // may run beside other runs

  bool operator==(const PlanRequest&) const = default;
};

// parex/reply, keyed by request_id: the answer to a PlanRequest or a RunControl.
struct RequestReply {
  std::string request_id;
  std::string daemon;
  bool accepted = false;
  std::string run_id;
  std::string message;  // a rejection's located error

  bool operator==(const RequestReply&) const = default;
};

// cancel: stop the run; goal: plan the run again for a new goal (`text`), the steps under way
// adopted by the new plan.
enum class ControlCommand : std::int32_t { cancel = 0, goal = 1 };

// parex/control: a client's command for one run.
struct RunControl {
  std::string request_id;
  std::string daemon;
  std::string run_id;
  ControlCommand command = ControlCommand::cancel;
  std::string text;  // goal: the new goal, "(and (served t4) ...)"

  bool operator==(const RunControl&) const = default;
};

// parex/daemon, keyed by name, with a liveliness lease: a serving executor.
struct DaemonInfo {
  std::string name;
  std::string host;
  std::int32_t pid = 0;
  std::int32_t max_runs = 1;
  std::vector<std::string> running;
  std::vector<std::string> queued;
  std::int32_t runs_finished = 0;
  double started = 0.0;
  std::string parex_version = kParexVersion;  // of the writer (at most 16 bytes)

  bool operator==(const DaemonInfo&) const = default;
};

struct FluentValue {
  std::string name;
  double value = 0.0;

  bool operator==(const FluentValue&) const = default;
};

// parex/facts, keyed by run_id: the run's knowledge base after its latest happening.
struct KnowledgeState {
  std::string run_id;
  std::int32_t happenings = 0;
  double plan_time = 0.0;
  std::vector<std::string> facts;
  std::vector<FluentValue> fluents;

  bool operator==(const KnowledgeState&) const = default;
};

// True when the capability covers the ground action: same name, same arity, and each
// pattern "*" or equal to the argument.
bool matches(const Capability& capability, const std::string& action, const std::vector<std::string>& args);
// "move robot1 * *" -> {move, [robot1, *, *]}; throws std::invalid_argument when empty.
Capability parse_capability(const std::string& pattern);
std::string to_string(const Capability& capability);
// The ground action a call is for, as plans and ActionStatus::action write it: "(move r a b)".
std::string action_text(const Call& call);

const char* to_string(CallKind kind);
const char* to_string(ActionState state);
const char* to_string(AgentState state);
const char* to_string(PlanState state);

// True when `next` may replace `current` for one step: action states only move forward.
bool is_forward(ActionState current, ActionState next);
bool is_terminal(ActionState state);

// A peer (`who`: "agent robot1", "daemon kitchen") announced `theirs` as its parex_version: a
// warning that names both releases when it is not this one's, empty when they agree. Releases
// may differ on the wire, so a fleet should run one.
std::string version_mismatch(const std::string& who, const std::string& theirs);

// The message of the ASSIGNED sample the executor writes when it awards a step. An agent's own
// ASSIGNED, its acknowledgement, says "" or "reserved"; the award is never an acknowledgement.
inline constexpr const char* kAwarded = "awarded";
// The message of an agent's ASSIGNED for a step it holds (won ahead, not started). After the
// executor's start call such a sample is from before it: the start is acknowledged by ASSIGNED
// "" (queued behind other work) or RUNNING.
inline constexpr const char* kReserved = "reserved";

}  // namespace parex::bus

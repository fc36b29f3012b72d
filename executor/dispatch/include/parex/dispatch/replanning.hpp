// Replanning around a failed step, for parex-executor and its daemon alike: a run whose step
// failed ends (what runs on other robots finishes first), the state it left is planned again
// to the original goal without the step that failed, and the new plan runs under a new run id
// that names the old one — in the trace, on parex/plan — at most max_replans times.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "parex/dispatch/plan_run.hpp"
#include "parex/planner/replan.hpp"

namespace parex::dispatch {

struct ReplanPolicy {
  std::string planner;  // builtin, popf, optic, tfd, lpg, fd or cmd:TEMPLATE; empty: a failure ends the run
  std::string planner_path;
  int max_replans = 3;
  std::chrono::milliseconds timeout{std::chrono::seconds(60)};
  bool enabled() const { return !planner.empty(); }
};

// A new goal for the run under way (parex-ctl goal): a goal formula, and why (for the trace).
struct GoalChange {
  std::string goal;
  std::string why;
};

struct ReplanHooks {
  std::function<void(const PlanRunOutcome&)> on_run_end;  // after each run, before deciding on a replan
  std::function<void(const std::string&)> on_note;        // "replanning from ...", "replanned: ...", why not
  // Before the new run starts: its id, the one it continues, its plan and the plan's graph.
  std::function<void(const std::string& next, const std::string& previous, const pddl::LoadedPlan&, const graph::PlanGraph&)> on_new_run;
  // After each run: a new goal asked for meanwhile (the run ended by a handover, see
  // DdsDispatcher::interrupt), planned for from where the run left the world, the steps under way
  // adopted; nullopt: none. `close`: when there is none, the request ends here: no goal may be
  // accepted any more (atomically with the answer). Called on the run's thread.
  std::function<std::optional<GoalChange>(bool close)> take_goal;
  // Whether a new goal waits (asked while the last run was being replanned: the next run then
  // hands over at once).
  std::function<bool()> goal_pending;
};

struct ReplannedRun {
  PlanRunOutcome outcome;         // the last run's
  std::vector<std::string> runs;  // every run id, the first one first
};

// The trace line that links a failed run to the run that continues it:
// {"event":"replan","run":OLD,"next":NEW,"step":FAILED,"t":PLAN_TIME,"message":...}.
// With `adopted`: the steps of the failed run the new one took over, as (old step, new step).
// `goal`: the new goal the next run plans for (a goal change), empty for a replan after a failure.
std::string replan_trace_line(const std::string& run, const std::string& next, int step, double t, const std::string& message,
                              const std::vector<std::pair<int, int>>& adopted = {}, const std::string& goal = "");

// Whether `goal` is a goal formula of `plan`'s problem: empty, or the error located in the goal
// text ("goal:1:COL: error: ...").
std::string goal_error(const pddl::LoadedPlan& plan, const std::string& domain_path, const std::string& domain_text, const std::string& goal);

// What the planner is asked after `result` failed in `plan`, the run having ended at plan time
// `now` in `state`: the original goal from there, the steps it started and never ended undone,
// the ground actions in `avoid` (the failed ones so far) kept out; `can_run`, when set, what a
// live agent can do. `attempt`: 0 for the first replan of a chain. `adopt`: the run ended with
// steps still running (bt::RunOptions::leave_running), which the new plan is to adopt; those
// `can_adopt` refuses (no agent goes on with them) are taken as interrupted instead.
planner::ReplanRequest replan_request(const pddl::LoadedPlan& plan, const bt::RunResult& result, const pddl::KnowledgeBase& state,
                                      double now, const std::vector<std::string>& avoid, const ReplanPolicy& policy,
                                      const std::string& domain_path, const std::string& domain_text, int attempt, bool adopt = false,
                                      const std::function<bool(int step)>& can_adopt = {});

// Whether a replan with this planner can adopt the steps under way (the embedded planner's
// states hold actions under way; an external planner's problem cannot say them).
inline bool adopts_running(const ReplanPolicy& policy) { return policy.planner == "builtin"; }

// Asks the planner; a planner that throws is a failed replan, its message the reason.
planner::ReplanResult plan_again(const planner::ReplanRequest& q);
// Loads the plan `p` made for `q` into `plan` and builds its graph into `graph` (the old graph
// is released first: it refers to the plan it replaces). Empty, or why the new plan does not load.
std::string load_replanned(const planner::ReplanRequest& q, const planner::ReplanResult& p, const std::string& domain_path,
                           const std::string& domain_text, std::optional<pddl::LoadedPlan>& plan, std::optional<graph::PlanGraph>& graph);

// Runs the plan; with the policy enabled, a failed step leads to replanning as above. `options`
// are the dispatcher's for each new run (its run_id is replaced). A run cancelled through
// settings.cancel_requested is not replanned.
ReplannedRun run_with_replanning(DdsDispatcher& dispatcher, const pddl::LoadedPlan& loaded, const graph::PlanGraph& graph,
                                 PlanRunSettings settings, const DispatchOptions& options, const std::string& domain_path,
                                 const std::string& domain_text, const ReplanPolicy& policy, const ReplanHooks& hooks = {});

}  // namespace parex::dispatch

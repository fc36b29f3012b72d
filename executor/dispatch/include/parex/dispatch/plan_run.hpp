// One plan run over DDS, as both the one-shot executor and the daemon run it: the runtime
// driven by a DdsDispatcher, the run's progress published on parex/plan, its knowledge base
// on parex/facts after every happening, and its trace written line by line.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "parex/bt/runtime.hpp"
#include "parex/bt/trace.hpp"
#include "parex/bus/bus.hpp"
#include "parex/dispatch/dds_dispatcher.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"

namespace parex::dispatch {

struct PlanRunSettings {
  std::string run_id;
  // mode, builder, overrun and the resume lists; run_plan sets on_trace and on_progress.
  bt::RunOptions run;
  bool announce_steps = true;  // false when resuming: the steps' samples are already out
  std::ostream* trace = nullptr;
  bus::Writer<bus::PlanStatus>* plans = nullptr;       // required
  bus::Writer<bus::KnowledgeState>* facts = nullptr;   // optional
  // A knowledge base of more than `facts_small` facts goes out at most once per `facts_period`
  // (and always at the end): each sample carries every true fact, so one per instant made a
  // long run's cost grow with the square of its length. Smaller ones go out when the
  // dispatcher is next idle (the instants of a burst in one sample), and at least every 100 ms.
  std::chrono::milliseconds facts_period{100};
  int facts_small = 2000;
  // Set (from any thread) before interrupting the dispatcher: the run then ends CANCELLED.
  const std::atomic<bool>* cancel_requested = nullptr;
  // Called on the run's thread after each event, with the run's counts and the plan time.
  std::function<void(const bus::PlanStatus&, double)> on_progress;
  // Called on the run's thread after each event with every step's record (monitors: Groot2).
  std::function<void(const std::vector<bt::StepRecord>&, double now)> on_steps;
  // Called once, when the first step is handed to the dispatcher (for latency figures).
  std::function<void()> on_first_dispatch;
  // A replan: the run this one continues (its plan status says so while it runs).
  std::string replans;
  std::string replan_reason;
  // A failed run's final status is not published but left in PlanRunOutcome::status for the
  // caller, who may plan again first (a client waiting must not take the failure as the end).
  bool defer_failed_status = false;
};

struct PlanRunOutcome {
  bt::RunResult result;
  bt::RunMetrics metrics;
  bus::PlanStatus status;  // the final one, as published
  pddl::KnowledgeBase knowledge;  // the state the run left (a replan starts from it)
  double plan_time = 0.0;         // the plan clock when the run ended
};

PlanRunOutcome run_plan(DdsDispatcher& dispatcher, const pddl::LoadedPlan& loaded, const graph::PlanGraph& graph,
                        const PlanRunSettings& settings);

// The knowledge base as parex/facts carries it: true facts as text, defined fluents.
bus::KnowledgeState knowledge_state(const std::string& run_id, const pddl::Task& task, const pddl::KnowledgeBase& kb,
                                    int happenings, double plan_time);

double wall_seconds();  // since the epoch

}  // namespace parex::dispatch

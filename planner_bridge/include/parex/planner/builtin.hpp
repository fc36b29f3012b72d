// The embedded temporal planner (`parex-plan solve --planner builtin`).
//
// Grounding with static-fact and relaxed-reachability pruning; forward greedy best-first search
// over snap-action states (a state holds the facts, the fluents and the actions under way with
// the time each one ends; a successor starts an action now or lets time pass to the next END or
// timed literal), with an FF relaxed-plan heuristic and helpful actions in a second open list.
// Happenings are 0.001 apart, every over-all condition is checked at every happening while its
// action runs, so an action that must run inside another (required concurrency) is found by the
// search itself. The step sequence found is then scheduled as early as the plan's causal and
// threat order allows (the planning graph of core/graph), and the result is checked with the
// code of `parex-plan check`; a plan that does not check is never returned.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "parex/pddl/task.hpp"

namespace parex::planner {

struct SearchProgress {
  std::size_t expanded = 0;
  std::size_t generated = 0;
  double best_h = 0.0;  // the smallest heuristic value seen
  double seconds = 0.0;
};

struct BuiltinOptions {
  std::chrono::milliseconds timeout{60000};
  std::size_t max_states = 4'000'000;   // states kept; the search stops with "out of memory budget" past it
  std::size_t memory_mb = 2048;         // bound on the states' memory, whichever comes first
  double separation = 0.001;            // between happenings (plan seconds)
  bool reschedule = true;               // schedule the steps as early as the planning graph allows
  // After the first plan: branch and bound on the makespan for at most this many states
  // expanded (a count, not a time, so that one input gives one plan; the timeout still ends it);
  // 0 returns the first plan.
  std::size_t improve_states = 100000;
  // Its passes, one per weight, in this order, each with an equal share of the states and the
  // best makespan found so far as its bound: each orders states by time passed + weight x the
  // bound on the time left. Different weights find different plans (SciRoc with two robots:
  // 41.010 with 2, 36.011 with 1.5, both at 300,000 states); the shortest of all is kept.
  std::vector<double> improve_weights{2.0};
  // Then the plan itself: local search over its steps for at most this many neighbours checked
  // (a step left out; a run of one object's steps given to another object of its type, repaired
  // where it does not fit), each scheduled on its planning graph; 0: none.
  std::size_t polish_evaluations = 20000;
  // temporal: the relaxed plan of a temporal relaxation (each fact's achiever the earliest in
  // time: idle robots before busy ones); ff: FF's layered relaxed plan, time ignored.
  enum class Heuristic { temporal, ff };
  Heuristic heuristic = Heuristic::temporal;
  std::function<void(const SearchProgress&)> progress;  // about once a second
  std::vector<std::string> avoid;  // ground actions left out, "(move r depot home)": what failed when a run replans
  // Actions under way when the plan begins (a replan that adopts the steps a run left running):
  // the task's initial state is the world before their STARTs; the search begins with their
  // START effects applied and each running until start + duration, and the plan lists them at
  // their start (before 0, so `parex-plan check` replays their effects, not their conditions).
  struct UnderWay {
    std::string action;  // "(move r a b)"
    double start = 0.0;  // < 0: plan seconds before the new plan's zero
    double duration = 0.0;
  };
  std::vector<UnderWay> under_way;
  // When set, ground actions it refuses are left out too: what no live agent can do.
  std::function<bool(const std::string& action, const std::vector<std::string>& args)> can_run;
};

struct BuiltinOutcome {
  enum class Kind { plan, unsolvable, timed_out, out_of_memory, unsupported };
  Kind kind = Kind::unsolvable;
  std::string plan;     // timed plan lines, "0.000: (move r a b) [2.000]"
  std::string message;  // for a user; located (file:line:col) when a feature is refused
  SearchProgress stats;
  std::size_t ground_actions = 0;
  double makespan = 0.0;
  double search_makespan = 0.0;  // before rescheduling
  int plans_found = 0;           // the first and each better one the improving phase found
  bool proven_best = false;      // the improving phase ran out of states (best in its model of time)
  // How good the plan is: a lower bound on any plan's makespan (the temporal relaxation's
  // critical path from the initial state: deletes ignored, each action at its duration), the
  // first plan's makespan (rescheduled, as the plan printed), and when the first and the best
  // plan were found (seconds from the start of the search).
  double lower_bound = 0.0;
  double first_makespan = 0.0;
  double first_seconds = 0.0;
  double best_seconds = 0.0;
  std::size_t polish_evaluations = 0;  // neighbours the plan-space search checked
  int polish_improvements = 0;         // changes it kept
};

// The task is not changed except for interning the atoms of the actions it grounds.
BuiltinOutcome solve_builtin(pddl::Task& task, const BuiltinOptions& options = {});

}  // namespace parex::planner

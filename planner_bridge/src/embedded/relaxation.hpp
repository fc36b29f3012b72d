// The relaxed task (deletes ignored): one relaxed action per ground action, its START and END
// together, the derived rules as actions of no cost, and FF's relaxed plan over it.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "common.hpp"

namespace parex::planner::embedded {

struct RelaxedAction {
  std::vector<FactId> pre;
  std::vector<FactId> add;
};

// Derived rules as relaxed actions that cost nothing: one per alternative of a rule's body (an
// exists or an or), needing that alternative's required facts and adding the rule's head.
std::vector<RelaxedAction> relaxed_rules(const pddl::Task& task);

struct HeuristicResult {
  double h = std::numeric_limits<double>::infinity();
  std::vector<int> helpful;  // ground actions of the relaxed plan that can start now
};

// Scratch of extract_relaxed_plan, kept between calls.
struct PlanScratch {
  std::vector<char> seen, marked, used_extra;
  std::vector<FactId> open;
};

// A relaxed plan, extracted backwards from `goal`: achiever[f] is -1 (true now), -2 - i (extra
// source i: a running action's END, worth half an action) or an action, whose `pre(a)` become
// subgoals. Its size, and its actions for which `now(a)` holds (helpful). Actions from `counted`
// on are derived rules: they cost nothing and are never helpful.
template <class Pre, class Now>
HeuristicResult extract_relaxed_plan(const std::vector<FactId>& goal, const std::vector<int>& achiever, std::size_t actions,
                                     std::size_t counted, std::size_t extras, PlanScratch& w, Pre pre, Now now) {
  HeuristicResult r;
  w.seen.assign(achiever.size(), 0);
  w.marked.assign(actions, 0);
  w.used_extra.assign(extras, 0);
  w.open.assign(goal.begin(), goal.end());
  double h = 0.0;
  while (!w.open.empty()) {
    const FactId f = w.open.back();
    w.open.pop_back();
    if (w.seen[static_cast<std::size_t>(f)]) continue;
    w.seen[static_cast<std::size_t>(f)] = 1;
    const int a = achiever[static_cast<std::size_t>(f)];
    if (a == -1) continue;  // true now
    if (a <= -2) {
      auto& u = w.used_extra[static_cast<std::size_t>(-2 - a)];
      if (!u) h += 0.5;
      u = 1;
      continue;
    }
    if (w.marked[static_cast<std::size_t>(a)]) continue;
    w.marked[static_cast<std::size_t>(a)] = 1;
    if (static_cast<std::size_t>(a) < counted) {
      h += 1.0;
      if (now(a)) r.helpful.push_back(a);
    }
    for (FactId p : pre(a)) w.open.push_back(p);
  }
  r.h = h;
  return r;
}

struct Heuristic {
  int facts = 0;
  std::vector<RelaxedAction> actions;           // by ground action, then the derived rules
  std::size_t ground = 0;                        // how many are ground actions
  std::vector<std::vector<int>> by_pre;          // fact -> actions needing it
  std::vector<FactId> goal;
  bool goal_possible = true;

  // scratch
  std::vector<int> fact_layer, fact_achiever, unsat, act_layer;
  PlanScratch scratch;

  using Result = HeuristicResult;

  // `extra`: facts the running actions' ENDs and the pending literals add (cost 0.5 each source).
  Result evaluate(const KnowledgeBase& kb, const std::vector<std::vector<FactId>>& extra);
};

}  // namespace parex::planner::embedded

// Derived rules as relaxed actions, and FF's layered relaxed plan (Heuristic::evaluate).
#include "relaxation.hpp"

#include <algorithm>

#include "grounding.hpp"

namespace parex::planner::embedded {

std::vector<RelaxedAction> relaxed_rules(const pddl::Task& task) {
  std::vector<RelaxedAction> out;
  const auto& rules = task.derived_rules();
  if (!rules) return out;
  for (const auto& r : rules->rules) {
    std::vector<const GroundCondition*> alternatives;
    if (r.body.kind == GroundCondition::Kind::or_) {
      for (const auto& ch : r.body.children) alternatives.push_back(&ch);
    } else {
      alternatives.push_back(&r.body);
    }
    for (const GroundCondition* alt : alternatives) {
      RelaxedAction ra;
      if (!required_facts(*alt, ra.pre)) continue;
      std::sort(ra.pre.begin(), ra.pre.end());
      ra.pre.erase(std::unique(ra.pre.begin(), ra.pre.end()), ra.pre.end());
      ra.add = {r.head};
      out.push_back(std::move(ra));
    }
  }
  return out;
}

Heuristic::Result Heuristic::evaluate(const KnowledgeBase& kb, const std::vector<std::vector<FactId>>& extra) {
  Result r;
  if (!goal_possible) return r;
  const int n = static_cast<int>(actions.size());
  fact_layer.assign(static_cast<std::size_t>(facts), -1);
  fact_achiever.assign(static_cast<std::size_t>(facts), -1);
  act_layer.assign(static_cast<std::size_t>(n), -1);
  unsat.resize(static_cast<std::size_t>(n));
  std::vector<FactId> frontier;
  const auto& bits = kb.fact_bits();
  for (int f = 0; f < facts && static_cast<std::size_t>(f) < bits.size(); ++f) {
    if (bits[static_cast<std::size_t>(f)]) {
      fact_layer[static_cast<std::size_t>(f)] = 0;
      frontier.push_back(f);
    }
  }
  std::vector<int> ready;
  for (int a = 0; a < n; ++a) {
    unsat[static_cast<std::size_t>(a)] = static_cast<int>(actions[static_cast<std::size_t>(a)].pre.size());
    if (unsat[static_cast<std::size_t>(a)] == 0) ready.push_back(a);
  }
  for (FactId f : frontier)
    for (int a : by_pre[static_cast<std::size_t>(f)])
      if (--unsat[static_cast<std::size_t>(a)] == 0) ready.push_back(a);
  auto goal_reached = [&] {
    return std::all_of(goal.begin(), goal.end(), [&](FactId g) { return fact_layer[static_cast<std::size_t>(g)] >= 0; });
  };
  int layer = 0;
  while (!goal_reached()) {
    if (ready.empty() && (layer > 0 || extra.empty())) return r;  // a dead end: the goal is out of reach even relaxed
    std::vector<FactId> next;
    if (layer == 0) {
      // What the running actions' ENDs and the pending literals add comes at layer 1, after
      // what can start now: a relaxed plan prefers an idle robot to one that is busy.
      for (std::size_t i = 0; i < extra.size(); ++i) {
        for (FactId f : extra[i]) {
          if (f < 0 || f >= facts || fact_layer[static_cast<std::size_t>(f)] >= 0) continue;
          fact_layer[static_cast<std::size_t>(f)] = 1;
          fact_achiever[static_cast<std::size_t>(f)] = -2 - static_cast<int>(i);
          next.push_back(f);
        }
      }
    }
    for (int a : ready) {
      act_layer[static_cast<std::size_t>(a)] = layer;
      for (FactId f : actions[static_cast<std::size_t>(a)].add) {
        if (fact_layer[static_cast<std::size_t>(f)] >= 0) continue;
        fact_layer[static_cast<std::size_t>(f)] = layer + 1;
        fact_achiever[static_cast<std::size_t>(f)] = a;
        next.push_back(f);
      }
    }
    ready.clear();
    for (FactId f : next)
      for (int a : by_pre[static_cast<std::size_t>(f)])
        if (--unsat[static_cast<std::size_t>(a)] == 0) ready.push_back(a);
    ++layer;
  }
  return extract_relaxed_plan(goal, fact_achiever, actions.size(), ground, extra.size(), scratch,
                              [&](int a) -> const std::vector<FactId>& { return actions[static_cast<std::size_t>(a)].pre; },
                              [&](int a) { return act_layer[static_cast<std::size_t>(a)] == 0; });
}

}  // namespace parex::planner::embedded

// Grounding, and relaxed reachability from the initial state and the timed literals.
#include "grounding.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_set>

#include "relaxation.hpp"

namespace parex::planner::embedded {

namespace {

void effect_predicates(const pddl::Effect& e, std::set<std::string>& out) {
  if (e.kind == pddl::Effect::Kind::add || e.kind == pddl::Effect::Kind::del) out.insert(e.predicate);
  for (const auto& c : e.children) effect_predicates(c, out);
}

// Positive atoms and (in)equalities that every binding must satisfy: the top-level conjunction
// of an action's condition (timed parts included), where a static atom can be checked on the
// initial state as soon as its variables are bound.
void required_literals(const pddl::Condition& c, bool negated, std::vector<std::pair<const pddl::Condition*, bool>>& out) {
  using K = pddl::Condition::Kind;
  switch (c.kind) {
    case K::and_:
      if (!negated)
        for (const auto& ch : c.children) required_literals(ch, false, out);
      break;
    case K::timed: required_literals(c.children[0], negated, out); break;
    case K::not_: required_literals(c.children[0], !negated, out); break;
    case K::atom:
    case K::equals: out.emplace_back(&c, negated); break;
    default: break;
  }
}

struct Grounder {
  pddl::Task& task;
  std::set<std::string> fluent_predicates;  // changed by some effect or timed literal
  std::unordered_set<FactId> initial;
  std::vector<GroundAction> out;
  std::size_t limit;

  explicit Grounder(pddl::Task& t, std::size_t max_actions) : task(t), limit(max_actions) {
    for (const auto& a : task.domain().actions)
      if (a.effect) effect_predicates(*a.effect, fluent_predicates);
    for (const auto& til : task.problem().timed_literals) fluent_predicates.insert(til.atom.predicate);
    for (const auto& d : task.domain().derived) fluent_predicates.insert(d.head.name);  // they follow the others
    for (FactId f : task.initial_facts()) initial.insert(f);
  }

  // nullopt: not bound yet
  std::optional<pddl::ObjectId> value(const pddl::Term& t, const std::map<std::string, pddl::ObjectId>& env) const {
    if (!t.is_variable()) return task.find_object(t.name);
    auto it = env.find(t.name);
    if (it == env.end()) return std::nullopt;
    return it->second;
  }

  // false when a literal whose terms are all bound is false for every state
  bool consistent(const std::vector<std::pair<const pddl::Condition*, bool>>& lits, const std::map<std::string, pddl::ObjectId>& env) const {
    for (const auto& [c, negated] : lits) {
      std::vector<pddl::ObjectId> args;
      bool bound = true;
      for (const auto& t : c->args) {
        auto v = value(t, env);
        if (!v) {
          bound = false;
          break;
        }
        args.push_back(*v);
      }
      if (!bound) continue;
      if (c->kind == pddl::Condition::Kind::equals) {
        if ((args[0] == args[1]) == negated) return false;
        continue;
      }
      if (fluent_predicates.count(c->predicate)) continue;
      const auto f = task.find_fact(c->predicate, args);
      const bool truth = f && initial.count(*f);
      if (truth == negated) return false;
    }
    return true;
  }

  void ground_all() {
    for (const auto& action : task.domain().actions) {
      std::vector<std::pair<const pddl::Condition*, bool>> lits;
      if (action.condition) required_literals(*action.condition, false, lits);
      std::vector<std::vector<pddl::ObjectId>> domains;
      for (const auto& p : action.parameters) domains.push_back(task.objects_of_type(p.type));
      std::map<std::string, pddl::ObjectId> env;
      std::vector<pddl::ObjectId> args(action.parameters.size());
      bind(action, lits, domains, env, args, 0);
    }
  }

  void bind(const pddl::Action& action, const std::vector<std::pair<const pddl::Condition*, bool>>& lits,
            const std::vector<std::vector<pddl::ObjectId>>& domains, std::map<std::string, pddl::ObjectId>& env,
            std::vector<pddl::ObjectId>& args, std::size_t i) {
    if (out.size() >= limit) throw std::length_error("more than " + std::to_string(limit) + " ground actions");
    if (i == action.parameters.size()) {
      GroundAction g = task.ground(action, args);
      if (g.at_start.kind == GroundCondition::Kind::falsity || g.over_all.kind == GroundCondition::Kind::falsity ||
          g.at_end.kind == GroundCondition::Kind::falsity)
        return;
      out.push_back(std::move(g));
      return;
    }
    for (pddl::ObjectId o : domains[i]) {
      env[action.parameters[i].name] = o;
      args[i] = o;
      if (consistent(lits, env)) bind(action, lits, domains, env, args, i + 1);
    }
    env.erase(action.parameters[i].name);
  }
};

}  // namespace

std::vector<GroundAction> ground_all(pddl::Task& task, std::size_t max_actions) {
  Grounder grounder(task, max_actions);
  grounder.ground_all();
  return std::move(grounder.out);
}

// Facts a condition requires in every way it can hold (the top-level conjunction); false when it
// can never hold.
bool required_facts(const GroundCondition& c, std::vector<FactId>& out) {
  using K = GroundCondition::Kind;
  switch (c.kind) {
    case K::falsity: return false;
    case K::fact: out.push_back(c.fact); return true;
    case K::and_:
      for (const auto& ch : c.children)
        if (!required_facts(ch, out)) return false;
      return true;
    default: return true;  // not, or, comparisons: not used by the relaxation
  }
}

void effect_adds(const std::vector<GroundEffect>& effects, std::vector<FactId>& out) {
  for (const auto& e : effects)
    if (e.kind == GroundEffect::Kind::add) out.push_back(e.fact);  // conditional ones too: optimistic
}

// Relaxed reachability: the actions whose required facts can all become true when deletes are
// ignored (from the initial state and the timed literals, through the derived rules); the others
// can never start.
std::vector<GroundAction> reachable_actions(const pddl::Task& task, std::vector<GroundAction> actions) {
  std::vector<char> reached(static_cast<std::size_t>(task.fact_count()), 0);
  for (FactId f : task.initial_facts()) reached[static_cast<std::size_t>(f)] = 1;
  for (const auto& til : task.timed_facts())
    if (til.positive) reached[static_cast<std::size_t>(til.fact)] = 1;
  std::vector<std::vector<FactId>> pre(actions.size()), add(actions.size());
  std::vector<char> possible(actions.size(), 1), used(actions.size(), 0);
  for (std::size_t a = 0; a < actions.size(); ++a) {
    possible[a] = required_facts(actions[a].at_start, pre[a]) && required_facts(actions[a].over_all, pre[a]) &&
                  required_facts(actions[a].at_end, pre[a]);
    effect_adds(actions[a].start_effects, add[a]);
    effect_adds(actions[a].end_effects, add[a]);
    // a fact the action adds at its start may be what its END needs
    pre[a].erase(std::remove_if(pre[a].begin(), pre[a].end(), [&](FactId f) { return std::find(add[a].begin(), add[a].end(), f) != add[a].end(); }),
                 pre[a].end());
  }
  const std::vector<RelaxedAction> rules = relaxed_rules(task);
  for (const auto& r : rules) {
    pre.push_back(r.pre);
    add.push_back(r.add);
    possible.push_back(1);
    used.push_back(0);
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t a = 0; a < pre.size(); ++a) {
      if (used[a] || !possible[a]) continue;
      if (!std::all_of(pre[a].begin(), pre[a].end(), [&](FactId f) { return reached[static_cast<std::size_t>(f)] != 0; })) continue;
      used[a] = 1;
      changed = true;
      for (FactId f : add[a]) reached[static_cast<std::size_t>(f)] = 1;
    }
  }
  std::vector<GroundAction> out;
  for (std::size_t a = 0; a < actions.size(); ++a)
    if (used[a]) out.push_back(std::move(actions[a]));
  return out;
}

}  // namespace parex::planner::embedded

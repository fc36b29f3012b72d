// Derived predicates (PDDL 2.2 axioms): stratified by how their bodies read each other, and
// grounded for every binding of their parameters. The knowledge base evaluates them.
#include <algorithm>
#include <set>

#include "parex/pddl/task.hpp"
#include "task_detail.hpp"

namespace parex::pddl {

using detail::error_at;

namespace {

struct Dependency {
  std::string on;
  bool negated = false;
};

// The derived predicates a body reads, with whether the read is under a negation.
void dependencies(const Condition& c, bool negated, const std::set<std::string>& derived, std::vector<Dependency>& out) {
  using K = Condition::Kind;
  switch (c.kind) {
    case K::atom:
      if (derived.count(c.predicate)) out.push_back({c.predicate, negated});
      return;
    case K::not_: dependencies(c.children[0], !negated, derived, out); return;
    case K::imply:
      dependencies(c.children[0], !negated, derived, out);
      dependencies(c.children[1], negated, derived, out);
      return;
    default:
      for (const auto& ch : c.children) dependencies(ch, negated, derived, out);
  }
}

}  // namespace

bool Task::is_derived_predicate(const std::string& name) const {
  return std::any_of(domain_.derived.begin(), domain_.derived.end(), [&](const DerivedPredicate& d) { return d.head.name == name; });
}

// Names of the derived predicates by stratum: a predicate is in a stratum at least as high as
// every derived predicate its body reads, and higher than every one it reads under `not`.
std::vector<std::vector<std::string>> Task::derived_strata() const {
  std::set<std::string> names;
  for (const auto& d : domain_.derived) names.insert(d.head.name);
  std::map<std::string, std::size_t> stratum;
  std::vector<std::pair<const DerivedPredicate*, Dependency>> edges;
  for (const auto& d : domain_.derived) {
    stratum[d.head.name] = 0;
    std::vector<Dependency> deps;
    dependencies(d.body, false, names, deps);
    for (auto& dep : deps) edges.emplace_back(&d, std::move(dep));
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [d, dep] : edges) {
      const std::size_t need = stratum[dep.on] + (dep.negated ? 1 : 0);
      std::size_t& s = stratum[d->head.name];
      if (s >= need) continue;
      s = need;
      changed = true;
      if (s > names.size()) {
        error_at(d->loc, "derived predicate '" + d->head.name + "' depends on itself through a negation ('" + dep.on +
                             "' under 'not'), so its rules have no stratification");
      }
    }
  }
  std::vector<std::vector<std::string>> out;
  for (const auto& [name, s] : stratum) {
    if (out.size() <= s) out.resize(s + 1);
    out[s].push_back(name);
  }
  return out;
}

void Task::build_derived() {
  if (domain_.derived.empty()) return;
  auto rules = std::make_shared<DerivedRules>();
  for (const auto& names : derived_strata()) {
    for (const auto& d : domain_.derived) {
      if (std::find(names.begin(), names.end(), d.head.name) == names.end()) continue;
      for_each_binding(d.head.parameters, {}, 0, [&](const Env& env) {
        std::vector<ObjectId> args;
        for (const auto& p : d.head.parameters) args.push_back(env.at(p.name));
        DerivedRule r;
        r.head = fact_id(d.head.name, args);
        r.body = ground_condition(d.body, env, TimeSpec::none, TimeSpec::none);
        if (r.body.kind != GroundCondition::Kind::falsity) rules->rules.push_back(std::move(r));
      });
    }
    rules->stratum_end.push_back(rules->rules.size());
  }
  const auto facts = static_cast<std::size_t>(fact_count());
  rules->is_head.assign(facts, 0);
  rules->by_head.assign(facts, {});
  for (std::size_t i = 0; i < rules->rules.size(); ++i) {
    const auto h = static_cast<std::size_t>(rules->rules[i].head);
    rules->is_head[h] = 1;
    rules->by_head[h].push_back(i);
  }
  // Heads with no rule left (every body false) are derived facts too: never true.
  for (const auto& d : domain_.derived) {
    for_each_binding(d.head.parameters, {}, 0, [&](const Env& env) {
      std::vector<ObjectId> args;
      for (const auto& p : d.head.parameters) args.push_back(env.at(p.name));
      if (auto f = find_fact(d.head.name, args); f && static_cast<std::size_t>(*f) < facts) rules->is_head[static_cast<std::size_t>(*f)] = 1;
    });
  }
  derived_ = std::move(rules);
}

}  // namespace parex::pddl

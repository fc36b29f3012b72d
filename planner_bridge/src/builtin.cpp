// The embedded temporal planner: grounding, relaxed reachability, snap-action greedy
// best-first search with the FF heuristic and helpful actions, rescheduling on the planning
// graph, and a check of the result. See builtin.hpp.
#include "parex/planner/builtin.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <queue>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/grounded_plan.hpp"
#include "parex/pddl/knowledge_base.hpp"
#include "parex/pddl/plan.hpp"
#include "parex/pddl/validator.hpp"

namespace parex::planner {

namespace {

using Clock = std::chrono::steady_clock;
using pddl::FactId;
using pddl::GroundAction;
using pddl::GroundCondition;
using pddl::GroundEffect;
using pddl::KnowledgeBase;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Grounding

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

struct RelaxedAction {
  std::vector<FactId> pre;
  std::vector<FactId> add;
};

// Derived rules as relaxed actions that cost nothing: one per alternative of a rule's body (an
// exists or an or), needing that alternative's required facts and adding the rule's head.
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

// ---------------------------------------------------------------------------------------------
// The relaxed task: one relaxed action per ground action (its START and END together), and
// relaxed "ENDs" of running actions and pending timed literals, which cost half an action.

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
  Result evaluate(const KnowledgeBase& kb, const std::vector<std::vector<FactId>>& extra) {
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
};

// ---------------------------------------------------------------------------------------------
// Search

struct Running {
  int action = 0;
  double start = 0.0;
  double duration = 0.0;
  double end() const { return start + duration; }
};

struct State {
  KnowledgeBase kb;
  std::vector<Running> running;  // by end time
  std::size_t tils_done = 0;     // timed literals applied (in time order)
  double last = -std::numeric_limits<double>::infinity();  // time of the latest happening
};

struct Happening {
  enum class Kind { start, end, til, none } kind = Kind::none;
  int action = -1;
  double time = 0.0;
  double duration = 0.0;
};

struct Node {
  State state;
  int parent = -1;
  Happening how;
  double h = 0.0;
  double f = 0.0;  // the improving phase: the makespan bound
  std::vector<int> helpful;  // its relaxed plan's actions applicable in the relaxed state
};

std::size_t hash_state(const State& s, bool with_time) {
  std::size_t h = 1469598103934665603ull;
  auto mix = [&](std::size_t v) { h = (h ^ v) * 1099511628211ull; };
  const auto& f = s.kb.fact_bits();
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f[i]) mix(i + 1);
  for (double v : s.kb.fluent_bits()) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    mix(b);
  }
  for (const auto& r : s.running) {
    mix(static_cast<std::size_t>(r.action) * 31 + 7);
    const double left = r.end() - (std::isfinite(s.last) ? s.last : 0.0);
    mix(static_cast<std::size_t>(std::llround(left * 1e6)));
  }
  mix(s.tils_done);
  if (with_time) mix(static_cast<std::size_t>(std::llround((std::isfinite(s.last) ? s.last : -1.0) * 1e6)));
  return h;
}

bool same_facts(const std::vector<char>& a, const std::vector<char>& b) {
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const char x = i < a.size() ? a[i] : 0, y = i < b.size() ? b[i] : 0;
    if (x != y) return false;
  }
  return true;
}

bool same_state(const State& a, const State& b, bool with_time) {
  if (a.tils_done != b.tils_done || a.running.size() != b.running.size()) return false;
  if (!same_facts(a.kb.fact_bits(), b.kb.fact_bits())) return false;
  const auto& fa = a.kb.fluent_bits();
  const auto& fb = b.kb.fluent_bits();
  if (fa.size() != fb.size() || (fa.size() && std::memcmp(fa.data(), fb.data(), fa.size() * sizeof(double)) != 0)) return false;
  const double la = std::isfinite(a.last) ? a.last : 0.0, lb = std::isfinite(b.last) ? b.last : 0.0;
  for (std::size_t i = 0; i < a.running.size(); ++i) {
    if (a.running[i].action != b.running[i].action) return false;
    if (std::abs((a.running[i].end() - la) - (b.running[i].end() - lb)) > 1e-6) return false;
  }
  if (with_time && std::abs(la - lb) > 1e-6) return false;
  return true;
}

class Search {
 public:
  struct Step {
    int action;
    double start;
    double duration;
  };

  Search(pddl::Task& task, std::vector<GroundAction> actions, const BuiltinOptions& options)
      : task_(task), actions_(std::move(actions)), options_(options) {
    eps_ = options.separation;
    tils_ = task.timed_facts();
    std::stable_sort(tils_.begin(), tils_.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
    with_time_ = !tils_.empty();
    heur_.facts = task.fact_count();
    heur_.by_pre.assign(static_cast<std::size_t>(heur_.facts), {});
    for (std::size_t a = 0; a < actions_.size(); ++a) {
      const auto& g = actions_[a];
      RelaxedAction ra;
      std::vector<FactId> start_adds;
      effect_adds(g.start_effects, start_adds);
      std::vector<FactId> pre;
      required_facts(g.at_start, ra.pre);
      required_facts(g.over_all, pre);
      required_facts(g.at_end, pre);
      for (FactId f : pre)
        if (std::find(start_adds.begin(), start_adds.end(), f) == start_adds.end()) ra.pre.push_back(f);
      std::sort(ra.pre.begin(), ra.pre.end());
      ra.pre.erase(std::unique(ra.pre.begin(), ra.pre.end()), ra.pre.end());
      ra.add = start_adds;
      effect_adds(g.end_effects, ra.add);
      for (FactId f : ra.pre) heur_.by_pre[static_cast<std::size_t>(f)].push_back(static_cast<int>(a));
      heur_.actions.push_back(std::move(ra));
      end_adds_.emplace_back();
      effect_adds(g.end_effects, end_adds_.back());
      // The temporal relaxation (time_estimate).
      std::vector<FactId> ps, pe;
      required_facts(g.at_start, ps);
      required_facts(g.over_all, ps);
      required_facts(g.at_end, pe);
      auto own = [&](FactId f) { return std::find(start_adds.begin(), start_adds.end(), f) != start_adds.end(); };
      ps.erase(std::remove_if(ps.begin(), ps.end(), own), ps.end());
      pe.erase(std::remove_if(pe.begin(), pe.end(), own), pe.end());
      std::vector<FactId> all(ps);
      all.insert(all.end(), pe.begin(), pe.end());
      std::sort(all.begin(), all.end());
      all.erase(std::unique(all.begin(), all.end()), all.end());
      tpre_start_.push_back(std::move(ps));
      tpre_end_.push_back(std::move(pe));
      tpre_all_.push_back(std::move(all));
      tstart_add_.push_back(start_adds);
    }
    // Derived rules: relaxed actions of no cost and no duration, after the ground actions.
    heur_.ground = actions_.size();
    for (auto& r : relaxed_rules(task)) {
      for (FactId f : r.pre) heur_.by_pre[static_cast<std::size_t>(f)].push_back(static_cast<int>(heur_.actions.size()));
      tpre_start_.push_back(r.pre);
      tpre_end_.emplace_back();
      tpre_all_.push_back(r.pre);
      tstart_add_.push_back(r.add);
      end_adds_.emplace_back();
      heur_.actions.push_back(std::move(r));
    }
    tby_pre_.assign(static_cast<std::size_t>(heur_.facts), {});
    for (std::size_t a = 0; a < tpre_all_.size(); ++a)
      for (FactId f : tpre_all_[a]) tby_pre_[static_cast<std::size_t>(f)].push_back(static_cast<int>(a));
    {
      const KnowledgeBase init(task);
      for (const auto& g : actions_) {
        const double d = duration_of(g, init);
        dur_.push_back(std::isnan(d) ? 0.0 : d);
      }
      dur_.resize(tpre_all_.size(), 0.0);
    }
    heur_.goal_possible = required_facts(task.goal(), heur_.goal);
    std::sort(heur_.goal.begin(), heur_.goal.end());
    heur_.goal.erase(std::unique(heur_.goal.begin(), heur_.goal.end()), heur_.goal.end());
    state_bytes_ = static_cast<std::size_t>(task.fact_count()) + static_cast<std::size_t>(task.fluent_count()) * 8 + 160;
  }

  BuiltinOutcome run() {
    BuiltinOutcome out;
    out.ground_actions = actions_.size();
    t0_ = Clock::now();
    const std::size_t max_nodes = std::min(options_.max_states, options_.memory_mb * 1024 * 1024 / std::max<std::size_t>(state_bytes_, 1));
    // The temporal heuristic first (it plans for makespan); should it run out of time or memory,
    // FF's layered one (it scales further on some domains) with what is left. Each try gets half.
    std::vector<BuiltinOptions::Heuristic> tries{options_.heuristic};
    if (options_.heuristic == BuiltinOptions::Heuristic::temporal) tries.push_back(BuiltinOptions::Heuristic::ff);
    bool out_of_memory = false;
    for (std::size_t i = 0; i < tries.size(); ++i) {
      heuristic_ = tries[i];
      const bool last = i + 1 == tries.size();
      const auto until = last ? t0_ + options_.timeout : t0_ + options_.timeout / 2;
      const std::size_t nodes = last ? max_nodes : max_nodes / 2;
      reset();
      State init;
      init.kb = KnowledgeBase(task_);
      auto r0 = evaluate(init);
      if (!std::isfinite(r0.h)) {
        out.kind = BuiltinOutcome::Kind::unsolvable;
        out.message = "the goal is unreachable, even when deletes are ignored";
        return out;
      }
      best_h_ = r0.h;
      if (is_goal(init)) {
        out.kind = BuiltinOutcome::Kind::plan;  // the empty plan
        out.stats = stats();
        return out;
      }
      add(std::move(init), -1, {}, r0);
      int goal = -1;
      const End e = greedy(until, nodes, goal);
      if (e == End::found) {
        out.kind = BuiltinOutcome::Kind::plan;
        extract(goal, out);
        candidates_.push_back(steps_);
        bound_ = nodes_[static_cast<std::size_t>(goal)].state.last;
        improve(max_nodes);
        out.stats = stats();
        return out;
      }
      if (e == End::exhausted) {
        out.kind = BuiltinOutcome::Kind::unsolvable;
        out.stats = stats();
        out.message = fmt::format(
            "every reachable state was explored ({} states; actions start only at the times other "
            "happenings occur, so a plan that needs a start at another time is out of this planner's reach)",
            nodes_.size());
        return out;
      }
      out_of_memory = e == End::memory;
    }
    out.stats = stats();
    if (out_of_memory) {
      out.kind = BuiltinOutcome::Kind::out_of_memory;
      out.message = fmt::format("the search kept {} states, its memory budget ({} MB), without reaching the goal", nodes_.size(),
                                options_.memory_mb);
    } else {
      out.kind = BuiltinOutcome::Kind::timed_out;
      out.message = fmt::format("no plan within {:.1f} s ({} states expanded, best heuristic {:.1f})",
                                std::chrono::duration<double>(options_.timeout).count(), expanded_, best_h_);
    }
    return out;
  }

 private:
  enum class End { found, exhausted, timeout, memory };

  void reset() {
    nodes_.clear();
    seen_.clear();
    closed_.clear();
    open_all_ = {};
    open_pref_ = {};
    pref_turns_ = 0;
    best_h_ = std::numeric_limits<double>::infinity();
  }

  // Greedy best-first until a goal (its node in `goal`), the open lists run dry, `until`, or
  // `max_nodes` states kept.
  End greedy(Clock::time_point until, std::size_t max_nodes, int& goal) {
    auto last_report = Clock::now();
    while (!open_all_.empty() || !open_pref_.empty()) {
      const auto now = Clock::now();
      if (now >= until) return End::timeout;
      if (options_.progress && now - last_report >= std::chrono::seconds(1)) {
        options_.progress(stats());
        last_report = now;
      }
      // Alternate the lists; the preferred one gets more turns after progress (FD's boost).
      bool from_pref = !open_pref_.empty() && (open_all_.empty() || pref_turns_ > 0 || (turn_++ % 2 == 0));
      if (pref_turns_ > 0) --pref_turns_;
      auto& q = from_pref ? open_pref_ : open_all_;
      const int n = q.top().node;
      q.pop();
      if (closed_[static_cast<std::size_t>(n)]) continue;
      closed_[static_cast<std::size_t>(n)] = 1;
      ++expanded_;
      if (nodes_.size() >= max_nodes) return End::memory;
      if (int g = expand(n); g >= 0) {
        goal = g;
        return End::found;
      }
    }
    return End::exhausted;
  }

  struct QueueEntry {
    double h;   // greedy: the relaxed plan's size; improving: the makespan bound
    double h2;  // improving: the relaxed plan's size
    std::size_t order;
    int node;
    bool operator<(const QueueEntry& o) const { return h != o.h ? h > o.h : h2 != o.h2 ? h2 > o.h2 : order > o.order; }
  };

  // A lower bound on the makespan of any plan through this state (deletes ignored, every action
  // at its initial-state duration): facts reached in time order from what holds now, what the
  // running actions' ENDs and the pending literals add at their times, each action starting once
  // its start and over-all conditions are reached and adding at its START and its END.
  //
  // The same pass gives the heuristic (temporal_ff): each fact's achiever is the one that reaches
  // it first in time, so a relaxed plan prefers an idle robot to a busy one, as POPF's temporal
  // relaxed planning graph does.
  double time_estimate(const State& s) {
    const double now = std::isfinite(s.last) ? s.last : 0.0;
    const double inf = std::numeric_limits<double>::infinity();
    ft_.assign(static_cast<std::size_t>(heur_.facts), inf);
    fach_.assign(static_cast<std::size_t>(heur_.facts), -1);
    ast_.assign(tpre_all_.size(), inf);
    auto& heap = heap_;
    heap = {};
    auto relax = [&](FactId f, double t, int achiever) {
      if (t < ft_[static_cast<std::size_t>(f)]) {
        ft_[static_cast<std::size_t>(f)] = t;
        fach_[static_cast<std::size_t>(f)] = achiever;
        heap.emplace(t, f);
      }
    };
    const auto& bits = s.kb.fact_bits();
    for (std::size_t f = 0; f < bits.size() && f < ft_.size(); ++f)
      if (bits[f]) relax(static_cast<FactId>(f), now, -1);
    double last_end = now;
    for (std::size_t i = 0; i < s.running.size(); ++i) {
      const auto& r = s.running[i];
      last_end = std::max(last_end, r.end());
      for (FactId f : end_adds_[static_cast<std::size_t>(r.action)]) relax(f, r.end(), -2 - static_cast<int>(i));
    }
    for (std::size_t i = s.tils_done; i < tils_.size(); ++i)
      if (tils_[i].positive) relax(tils_[i].fact, tils_[i].time, -1);
    auto fire = [&](std::size_t a) {
      double st = now;
      for (FactId p : tpre_start_[a]) st = std::max(st, ft_[static_cast<std::size_t>(p)]);
      double en = st + dur_[a];
      for (FactId p : tpre_end_[a]) en = std::max(en, ft_[static_cast<std::size_t>(p)]);
      ast_[a] = st;
      for (FactId f : tstart_add_[a]) relax(f, st, static_cast<int>(a));
      for (FactId f : end_adds_[a]) relax(f, en, static_cast<int>(a));
    };
    tunsat_.resize(tpre_all_.size());
    for (std::size_t a = 0; a < tpre_all_.size(); ++a) {
      tunsat_[a] = static_cast<int>(tpre_all_[a].size());
      if (tunsat_[a] == 0) fire(a);
    }
    while (!heap.empty()) {
      const auto [t, f] = heap.top();
      heap.pop();
      if (t > ft_[static_cast<std::size_t>(f)]) continue;
      for (int a : tby_pre_[static_cast<std::size_t>(f)])
        if (--tunsat_[static_cast<std::size_t>(a)] == 0) fire(static_cast<std::size_t>(a));
    }
    double g = last_end;
    for (FactId f : heur_.goal) g = std::max(g, ft_[static_cast<std::size_t>(f)]);
    return g;
  }

  // The relaxed plan of time_estimate's pass, extracted backwards from the goal: its size (a
  // running action whose END it uses counts one half), and its actions that can start now.
  Heuristic::Result temporal_ff(const State& s, double* bound) {
    Heuristic::Result r;
    const double b = time_estimate(s);
    if (bound) *bound = b;
    if (!std::isfinite(b) || !heur_.goal_possible) return r;
    const double now = std::isfinite(s.last) ? s.last : 0.0;
    return extract_relaxed_plan(heur_.goal, fach_, tpre_all_.size(), actions_.size(), s.running.size(), scratch_,
                                [&](int a) -> const std::vector<FactId>& { return tpre_all_[static_cast<std::size_t>(a)]; },
                                [&](int a) { return ast_[static_cast<std::size_t>(a)] <= now + 1e-9; });
  }

  SearchProgress stats() const {
    return {expanded_, nodes_.size(), best_h_, std::chrono::duration<double>(Clock::now() - t0_).count()};
  }

  Heuristic::Result evaluate(const State& s, double* bound = nullptr) {
    if (heuristic_ == BuiltinOptions::Heuristic::temporal) return temporal_ff(s, bound);
    if (bound) *bound = time_estimate(s);
    std::vector<std::vector<FactId>> extra;
    for (const auto& r : s.running) extra.push_back(end_adds_[static_cast<std::size_t>(r.action)]);
    for (std::size_t i = s.tils_done; i < tils_.size(); ++i)
      if (tils_[i].positive) extra.push_back({tils_[i].fact});
    return heur_.evaluate(s.kb, extra);
  }

  double next_event(const State& s) const {
    double t = std::numeric_limits<double>::infinity();
    if (!s.running.empty()) t = s.running.front().end();
    if (s.tils_done < tils_.size()) t = std::min(t, tils_[s.tils_done].time);
    return t;
  }

  bool invariants_hold(const State& s, int except = -1) const {
    for (const auto& r : s.running) {
      if (r.action == except) continue;
      if (!s.kb.holds(actions_[static_cast<std::size_t>(r.action)].over_all, r.duration)) return false;
    }
    return true;
  }

  // The duration this planner gives an action in a state: the fixed one, else the smallest the
  // constraints allow (the largest when there is only an upper bound). NaN when none fits.
  double duration_of(const GroundAction& g, const KnowledgeBase& kb) const {
    if (g.duration.empty()) return 0.0;
    double lo = 0.0, hi = std::numeric_limits<double>::infinity();
    bool has_lo = false;
    for (const auto& d : g.duration) {
      const double v = kb.evaluate(d.value);
      if (std::isnan(v)) return kNaN;
      switch (d.op) {
        case pddl::Comparison::eq: lo = std::max(lo, v), hi = std::min(hi, v), has_lo = true; break;
        case pddl::Comparison::ge: lo = std::max(lo, v), has_lo = true; break;
        case pddl::Comparison::gt: lo = std::max(lo, v + eps_), has_lo = true; break;
        case pddl::Comparison::le: hi = std::min(hi, v); break;
        case pddl::Comparison::lt: hi = std::min(hi, v - eps_); break;
      }
    }
    const double d = has_lo ? lo : hi;
    if (!std::isfinite(d) || d > hi + 1e-9 || d < lo - 1e-9) return kNaN;
    return d;
  }

  // Adds a node unless an equal state was seen; returns whether it was added.
  bool add(State s, int parent, Happening how, const Heuristic::Result& r, bool preferred = false, double f = 0.0) {
    const std::size_t key = hash_state(s, with_time_);
    auto& bucket = seen_[key];
    for (int other : bucket)
      if (same_state(nodes_[static_cast<std::size_t>(other)].state, s, with_time_)) return false;
    const int id = static_cast<int>(nodes_.size());
    bucket.push_back(id);
    nodes_.push_back(Node{std::move(s), parent, how, r.h, f, r.helpful});
    closed_.push_back(0);
    if (improving_) {
      // Weighted on time: what has passed plus w times the bound of what is left.
      const double now = std::isfinite(nodes_.back().state.last) ? nodes_.back().state.last : 0.0;
      open_all_.push({now + options_.improve_weight * (f - now), r.h, order_++, id});
      return true;
    }
    open_all_.push({r.h, 0.0, order_++, id});
    if (preferred) open_pref_.push({r.h, 0.0, order_++, id});
    if (r.h < best_h_) {
      best_h_ = r.h;
      pref_turns_ += 1000;
    }
    return true;
  }

  bool is_goal(const State& s) const { return s.running.empty() && s.kb.holds(task_.goal()); }

  // Returns the id of a goal node among the successors, or -1.
  int expand(int n) {
    const State s = nodes_[static_cast<std::size_t>(n)].state;  // nodes_ grows below
    std::vector<char> helpful(actions_.size(), 0);
    for (int a : nodes_[static_cast<std::size_t>(n)].helpful) helpful[static_cast<std::size_t>(a)] = 1;
    std::vector<int>().swap(nodes_[static_cast<std::size_t>(n)].helpful);  // not needed again
    const double t = std::isfinite(s.last) ? s.last + eps_ : 0.0;
    const double next = next_event(s);
    std::vector<char> running(actions_.size(), 0);
    for (const auto& r : s.running) running[static_cast<std::size_t>(r.action)] = 1;
    // Start an action now.
    if (t <= next - eps_ + 1e-9) {
      for (std::size_t a = 0; a < actions_.size(); ++a) {
        if (running[a]) continue;
        const GroundAction& g = actions_[a];
        const double d = duration_of(g, s.kb);
        if (std::isnan(d)) continue;
        if (!s.kb.holds(g.at_start, d)) continue;
        // A durative action of duration 0 starts and ends at one instant, as an instantaneous one.
        const bool durative = !g.duration.empty() && d >= eps_;
        if (!g.duration.empty() && d > 1e-9 && d < eps_) continue;  // shorter than the separation
        if (durative) {
          // Its END must not fall within a separation of another scheduled event.
          const double end = t + d;
          bool clash = false;
          for (const auto& r : s.running) clash = clash || std::abs(r.end() - end) < eps_ - 1e-9;
          for (std::size_t i = s.tils_done; i < tils_.size() && !clash; ++i) clash = std::abs(tils_[i].time - end) < eps_ - 1e-9;
          if (clash) continue;
        }
        State c = s;
        c.kb.apply(g.start_effects, d);
        c.last = t;
        if (durative) {
          if (!c.kb.holds(g.over_all, d)) continue;
          Running r{static_cast<int>(a), t, d};
          c.running.insert(std::upper_bound(c.running.begin(), c.running.end(), r, [](const Running& x, const Running& y) { return x.end() < y.end(); }), r);
          if (!invariants_hold(c)) continue;
        } else {
          if (!g.duration.empty()) {
            if (!c.kb.holds(g.at_end, d)) continue;
            c.kb.apply(g.end_effects, d);
          }
          if (!invariants_hold(c)) continue;
        }
        if (int g2 = consider(std::move(c), n, {Happening::Kind::start, static_cast<int>(a), t, d}, helpful[a] != 0); g2 >= 0) return g2;
      }
    }
    // Or let time pass to the next event: a timed literal, or the first END.
    if (std::isfinite(next)) {
      const bool til_first = s.tils_done < tils_.size() && (s.running.empty() || tils_[s.tils_done].time <= s.running.front().end());
      if (next >= (std::isfinite(s.last) ? s.last + eps_ - 1e-9 : -std::numeric_limits<double>::infinity())) {
        State c = s;
        c.last = next;
        Happening how;
        bool ok = true;
        if (til_first) {
          while (c.tils_done < tils_.size() && std::abs(tils_[c.tils_done].time - next) < 1e-9) {
            c.kb.set(tils_[c.tils_done].fact, tils_[c.tils_done].positive);
            c.kb.derive();
            ++c.tils_done;
          }
          how = {Happening::Kind::til, -1, next, 0.0};
          ok = invariants_hold(c);
        } else {
          const Running r = c.running.front();
          const GroundAction& g = actions_[static_cast<std::size_t>(r.action)];
          ok = c.kb.holds(g.at_end, r.duration);
          if (ok) {
            c.running.erase(c.running.begin());
            c.kb.apply(g.end_effects, r.duration);
            ok = invariants_hold(c);
          }
          how = {Happening::Kind::end, r.action, next, r.duration};
        }
        if (ok) {
          if (int g2 = consider(std::move(c), n, how, true); g2 >= 0) return g2;
        }
      }
    }
    return -1;
  }

  int consider(State c, int parent, Happening how, bool preferred) {
    const bool goal = is_goal(c);
    double f = 0.0;
    if (improving_) {
    }
    double est = 0.0;
    auto r = goal ? Heuristic::Result{0.0, {}} : evaluate(c, &est);
    if (improving_) {
      f = goal ? c.last : est;
      if (!(f < bound_ - 1e-6)) return -1;  // cannot beat the best plan found
    }
    if (!std::isfinite(r.h)) return -1;
    if (!add(std::move(c), parent, how, r, preferred, f)) return -1;
    if (!goal) return -1;
    const int id = static_cast<int>(nodes_.size()) - 1;
    if (improving_) {
      // A better plan: kept, and the bound tightens; the search goes on.
      bound_ = nodes_.back().state.last;
      BuiltinOutcome scratch;
      extract(id, scratch);
      candidates_.push_back(steps_);
      return -1;
    }
    return id;
  }

  // Branch and bound after the first plan, for at most options_.improve_states: best-first on the
  // makespan bound of time_estimate (ties: the relaxed plan's size), every state that cannot beat
  // the best plan found pruned. Each better plan found is kept (candidates_).
  void improve(std::size_t max_nodes) {
    const auto until = t0_ + options_.timeout;
    if (options_.improve_states == 0) return;
    const std::size_t stop = expanded_ + options_.improve_states;
    reset();
    improving_ = true;
    State init;
    init.kb = KnowledgeBase(task_);
    const auto r0 = evaluate(init);
    add(std::move(init), -1, {}, r0, false, 0.0);
    auto last_report = Clock::now();
    while (!open_all_.empty() && nodes_.size() < max_nodes) {
      const auto now = Clock::now();
      if (now >= until || expanded_ >= stop) return;
      if (options_.progress && now - last_report >= std::chrono::seconds(1)) {
        options_.progress(stats());
        last_report = now;
      }
      const QueueEntry e = open_all_.top();
      open_all_.pop();
      if (closed_[static_cast<std::size_t>(e.node)] || !(nodes_[static_cast<std::size_t>(e.node)].f < bound_ - 1e-6)) continue;
      closed_[static_cast<std::size_t>(e.node)] = 1;
      ++expanded_;
      expand(e.node);
    }
    proven_ = open_all_.empty();
  }

 public:
  std::vector<std::vector<Step>> candidates_;  // plans found, each better than the one before
  bool proven_ = false;  // the improving phase ran out of states: no better plan in this model

 private:
  void extract(int goal, BuiltinOutcome& out) {
    std::vector<Happening> path;
    for (int n = goal; n >= 0; n = nodes_[static_cast<std::size_t>(n)].parent) {
      if (nodes_[static_cast<std::size_t>(n)].how.kind == Happening::Kind::start) path.push_back(nodes_[static_cast<std::size_t>(n)].how);
    }
    std::reverse(path.begin(), path.end());
    steps_.clear();
    for (const auto& h : path) steps_.push_back({h.action, h.time, h.duration});
    double makespan = 0.0;
    for (const auto& st : steps_) makespan = std::max(makespan, st.start + st.duration);
    out.search_makespan = makespan;
  }

 public:
  std::vector<Step> steps_;  // the plan found: its STARTs in order
  const std::vector<GroundAction>& actions() const { return actions_; }

 private:
  pddl::Task& task_;
  std::vector<GroundAction> actions_;
  BuiltinOptions options_;
  double eps_ = 0.001;
  std::vector<pddl::TimedFact> tils_;
  bool with_time_ = false;
  Heuristic heur_;
  std::vector<std::vector<FactId>> end_adds_;
  // the temporal relaxation
  std::vector<std::vector<FactId>> tpre_start_, tpre_end_, tpre_all_, tstart_add_;
  std::vector<std::vector<int>> tby_pre_;
  std::vector<int> tunsat_;
  std::vector<double> dur_, ft_, ast_;
  std::vector<int> fach_;
  PlanScratch scratch_;
  using TimedFact = std::pair<double, FactId>;
  std::priority_queue<TimedFact, std::vector<TimedFact>, std::greater<>> heap_;
  // the improving phase: best-first on the makespan bound, pruned by the best plan's makespan
  bool improving_ = false;
  BuiltinOptions::Heuristic heuristic_ = BuiltinOptions::Heuristic::temporal;
  double bound_ = std::numeric_limits<double>::infinity();
  std::vector<Node> nodes_;
  std::vector<char> closed_;
  std::unordered_map<std::size_t, std::vector<int>> seen_;
  std::priority_queue<QueueEntry> open_all_, open_pref_;
  std::size_t order_ = 0, expanded_ = 0, turn_ = 0;
  int pref_turns_ = 0;
  double best_h_ = std::numeric_limits<double>::infinity();
  std::size_t state_bytes_ = 0;
  Clock::time_point t0_;
};

// ---------------------------------------------------------------------------------------------
// Output and rescheduling

std::string fmt_time(double t) {
  const double r = std::round(t * 1000.0) / 1000.0;
  if (std::abs(r - t) < 1e-7) return fmt::format("{:.3f}", r);
  return fmt::format("{:.6f}", t);
}

std::string plan_text(const pddl::Task& task, const std::vector<GroundAction>& actions, std::vector<Search::Step> steps) {
  std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
  std::string out;
  for (const auto& s : steps) {
    const GroundAction& g = actions[static_cast<std::size_t>(s.action)];
    out += fmt_time(std::max(0.0, s.start)) + ": " + task.describe_action(*g.schema, g.args) + " [" + fmt_time(s.duration) + "]\n";
  }
  return out;
}

struct Checked {
  bool valid = false;
  double makespan = 0.0;
  std::string why;
  std::optional<pddl::GroundPlan> ground;
};

Checked check_text(pddl::Task& task, const std::string& text) {
  Checked c;
  try {
    const pddl::Plan plan = pddl::parse_plan(pddl::make_source("builtin.plan", text));
    c.ground = pddl::ground_plan(task, plan);
    const pddl::CheckResult r = pddl::check_plan(task, *c.ground, {});
    c.valid = r.valid;
    c.makespan = r.makespan;
    if (!r.valid) c.why = pddl::describe(*r.violation);
  } catch (const std::exception& e) {
    c.why = e.what();
  }
  return c;
}

// The least schedule that keeps every edge of the plan's graph (0.001 apart), every timed
// literal release, and every step's duration.
std::vector<Search::Step> reschedule(const pddl::Task& task, const pddl::GroundPlan& ground, const std::vector<Search::Step>& sorted,
                                     double eps) {
  const graph::PlanGraph g = graph::PlanGraph::build(task, ground);
  const int n = g.step_count();
  std::vector<double> x(static_cast<std::size_t>(2 * n), 0.0);
  auto dur = [&](int s) { return sorted[static_cast<std::size_t>(s)].duration; };
  for (int s = 0; s < n; ++s) x[static_cast<std::size_t>(2 * s + 1)] = dur(s);
  for (int pass = 0; pass <= 2 * n + 1; ++pass) {
    bool changed = false;
    for (int v : g.topological_order()) {
      double lo = std::max(0.0, g.release(v) > 0 ? g.release(v) + eps : 0.0);
      for (int p : g.preds(v)) {
        if (graph::step_of(p) == graph::step_of(v)) continue;  // START -> END of one step: the duration
        lo = std::max(lo, x[static_cast<std::size_t>(p)] + eps);
      }
      const int s = graph::step_of(v);
      const auto sv = static_cast<std::size_t>(2 * s), ev = sv + 1;
      if (graph::at_of(v) == graph::At::start) {
        if (lo > x[sv] + 1e-12) {
          x[sv] = lo;
          x[ev] = lo + dur(s);
          changed = true;
        }
      } else if (lo > x[ev] + 1e-12) {
        x[ev] = lo;
        x[sv] = lo - dur(s);
        changed = true;
      }
    }
    if (!changed) break;
  }
  std::vector<Search::Step> out = sorted;
  for (int s = 0; s < n; ++s) out[static_cast<std::size_t>(s)].start = std::round(x[static_cast<std::size_t>(2 * s)] * 1e6) / 1e6;
  return out;
}

}  // namespace

BuiltinOutcome solve_builtin(pddl::Task& task, const BuiltinOptions& options) {
  BuiltinOutcome out;
  Grounder grounder(task, 2'000'000);
  try {
    grounder.ground_all();
  } catch (const pddl::ParseError& e) {  // a construct grounding refuses, with its location
    out.kind = BuiltinOutcome::Kind::unsupported;
    out.message = e.formatted();
    return out;
  } catch (const std::length_error& e) {
    out.kind = BuiltinOutcome::Kind::out_of_memory;
    out.message = std::string("grounding stopped at ") + e.what();
    return out;
  }
  if (!options.avoid.empty() || options.can_run) {
    std::vector<GroundAction> kept;
    std::vector<std::string> names;
    for (auto& g : grounder.out) {
      if (std::find(options.avoid.begin(), options.avoid.end(), task.describe_action(*g.schema, g.args)) != options.avoid.end()) continue;
      if (options.can_run) {
        names.clear();
        for (auto o : g.args) names.push_back(task.object_name(o));
        if (!options.can_run(g.schema->name, names)) continue;
      }
      kept.push_back(std::move(g));
    }
    grounder.out = std::move(kept);
  }
  Search search(task, reachable_actions(task, std::move(grounder.out)), options);
  out = search.run();
  if (out.kind != BuiltinOutcome::Kind::plan || search.candidates_.empty()) return out;  // (empty: the goal holds already)
  out.plans_found = static_cast<int>(search.candidates_.size());
  out.proven_best = search.proven_;
  // Every plan found, checked, then scheduled as early as its planning graph allows (kept when
  // that checks too): the shortest wins; the search's own makespan is reported beside it.
  bool any = false;
  std::string first_failure;
  for (auto steps : search.candidates_) {
    std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
    const std::string found = plan_text(task, search.actions(), steps);
    Checked first = check_text(task, found);
    if (!first.valid) {
      if (first_failure.empty()) first_failure = first.why;
      continue;
    }
    std::string best_text = found;
    double best = first.makespan;
    if (options.reschedule && !steps.empty()) {
      try {
        const auto early = reschedule(task, *first.ground, steps, options.separation);
        const std::string text = plan_text(task, search.actions(), early);
        Checked second = check_text(task, text);
        if (second.valid && second.makespan <= first.makespan + 1e-9) {
          best_text = text;
          best = second.makespan;
        }
      } catch (const std::exception&) {
        // keep the search's schedule, which checked
      }
    }
    if (!any || best < out.makespan - 1e-9) {
      out.plan = best_text;
      out.makespan = best;
      double sm = 0.0;
      for (const auto& st : steps) sm = std::max(sm, st.start + st.duration);
      out.search_makespan = sm;
      any = true;
    }
  }
  if (!any) {
    // A bug of this planner, never a plan to print.
    out.kind = BuiltinOutcome::Kind::unsolvable;
    out.message = "internal error: the plan the search found does not check (" + first_failure + "); please report it";
    out.plan.clear();
  }
  return out;
}

}  // namespace parex::planner

// Ground state: facts as a byte vector, fluents as doubles (NaN = undefined).
#include "parex/pddl/knowledge_base.hpp"

#include <algorithm>
#include <map>

namespace parex::pddl {

KnowledgeBase KnowledgeBase::empty(const Task& task) {
  KnowledgeBase kb;
  kb.facts_.assign(static_cast<std::size_t>(task.fact_count()), 0);
  kb.fluents_.assign(static_cast<std::size_t>(task.fluent_count()), std::numeric_limits<double>::quiet_NaN());
  kb.derived_ = task.derived_rules();
  return kb;
}

KnowledgeBase::KnowledgeBase(const Task& task) : KnowledgeBase(empty(task)) {
  for (FactId f : task.initial_facts()) set(f, true);
  for (auto [f, v] : task.initial_fluents()) set_value(f, v);
  derive();
}

// Naive fixpoint per stratum: the rule sets of robot domains are small, and a stratum's rules
// only ever add.
void KnowledgeBase::derive() {
  if (!derived_) return;
  const auto& rules = derived_->rules;
  for (const auto& r : rules) set(r.head, false);
  std::size_t begin = 0;
  for (std::size_t end : derived_->stratum_end) {
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t i = begin; i < end; ++i) {
        if (!holds(rules[i].head) && holds(rules[i].body)) {
          set(rules[i].head, true);
          changed = true;
        }
      }
    }
    begin = end;
  }
}

void KnowledgeBase::set(FactId f, bool v) {
  if (f < 0) return;
  if (static_cast<std::size_t>(f) >= facts_.size()) facts_.resize(static_cast<std::size_t>(f) + 1, 0);
  facts_[static_cast<std::size_t>(f)] = v ? 1 : 0;
}

double KnowledgeBase::value(FluentId f) const {
  if (f < 0 || static_cast<std::size_t>(f) >= fluents_.size()) return std::numeric_limits<double>::quiet_NaN();
  return fluents_[static_cast<std::size_t>(f)];
}

void KnowledgeBase::set_value(FluentId f, double v) {
  if (f < 0) return;
  if (static_cast<std::size_t>(f) >= fluents_.size()) {
    fluents_.resize(static_cast<std::size_t>(f) + 1, std::numeric_limits<double>::quiet_NaN());
  }
  fluents_[static_cast<std::size_t>(f)] = v;
}

double KnowledgeBase::evaluate(const GroundExpr& e, double duration) const {
  using K = GroundExpr::Kind;
  switch (e.kind) {
    case K::number: return e.value;
    case K::fluent: return value(e.fluent);
    case K::duration: return duration;
    case K::neg: return -evaluate(e.children[0], duration);
    case K::sub: return evaluate(e.children[0], duration) - evaluate(e.children[1], duration);
    case K::div: {
      const double d = evaluate(e.children[1], duration);
      return d == 0 ? std::numeric_limits<double>::quiet_NaN() : evaluate(e.children[0], duration) / d;
    }
    case K::add:
    case K::mul: {
      double acc = e.kind == K::add ? 0.0 : 1.0;
      for (const auto& c : e.children) acc = e.kind == K::add ? acc + evaluate(c, duration) : acc * evaluate(c, duration);
      return acc;
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

bool KnowledgeBase::holds(const GroundCondition& c, double duration) const {
  using K = GroundCondition::Kind;
  switch (c.kind) {
    case K::truth: return true;
    case K::falsity: return false;
    case K::fact: return holds(c.fact);
    case K::not_: return !holds(c.children[0], duration);
    case K::and_:
      for (const auto& ch : c.children) {
        if (!holds(ch, duration)) return false;
      }
      return true;
    case K::or_:
      for (const auto& ch : c.children) {
        if (holds(ch, duration)) return true;
      }
      return false;
    case K::compare: {
      const double a = evaluate(c.operands[0], duration);
      const double b = evaluate(c.operands[1], duration);
      if (std::isnan(a) || std::isnan(b)) return false;
      switch (c.op) {
        case Comparison::lt: return a < b;
        case Comparison::le: return a <= b;
        case Comparison::eq: return a == b;
        case Comparison::ge: return a >= b;
        case Comparison::gt: return a > b;
      }
    }
  }
  return false;
}

void KnowledgeBase::apply(const std::vector<const std::vector<GroundEffect>*>& lists, const std::vector<double>& durations) {
  std::vector<FactId> adds;
  std::vector<FactId> dels;
  // Numeric updates: assignments replace, increases/decreases add up, scalings multiply.
  std::map<FluentId, double> assigned;
  std::map<FluentId, double> delta;
  std::map<FluentId, double> scale;
  for (std::size_t i = 0; i < lists.size(); ++i) {
    const double d = i < durations.size() ? durations[i] : std::numeric_limits<double>::quiet_NaN();
    for (const auto& e : *lists[i]) {
      if (e.when && !holds(*e.when, d)) continue;
      switch (e.kind) {
        case GroundEffect::Kind::add: adds.push_back(e.fact); break;
        case GroundEffect::Kind::del: dels.push_back(e.fact); break;
        case GroundEffect::Kind::numeric: {
          const double v = evaluate(e.value, d);
          switch (e.op) {
            case AssignOp::assign: assigned[e.fluent] = v; break;
            case AssignOp::increase: delta[e.fluent] += v; break;
            case AssignOp::decrease: delta[e.fluent] -= v; break;
            case AssignOp::scale_up: scale.try_emplace(e.fluent, 1.0).first->second *= v; break;
            case AssignOp::scale_down: scale.try_emplace(e.fluent, 1.0).first->second /= v; break;
          }
          break;
        }
      }
    }
  }
  for (FactId f : dels) set(f, false);
  for (FactId f : adds) set(f, true);
  for (auto [f, v] : assigned) set_value(f, v);
  for (auto [f, s] : scale) set_value(f, value(f) * s);
  for (auto [f, dv] : delta) set_value(f, value(f) + dv);
  derive();
}

void KnowledgeBase::apply(const std::vector<GroundEffect>& effects, double duration) {
  apply(std::vector<const std::vector<GroundEffect>*>{&effects}, std::vector<double>{duration});
}

std::vector<FactId> KnowledgeBase::true_facts() const {
  std::vector<FactId> out;
  for (std::size_t i = 0; i < facts_.size(); ++i) {
    if (facts_[i]) out.push_back(static_cast<FactId>(i));
  }
  return out;
}

std::vector<std::pair<FluentId, double>> KnowledgeBase::fluent_values() const {
  std::vector<std::pair<FluentId, double>> out;
  for (std::size_t i = 0; i < fluents_.size(); ++i) {
    if (!std::isnan(fluents_[i])) out.emplace_back(static_cast<FluentId>(i), fluents_[i]);
  }
  return out;
}

void collect_reads(const GroundExpr& e, std::vector<FluentId>& out) {
  if (e.kind == GroundExpr::Kind::fluent) out.push_back(e.fluent);
  for (const auto& c : e.children) collect_reads(c, out);
}

void collect_reads(const GroundCondition& c, ConditionReads& out, bool negated) {
  using K = GroundCondition::Kind;
  switch (c.kind) {
    case K::fact: (negated ? out.negative : out.positive).push_back(c.fact); break;
    case K::not_: collect_reads(c.children[0], out, !negated); break;
    case K::compare:
      for (const auto& o : c.operands) collect_reads(o, out.fluents);
      break;
    default:
      for (const auto& ch : c.children) collect_reads(ch, out, negated);
  }
}

ConditionReads derived_support(const Task& task, FactId derived) {
  ConditionReads out;
  const auto& rules = task.derived_rules();
  if (!rules) return out;
  std::vector<FactId> todo{derived};
  std::vector<char> seen(rules->is_head.size(), 0);
  while (!todo.empty()) {
    const FactId f = todo.back();
    todo.pop_back();
    if (!rules->derived(f)) {
      out.positive.push_back(f);
      continue;
    }
    if (seen[static_cast<std::size_t>(f)]) continue;
    seen[static_cast<std::size_t>(f)] = 1;
    for (std::size_t i : rules->by_head[static_cast<std::size_t>(f)]) {
      ConditionReads r;
      collect_reads(rules->rules[i].body, r);
      todo.insert(todo.end(), r.positive.begin(), r.positive.end());
      todo.insert(todo.end(), r.negative.begin(), r.negative.end());
      out.fluents.insert(out.fluents.end(), r.fluents.begin(), r.fluents.end());
    }
  }
  std::sort(out.positive.begin(), out.positive.end());
  out.positive.erase(std::unique(out.positive.begin(), out.positive.end()), out.positive.end());
  std::sort(out.fluents.begin(), out.fluents.end());
  out.fluents.erase(std::unique(out.fluents.begin(), out.fluents.end()), out.fluents.end());
  return out;
}

}  // namespace parex::pddl

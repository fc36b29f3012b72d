// The knowledge base: ground facts and numeric fluents; evaluates ground conditions and
// applies ground effects, one happening or several simultaneous happenings at a time.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "parex/pddl/task.hpp"

namespace parex::pddl {

class KnowledgeBase {
 public:
  KnowledgeBase() = default;
  // The task's initial state (facts and fluent values, and what they derive; TILs are not applied).
  explicit KnowledgeBase(const Task& task);
  // No fact true and no fluent defined, with the task's derived predicates.
  static KnowledgeBase empty(const Task& task);

  bool holds(FactId f) const { return f >= 0 && static_cast<std::size_t>(f) < facts_.size() && facts_[static_cast<std::size_t>(f)]; }
  void set(FactId f, bool value);
  // NaN when the fluent has no value (reading it makes comparisons false, as in VAL).
  double value(FluentId f) const;
  void set_value(FluentId f, double v);
  bool defined(FluentId f) const { return !std::isnan(value(f)); }

  // `duration` is the value of ?duration for the action being evaluated.
  double evaluate(const GroundExpr& e, double duration = std::numeric_limits<double>::quiet_NaN()) const;
  bool holds(const GroundCondition& c, double duration = std::numeric_limits<double>::quiet_NaN()) const;

  // Recomputes the derived facts from the others (apply() does it; after set(), call it).
  void derive();

  // Applies one happening's effects: conditional effects and values are evaluated on the state
  // before any of them changes; deletes are applied before adds (an add wins). Then derives.
  void apply(const std::vector<const std::vector<GroundEffect>*>& effect_lists, const std::vector<double>& durations);
  void apply(const std::vector<GroundEffect>& effects, double duration = std::numeric_limits<double>::quiet_NaN());

  std::vector<FactId> true_facts() const;
  // The raw state, for a search that hashes and compares states (fluents compared bitwise: NaN too).
  const std::vector<char>& fact_bits() const { return facts_; }
  const std::vector<double>& fluent_bits() const { return fluents_; }
  std::vector<std::pair<FluentId, double>> fluent_values() const;  // the defined ones

 private:
  std::vector<char> facts_;
  std::vector<double> fluents_;
  std::shared_ptr<const DerivedRules> derived_;
};

// Facts and fluents a condition reads; `positive` and `negative` literals separately.
struct ConditionReads {
  std::vector<FactId> positive;
  std::vector<FactId> negative;
  std::vector<FluentId> fluents;
};
void collect_reads(const GroundCondition& c, ConditionReads& out, bool negated = false);
void collect_reads(const GroundExpr& e, std::vector<FluentId>& out);
// What reading a derived fact reads: every basic fact (in `positive`) and fluent that its rules
// read, through other derived facts too.
ConditionReads derived_support(const Task& task, FactId derived);

}  // namespace parex::pddl

// Grounding of plan steps, with durations taken from the domain when the plan has none.
#include "parex/pddl/grounded_plan.hpp"

#include <algorithm>
#include <cmath>

#include "parex/pddl/knowledge_base.hpp"

namespace parex::pddl {

namespace {

// The duration the domain fixes in state `kb`: (= ?duration e), or the tightest bound.
double domain_duration(const KnowledgeBase& kb, const GroundAction& a) {
  double lo = 0.0;
  double hi = std::nan("");
  for (const auto& d : a.duration) {
    const double v = kb.evaluate(d.value);
    if (d.op == Comparison::eq) return v;
    if (d.op == Comparison::ge || d.op == Comparison::gt) lo = std::max(lo, v);
    if (d.op == Comparison::le || d.op == Comparison::lt) hi = std::isnan(hi) ? v : std::min(hi, v);
  }
  return std::isnan(hi) ? lo : hi;
}

}  // namespace

GroundPlan ground_plan(Task& task, const Plan& plan) {
  GroundPlan g;
  g.format = plan.format;
  for (const auto& s : plan.steps) {
    auto [action, args] = task.resolve_step(s.action, s.args, s.loc);
    GroundStep step;
    step.index = s.index;
    step.line = s.loc.line;
    step.start = s.start;
    step.text = task.describe_action(*action, args);
    step.action = task.ground(*action, args);
    step.loc = s.loc;
    if (s.duration) {
      step.duration = *s.duration;
      step.duration_printed = true;
    }
    if (!action->durative) step.duration = 0.0;
    g.steps.push_back(std::move(step));
  }
  // Steps without a printed duration take the domain's, evaluated on the state the plan has
  // reached by their start (replayed in time order; sequential plans one after another).
  const bool need_replay = std::any_of(g.steps.begin(), g.steps.end(), [](const GroundStep& s) {
    return !s.duration_printed && s.action.schema->durative;
  });
  if (!need_replay && plan.format != PlanFormat::sequential) return g;
  KnowledgeBase kb(task);
  double clock = 0.0;
  for (auto& s : g.steps) {
    if (plan.format == PlanFormat::sequential) s.start = clock;
    if (!s.duration_printed && s.action.schema->durative) s.duration = domain_duration(kb, s.action);
    kb.apply(s.action.start_effects, s.duration);
    if (std::isnan(s.duration) || s.duration < 0) {
      throw ParseError(s.loc, "the duration of " + s.text + " cannot be computed from the domain (undefined fluent?)");
    }
    kb.apply(s.action.end_effects, s.duration);
    if (plan.format == PlanFormat::sequential) clock = s.end() + 0.001;
  }
  return g;
}

}  // namespace parex::pddl

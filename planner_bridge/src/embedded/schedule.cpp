// Plan text, its check, and its earliest schedule on the planning graph.
#include "schedule.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/plan.hpp"
#include "parex/pddl/validator.hpp"

namespace parex::planner::embedded {

namespace {


std::string fmt_time(double t) {
  const double r = std::round(t * 1000.0) / 1000.0;
  if (std::abs(r - t) < 1e-7) return fmt::format("{:.3f}", r);
  return fmt::format("{:.6f}", t);
}

}  // namespace

std::string plan_text(const pddl::Task& task, const std::vector<GroundAction>& actions, std::vector<Search::Step> steps) {
  std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
  std::string out;
  for (const auto& s : steps) {
    const GroundAction& g = actions[static_cast<std::size_t>(s.action)];
    out += fmt_time(s.under_way ? s.start : std::max(0.0, s.start)) + ": " + task.describe_action(*g.schema, g.args) + " [" + fmt_time(s.duration) + "]\n";
  }
  return out;
}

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

std::vector<Search::Step> reschedule(const pddl::Task& task, const pddl::GroundPlan& ground, const std::vector<Search::Step>& sorted,
                                     double eps) {
  const graph::PlanGraph g = graph::PlanGraph::build(task, ground);
  const int n = g.step_count();
  std::vector<double> x(static_cast<std::size_t>(2 * n), 0.0);
  auto dur = [&](int s) { return sorted[static_cast<std::size_t>(s)].duration; };
  // A step under way when the plan begins keeps its start (it happened before the plan).
  auto fixed = [&](int s) { return sorted[static_cast<std::size_t>(s)].under_way; };
  for (int s = 0; s < n; ++s) {
    if (fixed(s)) x[static_cast<std::size_t>(2 * s)] = sorted[static_cast<std::size_t>(s)].start;
    x[static_cast<std::size_t>(2 * s + 1)] = x[static_cast<std::size_t>(2 * s)] + dur(s);
  }
  for (int pass = 0; pass <= 2 * n + 1; ++pass) {
    bool changed = false;
    for (int v : g.topological_order()) {
      if (fixed(graph::step_of(v))) continue;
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

std::optional<Rescheduled> reschedule_checked(pddl::Task& task, const std::vector<GroundAction>& actions, const Checked& checked,
                                              const std::vector<Search::Step>& sorted, double eps) {
  Rescheduled r;
  try {
    r.steps = reschedule(task, *checked.ground, sorted, eps);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  r.text = plan_text(task, actions, r.steps);
  const Checked again = check_text(task, r.text);
  if (!again.valid) return std::nullopt;
  r.makespan = again.makespan;
  return r;
}

}  // namespace parex::planner::embedded

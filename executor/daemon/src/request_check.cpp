// What a daemon checks before it accepts a plan request: the same as `parex-plan check`.
#include <fmt/core.h>

#include <algorithm>

#include "parex/daemon/daemon.hpp"
#include "parex/pddl/validator.hpp"
#include "parex/planner/builtin.hpp"

namespace parex::daemon {

namespace {

std::string size_error(const std::string& what, const std::string& name, std::size_t size, std::size_t max) {
  return fmt::format("{}: the {} text is {} bytes, over this daemon's limit of {} bytes (--max-text)", name.empty() ? what : name, what,
                     size, max);
}

// Everything but the texts' contents.
std::string check_fields(const bus::PlanRequest& r, std::size_t max_text) {
  if (r.domain.size() > max_text) return size_error("domain", r.domain_name, r.domain.size(), max_text);
  if (r.problem.size() > max_text) return size_error("problem", r.problem_name, r.problem.size(), max_text);
  if (r.plan.size() > max_text) return size_error("plan", r.plan_name, r.plan.size(), max_text);
  if (!r.mode.empty() && r.mode != "bt" && r.mode != "timestamp" && r.mode != "sequential") {
    return "mode '" + r.mode + "': expected bt, timestamp or sequential";
  }
  if (!r.builder.empty() && r.builder != "compact" && r.builder != "paper") return "builder '" + r.builder + "': expected compact or paper";
  if (!(r.time_scale >= 0) || r.time_scale > 1e6) {
    return fmt::format("time scale {}: expected a positive number of wall seconds per plan second", r.time_scale);
  }
  return {};
}

std::string or_default(const std::string& name, const char* fallback) { return name.empty() ? fallback : name; }

}  // namespace

CheckedRequest check_request(const bus::PlanRequest& r, std::size_t max_text, std::chrono::milliseconds plan_timeout) {
  CheckedRequest out;
  out.error = check_fields(r, max_text);
  if (!out.error.empty()) return out;
  std::string plan_name = or_default(r.plan_name, "plan");
  try {
    std::string plan = r.plan;
    if (plan.find_first_not_of(" \t\r\n") == std::string::npos) {
      // No plan: the embedded planner makes one (here, on a checker thread, off the serving one).
      pddl::Task task = pddl::load_task(pddl::make_source(or_default(r.domain_name, "domain"), r.domain),
                                        pddl::make_source(or_default(r.problem_name, "problem"), r.problem));
      planner::BuiltinOptions o;
      o.timeout = plan_timeout;
      const planner::BuiltinOutcome b = planner::solve_builtin(task, o);
      if (b.kind != planner::BuiltinOutcome::Kind::plan) {
        out.error = or_default(r.problem_name, "problem") + ": no plan: " + b.message;
        return out;
      }
      plan = b.plan;
      plan_name = "planned.plan";
      out.planned = fmt::format("planned by the embedded planner: {} step(s), makespan {:.3f}, in {:.2f} s", std::count(plan.begin(), plan.end(), '\n'),
                                b.makespan, b.stats.seconds);
    }
    out.loaded = std::make_unique<pddl::LoadedPlan>(pddl::load_plan_texts(or_default(r.domain_name, "domain"), r.domain,
                                                                         or_default(r.problem_name, "problem"), r.problem, plan_name, plan));
    // Graph building replays the plan as `parex-plan check` does and throws on the first violation.
    out.graph = std::make_unique<graph::PlanGraph>(graph::PlanGraph::build(out.loaded->task, out.loaded->ground));
  } catch (const graph::PlanGraphError& e) {
    if (!e.violation()) {
      out.error = plan_name + ": error: " + e.what();
    } else {
      const pddl::Violation& v = *e.violation();
      out.error = v.kind == pddl::Violation::Kind::goal
                      ? fmt::format("{}: the plan is INVALID: {}", plan_name, pddl::describe(v))
                      : fmt::format("{}:{}: the plan is INVALID: {} ({})", plan_name, v.line, pddl::describe(v), v.message);
    }
  } catch (const pddl::ParseError& e) {
    out.error = e.formatted();
  } catch (const std::exception& e) {
    out.error = plan_name + ": error: " + e.what();
  }
  if (!out.error.empty()) {
    out.graph.reset();
    out.loaded.reset();
  }
  return out;
}

}  // namespace parex::daemon

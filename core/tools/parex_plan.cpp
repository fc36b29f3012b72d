// parex-plan: offline tools on a domain, a problem and a plan. `check` replays the plan as
// VAL does. Exit codes: 0 valid, 1 invalid, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <cstdio>

#include <chrono>
#include <map>

#include "parex/bt/trace.hpp"
#include "parex/bt/tree.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/pddl/validator.hpp"

namespace {

int run_check(const std::string& domain, const std::string& problem, const std::string& plan,
              const parex::pddl::CheckOptions& options, bool quiet) {
  using namespace parex::pddl;
  LoadedPlan loaded = load_plan_files(domain, problem, plan);
  for (const auto& w : loaded.warnings) fmt::print(stderr, "{}\n", w.formatted());
  const CheckResult r = check_plan(loaded.task, loaded.ground, options);
  for (const auto& w : r.warnings) fmt::print(stderr, "{}: warning: {}\n", plan, w);
  if (r.valid) {
    fmt::print("VALID{}\n", quiet ? "" : fmt::format(" ({} steps, makespan {:.3f}, format {})", loaded.ground.steps.size(),
                                                      r.makespan, to_string(loaded.plan.format)));
    return 0;
  }
  const Violation& v = *r.violation;
  if (v.kind == Violation::Kind::goal) {
    fmt::print("INVALID: {}\n", describe(v));
  } else {
    fmt::print("INVALID: {}:{}: {}\n", plan, v.line, describe(v));
  }
  if (!quiet) fmt::print("  {}\n", v.message);
  return 1;
}

int run_graph(const std::string& domain, const std::string& problem, const std::string& plan, const std::string& format,
              bool no_reduce) {
  using namespace parex;
  pddl::LoadedPlan loaded = pddl::load_plan_files(domain, problem, plan);
  for (const auto& w : loaded.warnings) fmt::print(stderr, "{}\n", w.formatted());
  graph::GraphOptions options;
  options.reduce = !no_reduce;
  const graph::PlanGraph g = graph::PlanGraph::build(loaded.task, loaded.ground, options);
  if (format == "json") {
    fmt::print("{}", graph::to_json(g));
  } else if (format == "dot") {
    fmt::print("{}", graph::to_dot(g));
  } else {
    fmt::print("{}", graph::to_text(g));
  }
  fmt::print(stderr, "{} steps, {} edges{}\n", g.step_count(), g.edges().size(), no_reduce ? " (not reduced)" : " after transitive reduction");
  return 0;
}

int run_tree(const std::string& domain, const std::string& problem, const std::string& plan, const std::string& builder,
             const std::string& format, std::size_t budget) {
  using namespace parex;
  pddl::LoadedPlan loaded = pddl::load_plan_files(domain, problem, plan);
  for (const auto& w : loaded.warnings) fmt::print(stderr, "{}\n", w.formatted());
  const graph::PlanGraph g = graph::PlanGraph::build(loaded.task, loaded.ground);
  const auto t0 = std::chrono::steady_clock::now();
  bt::Tree tree;
  try {
    tree = bt::build_tree(builder, g, budget);
  } catch (const bt::BudgetExceeded& e) {
    fmt::print(stderr, "{}: {} (raise it with --budget)\n", plan, e.what());
    return 1;
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (format == "groot") {
    fmt::print("{}", bt::to_groot(tree, g));
  } else if (format == "dot") {
    fmt::print("{}", bt::to_dot(tree, g));
  } else {
    fmt::print("{}", bt::to_text(tree, g));
  }
  fmt::print(stderr, "{} tree: {} nodes, depth {}, built in {:.3f} ms ({} steps)\n", builder, tree.size(), tree.depth(), ms,
             g.step_count());
  return 0;
}

// Replays a run's trace: every condition that did not hold when it was required.
int run_check_trace(const std::string& domain, const std::string& problem, const std::string& trace_path) {
  using namespace parex;
  pddl::Task task = pddl::load_task(pddl::load_source(domain), pddl::load_source(problem));
  const auto check = bt::check_trace(task, bt::read_trace(trace_path), trace_path);
  for (const auto& p : check.problems) fmt::print("{}\n", p);
  for (const auto& v : check.result.violations) {
    if (v.kind == pddl::Violation::Kind::goal) {
      fmt::print("{}: goal not reached: {} is false\n", trace_path, v.condition);
    } else {
      fmt::print("{}:{}: step {} {} at {:.3f}: {} {} did not hold\n", trace_path, v.line, v.step, v.action, v.time,
                 to_string(v.kind), v.condition);
    }
  }
  if (check.ok()) {
    fmt::print("OK: {} steps of run {} replayed, every condition held when required\n", check.steps, check.run);
    return 0;
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parex-plan: offline tools for PDDL temporal plans (check, graph, tree)"};
  app.require_subcommand(1);

  std::string domain, problem, plan;
  parex::pddl::CheckOptions options;
  bool quiet = false;
  auto* check = app.add_subcommand("check", "replay a plan as VAL does; prints VALID or INVALID and the first violation");
  check->add_option("DOMAIN", domain, "domain file")->required()->check(CLI::ExistingFile);
  check->add_option("PROBLEM", problem, "problem file")->required()->check(CLI::ExistingFile);
  check->add_option("PLAN", plan, "plan file (POPF/OPTIC/TFD/LPG, Fast Downward or PlanSys2 format)")
      ->required()
      ->check(CLI::ExistingFile);
  check->add_option("--tolerance", options.tolerance,
                    "plan seconds: happenings closer than this are related by the plan's order, and durations may "
                    "differ from the domain's by this much")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  check->add_flag("--strict", options.strict,
                  "judge as VAL -t TOLERANCE does: happenings at one time are simultaneous, no allowance for rounding");
  check->add_flag("-q,--quiet", quiet, "print only the verdict line");

  std::string format = "text";
  bool no_reduce = false;
  auto* graph_cmd = app.add_subcommand("graph", "the happening-level causal graph (causal and threat edges, transitively reduced)");
  graph_cmd->add_option("DOMAIN", domain, "domain file")->required()->check(CLI::ExistingFile);
  graph_cmd->add_option("PROBLEM", problem, "problem file")->required()->check(CLI::ExistingFile);
  graph_cmd->add_option("PLAN", plan, "plan file")->required()->check(CLI::ExistingFile);
  graph_cmd->add_option("--format", format, "json, dot or text")->check(CLI::IsMember({"json", "dot", "text"}))->capture_default_str();
  graph_cmd->add_flag("--no-reduce", no_reduce, "keep every edge (no transitive reduction)");

  std::string builder = "compact";
  std::string tree_format = "text";
  std::size_t budget = 100000;
  auto* tree_cmd = app.add_subcommand("tree", "the behaviour tree the executor runs for a plan");
  tree_cmd->add_option("DOMAIN", domain, "domain file")->required()->check(CLI::ExistingFile);
  tree_cmd->add_option("PROBLEM", problem, "problem file")->required()->check(CLI::ExistingFile);
  tree_cmd->add_option("PLAN", plan, "plan file")->required()->check(CLI::ExistingFile);
  tree_cmd->add_option("--builder", builder, "compact (each step once) or paper (Algorithm 1 of the paper)")
      ->check(CLI::IsMember({"compact", "paper"}))
      ->capture_default_str();
  tree_cmd->add_option("--format", tree_format, "text, dot or groot (BehaviorTree.CPP v4 XML)")
      ->check(CLI::IsMember({"text", "dot", "groot"}))
      ->capture_default_str();
  tree_cmd->add_option("--budget", budget, "node budget of the paper builder")->check(CLI::Range(1, 100000000))->capture_default_str();

  std::string trace_file;
  auto* trace_cmd = app.add_subcommand("check-trace", "replay a run's trace (actual times) and report every condition that did not hold");
  trace_cmd->add_option("DOMAIN", domain, "domain file")->required()->check(CLI::ExistingFile);
  trace_cmd->add_option("PROBLEM", problem, "problem file")->required()->check(CLI::ExistingFile);
  trace_cmd->add_option("TRACE", trace_file, "the JSON Lines trace of parex-executor --trace")->required()->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*check) return run_check(domain, problem, plan, options, quiet);
    if (*graph_cmd) return run_graph(domain, problem, plan, format, no_reduce);
    if (*tree_cmd) return run_tree(domain, problem, plan, builder, tree_format, budget);
    if (*trace_cmd) return run_check_trace(domain, problem, trace_file);
  } catch (const parex::pddl::ParseError& e) {
    fmt::print(stderr, "{}\n", e.formatted());
    return 2;
  } catch (const parex::graph::PlanGraphError& e) {
    fmt::print(stderr, "{}: error: {}\n", plan, e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-plan: error: {}\n", e.what());
    return 2;
  }
  return 2;
}

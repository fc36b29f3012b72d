// parex-executor: runs a plan. Today in-process in virtual time (--sim); over DDS with agent
// processes once the distributed dispatcher lands. Exit codes: 0 the plan succeeded, 1 it
// failed while running, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <fstream>

#include "parex/bt/trace.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/sim/simulation.hpp"

int main(int argc, char** argv) {
  using namespace parex;
  CLI::App app{"parex-executor: execute a PDDL temporal plan as early as its causal order allows"};
  std::string domain, problem, plan, mode = "bt", builder = "compact", durations = "paper", trace_path;
  std::uint64_t seed = 1;
  bool sim = false, quiet = false;
  app.add_option("DOMAIN", domain, "domain file")->required()->check(CLI::ExistingFile);
  app.add_option("PROBLEM", problem, "problem file")->required()->check(CLI::ExistingFile);
  app.add_option("PLAN", plan, "plan file")->required()->check(CLI::ExistingFile);
  app.add_flag("--sim", sim, "run in-process against simulated agents in virtual time (no DDS)");
  app.add_option("--mode", mode, "bt (the behaviour tree), timestamp (plan times), sequential (plan order)")
      ->check(CLI::IsMember({"bt", "timestamp", "sequential"}))
      ->capture_default_str();
  app.add_option("--builder", builder, "tree builder for bt mode: compact or paper")
      ->check(CLI::IsMember({"compact", "paper"}))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the duration draws")->capture_default_str();
  app.add_option("--durations", durations, "paper: N(3/4 t, 1/8 t) as in the paper's evaluation; fixed: as planned")
      ->check(CLI::IsMember({"paper", "fixed"}))
      ->capture_default_str();
  app.add_option("--trace", trace_path, "write the run's events as JSON Lines to this file");
  std::vector<std::string> overrides;
  app.add_option("--duration", overrides, "ACTION=SECONDS: every step of this action takes exactly that long (repeatable)");
  app.add_flag("-q,--quiet", quiet, "print only the summary line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!sim) {
    fmt::print(stderr, "parex-executor: execution over DDS with agent processes is not built yet; use --sim\n");
    return 2;
  }
  try {
    pddl::LoadedPlan loaded = pddl::load_plan_files(domain, problem, plan);
    for (const auto& w : loaded.warnings) fmt::print(stderr, "{}\n", w.formatted());
    const graph::PlanGraph g = graph::PlanGraph::build(loaded.task, loaded.ground);
    sim::DurationModel model;
    model.kind = sim::DurationModel::parse(durations);
    for (const auto& o : overrides) {
      const auto eq = o.find('=');
      char* end = nullptr;
      const double v = eq == std::string::npos ? -1 : std::strtod(o.c_str() + eq + 1, &end);
      if (eq == std::string::npos || end == o.c_str() + eq + 1 || *end != '\0' || !(v >= 0)) {
        fmt::print(stderr, "parex-executor: error: --duration {}: expected ACTION=SECONDS with SECONDS >= 0\n", o);
        return 2;
      }
      if (!loaded.task.domain().find_action(o.substr(0, eq))) {
        fmt::print(stderr, "parex-executor: error: --duration {}: the domain has no action '{}'\n", o, o.substr(0, eq));
        return 2;
      }
      model.overrides[o.substr(0, eq)] = v;
    }
    sim::SimRunOptions o;
    o.mode = bt::parse_mode(mode);
    o.builder = builder;
    o.durations = model.draw(loaded.ground, seed);
    std::ofstream trace;
    if (!trace_path.empty()) {
      trace.open(trace_path);
      if (!trace) {
        fmt::print(stderr, "parex-executor: error: cannot write the trace to {}\n", trace_path);
        return 2;
      }
      o.trace = &trace;
    }
    o.run_id = bt::new_run_id();
    fmt::print(stderr, "run {}\n", o.run_id);
    std::fflush(stderr);
    const sim::SimRun run = sim::simulate(loaded.task, loaded.ground, g, o);
    const auto& m = run.metrics;
    if (!quiet) {
      fmt::print("mode {} ({}), {} steps, durations {} seed {}\n", mode, o.mode == bt::Mode::bt ? builder : "no tree",
                 loaded.ground.steps.size(), durations, seed);
    }
    fmt::print("makespan {:.3f}  bound {:.3f}  ratio {:.4f}  busy idle/1/2/3+ {:.0f}%/{:.0f}%/{:.0f}%/{:.0f}%\n", m.makespan, m.bound,
               m.ratio, 100 * m.share[0], 100 * m.share[1], 100 * m.share[2], 100 * m.share[3]);
    if (!run.result.success) {
      fmt::print("FAILED: {}\n", run.result.failure);
      return 1;
    }
    return 0;
  } catch (const pddl::ParseError& e) {
    fmt::print(stderr, "{}\n", e.formatted());
    return 2;
  } catch (const graph::PlanGraphError& e) {
    fmt::print(stderr, "{}: error: {}\n", plan, e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-executor: error: {}\n", e.what());
    return 2;
  }
}

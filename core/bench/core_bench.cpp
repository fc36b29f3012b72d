// Google Benchmark of the core: BT build (both builders) on generated plans of three shapes
// and four sizes, and parse + ground + check of the largest corpus plans.
// Run directly (build/bin/parex-core-bench) or through parex-bench bt-build / pddl-check.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include "parex/bt/tree.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/pddl/validator.hpp"

using namespace parex;
using graph::At;

namespace {

enum Shape { chain = 0, fan = 1, lattice = 2 };

// chain: each step needs the previous; fan: one step feeds all others; lattice: layers of 10,
// each step needs two steps of the previous layer.
graph::PlanGraph generated(Shape shape, int n) {
  std::vector<graph::StepInfo> steps;
  std::vector<graph::Edge> edges;
  auto edge = [&](int from, int to) { edges.push_back({graph::node_of(from, At::end), graph::node_of(to, At::start), graph::EdgeKind::causal, "p"}); };
  for (int s = 0; s < n; ++s) {
    steps.push_back({s, "a", {}, "(a)", static_cast<double>(s), 1.0, s + 1});
    if (shape == chain && s > 0) edge(s - 1, s);
    if (shape == fan && s > 0) edge(0, s);
    if (shape == lattice) {
      const int width = 10;
      const int layer = s / width, k = s % width;
      if (layer > 0) {
        edge((layer - 1) * width + k, s);
        edge((layer - 1) * width + (k + 1) % width, s);
      }
    }
  }
  return graph::PlanGraph::from_edges(std::move(steps), std::move(edges), true);
}

const char* shape_name(int s) { return s == chain ? "chain" : s == fan ? "fan" : "lattice"; }

void BtBuild(benchmark::State& state, const std::string& builder) {
  const auto shape = static_cast<Shape>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  const auto g = generated(shape, n);
  std::size_t nodes = 0;
  for (auto _ : state) {
    try {
      const auto t = bt::build_tree(builder, g, 2'000'000);
      nodes = t.size();
      benchmark::DoNotOptimize(nodes);
    } catch (const bt::BudgetExceeded& e) {
      state.SkipWithError(("exceeded the budget after " + std::to_string(e.nodes()) + " nodes").c_str());
      return;
    }
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["steps"] = n;
  state.SetLabel(shape_name(shape));
}

void BtBuildArgs(benchmark::internal::Benchmark* b) {
  for (int shape : {chain, fan, lattice}) {
    for (int n : {10, 100, 1000, 10000}) b->Args({shape, n});
  }
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK_CAPTURE(BtBuild, compact, std::string("compact"))->Apply(BtBuildArgs);
BENCHMARK_CAPTURE(BtBuild, paper, std::string("paper"))->Apply(BtBuildArgs);

// The largest corpus plans: parse + ground + check (strict and default).
void PddlCheck(benchmark::State& state, const std::string& dir, const std::string& stem) {
  namespace fs = std::filesystem;
  const fs::path d = fs::path(PAREX_SOURCE_DIR) / ".." / "shared" / "corpus" / dir;
  if (!fs::exists(d)) {
    state.SkipWithError("corpus not found");
    return;
  }
  std::size_t steps = 0;
  for (auto _ : state) {
    auto l = pddl::load_plan_files((d / "domain.pddl").string(), (d / (stem + ".pddl")).string(), (d / (stem + ".popf.plan")).string());
    const auto r = pddl::check_plan(l.task, l.ground);
    benchmark::DoNotOptimize(r.valid);
    steps = l.ground.steps.size();
  }
  state.counters["steps"] = static_cast<double>(steps);
  state.SetLabel(dir + "/" + stem);
}

BENCHMARK_CAPTURE(PddlCheck, transport_p03, std::string("2008-transport-temporal-satisficing-numeric-fluents"), std::string("p03"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(PddlCheck, driverlog_p02, std::string("2002-driverlog-time-automatic"), std::string("p02"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(PddlCheck, driverlog_p03, std::string("2002-driverlog-time-automatic"), std::string("p03"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(PddlCheck, depots_p02, std::string("2002-depots-time-automatic"), std::string("p02"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(PddlCheck, satellite_tw_p03, std::string("2004-satellite-time-time-windows-strips"), std::string("p03"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

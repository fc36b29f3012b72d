// The planning graph: expected edge lists per fixture, reduction, critical path, corpus.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "graph_fixtures.hpp"

using namespace parex;
using graph::At;
using graph::EdgeKind;
using test::EdgeRow;

namespace {
constexpr At S = At::start;
constexpr At E = At::end;
constexpr EdgeKind C = EdgeKind::causal;
constexpr EdgeKind T = EdgeKind::threat;
}  // namespace

TEST(PlanGraph, PapersExampleBedroomLivingKitchen) {
  auto b = test::build(test::kSimpleDomain, test::kSimpleProblem,
                       "0.00: (move r2d2 bedroom living)\n5.00: (move r2d2 living kitchen)\n");
  EXPECT_EQ(test::order_edges(b.graph), (std::vector<EdgeRow>{{0, E, 1, S, C}}));
  const auto& e = *std::find_if(b.graph.edges().begin(), b.graph.edges().end(), [](const auto& x) { return x.kind == C; });
  EXPECT_EQ(e.fact, "(robot_at r2d2 living)");
  EXPECT_DOUBLE_EQ(graph::critical_path(b.graph, graph::planned_durations(b.graph)).bound, 10.0);
}

TEST(PlanGraph, FanOutAndFanIn) {
  // 0 makes t1; 1 and 2 both need it (fan-out); 3 needs both of their products (fan-in).
  auto b = test::tokens(
      "0: (make t0 t1) [1]\n1.001: (make t1 t2) [1]\n1.001: (make t1 t3) [1]\n2.002: (join t2 t3 t4) [1]\n");
  EXPECT_EQ(test::order_edges(b.graph), (std::vector<EdgeRow>{{0, E, 1, S, C}, {0, E, 2, S, C}, {1, E, 3, S, C}, {2, E, 3, S, C}}));
}

TEST(PlanGraph, DiamondKeepsOnlyOrderCarryingEdges) {
  // 3 needs t1 (from 0) too, but 0 -> 1 -> 3 already orders it: that edge is reduced away.
  const std::string plan =
      "0: (make t0 t1) [1]\n1.001: (join t1 t0 t2) [1]\n1.001: (make t1 t3) [1]\n2.002: (join t2 t3 t4) [1]\n"
      "3.003: (join t1 t4 t5) [1]\n";
  auto reduced = test::tokens(plan);
  auto full = test::tokens(plan, false);
  EXPECT_EQ(test::order_edges(reduced.graph),
            (std::vector<EdgeRow>{{0, E, 1, S, C}, {0, E, 2, S, C}, {1, E, 3, S, C}, {2, E, 3, S, C}, {3, E, 4, S, C}}));
  EXPECT_GT(full.graph.edges().size(), reduced.graph.edges().size());
  EXPECT_EQ(test::reachability(full.graph.node_count(), test::edge_pairs(full.graph)),
            test::reachability(reduced.graph.node_count(), test::edge_pairs(reduced.graph)));
}

TEST(PlanGraph, PapersProblematicCaseOutDegreeTwoIntoInDegreeTwo) {
  // 0 feeds 1 and 3; 2 feeds 3: 0 has out-degree 2, 3 has in-degree 2.
  auto b = test::tokens("0: (make t0 t1) [1]\n0: (make t0 t2) [1]\n1.001: (make t1 t3) [1]\n1.001: (join t1 t2 t4) [1]\n");
  EXPECT_EQ(test::order_edges(b.graph), (std::vector<EdgeRow>{{0, E, 2, S, C}, {0, E, 3, S, C}, {1, E, 3, S, C}}));
}

TEST(PlanGraph, DeleteAtStartWaitsForTheStepThatNeedsItOverAll) {
  // hold needs (has t0) over all; take deletes it at its start: take waits for hold's END.
  auto b = test::tokens("0: (hold t0) [5]\n5.001: (take t0 t1) [1]\n");
  EXPECT_EQ(test::order_edges(b.graph), (std::vector<EdgeRow>{{0, E, 1, S, T}}));
}

TEST(PlanGraph, AnInitialFactAlsoAddedLaterLeavesTheEarlyReaderARoot) {
  // t0 is true initially; 0 reads it at time 0 (a root); 1 deletes it, 2 adds it back, 3 reads it.
  auto b = test::tokens("0: (make t0 t1) [1]\n1.001: (take t0 t2) [1]\n2.002: (make t2 t0) [1]\n3.003: (make t0 t3) [1]\n");
  EXPECT_TRUE(b.graph.preds(graph::node_of(0, S)).empty());
  const auto rows = test::order_edges(b.graph);
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{2, E, 3, S, C}), rows.end());
  // the deleter waits for the earlier reader (threat)
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{0, S, 1, S, T}), rows.end());
}

TEST(PlanGraph, NumericEffectsOnOneFluentKeepTheirOrder) {
  auto b = test::tokens("0: (burn) [1]\n1.001: (burn) [1]\n2.002: (burn) [1]\n");
  const auto rows = test::order_edges(b.graph);
  // each burn reads (fuel) at its start and writes it at its end: a chain
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{0, E, 1, S, C}), rows.end());
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{1, E, 2, S, C}), rows.end());
  EXPECT_EQ(rows.size(), 2u);
}

TEST(PlanGraph, AtStartEffectsLetTheNextStepStartBeforeTheEnd) {
  // quick gives t1 at its START: 1 may start as soon as 0 has started.
  auto b = test::tokens("0: (quick t0 t1) [1]\n0.001: (make t1 t2) [1]\n");
  EXPECT_EQ(test::order_edges(b.graph), (std::vector<EdgeRow>{{0, S, 1, S, C}}));
  EXPECT_DOUBLE_EQ(graph::critical_path(b.graph, {1.0, 1.0}).bound, 1.0);
}

TEST(CriticalPath, HeldEndsAndSlack) {
  auto b = test::tokens("0: (make t0 t1) [1]\n0: (hold t0) [5]\n5.001: (take t0 t2) [1]\n");
  const auto cp = graph::critical_path(b.graph, {1.0, 5.0, 1.0});
  EXPECT_DOUBLE_EQ(cp.bound, 6.0);
  EXPECT_DOUBLE_EQ(cp.slack(0), 5.0);
  EXPECT_DOUBLE_EQ(cp.slack(1), 0.0);
  // realised durations move the bound
  EXPECT_DOUBLE_EQ(graph::critical_path(b.graph, {1.0, 2.0, 0.5}).bound, 2.5);
}

TEST(PlanGraph, InvalidPlanHasNoGraph) {
  EXPECT_THROW(test::tokens("0: (make t5 t1) [1]\n"), graph::PlanGraphError);
}

TEST(PlanGraph, CyclesAreReportedNamingTheSteps) {
  std::vector<graph::StepInfo> steps{{0, "a", {}, "(a)", 0, 1, 1}, {1, "b", {}, "(b)", 0, 1, 2}};
  std::vector<graph::Edge> edges{{graph::node_of(0, E), graph::node_of(1, S), C, "p"}, {graph::node_of(1, E), graph::node_of(0, S), C, "q"}};
  try {
    graph::PlanGraph::from_edges(steps, edges, true);
    FAIL();
  } catch (const graph::PlanGraphError& e) {
    EXPECT_NE(std::string(e.what()).find("0 (a), 1 (b)"), std::string::npos) << e.what();
  }
}

// --- generated plans -----------------------------------------------------------------------


TEST(PlanGraphProperties, ReductionKeepsReachabilityAndEdgesRespectThePlansTimes) {
  for (const auto& plan : test::random_token_plans(60, 7)) {
    auto full = test::tokens(plan, false);
    auto reduced = test::tokens(plan, true);
    ASSERT_EQ(test::reachability(full.graph.node_count(), test::edge_pairs(full.graph)),
              test::reachability(reduced.graph.node_count(), test::edge_pairs(reduced.graph)))
        << plan;
    for (const auto& e : full.graph.edges()) {
      const auto& s = full.loaded.ground.steps;
      auto time = [&](int n) { return graph::at_of(n) == At::start ? s[graph::step_of(n)].start : s[graph::step_of(n)].end(); };
      EXPECT_LE(time(e.from), time(e.to) + 1e-9) << plan << " edge " << e.from << "->" << e.to;
    }
    const auto cp = graph::critical_path(reduced.graph, graph::planned_durations(reduced.graph));
    double makespan = 0;
    for (const auto& s : reduced.loaded.ground.steps) makespan = std::max(makespan, s.end());
    EXPECT_LE(cp.bound, makespan + 1e-9);
  }
}

// --- the corpus ------------------------------------------------------------------------------

TEST(PlanGraphCorpus, EveryCorpusPlanBuildsAnAcyclicGraphConsistentWithItsSchedule) {
  namespace fs = std::filesystem;
  if (!fs::exists(test::corpus_dir())) GTEST_SKIP() << "corpus not found at " << test::corpus_dir();
  const int plans = test::for_each_corpus_plan([&](const fs::path& plan_path, pddl::LoadedPlan& l, const graph::PlanGraph& g) {
  EXPECT_EQ(static_cast<int>(g.topological_order().size()), g.node_count());
  for (const auto& e : g.edges()) {
    const auto& s = l.ground.steps;
    auto time = [&](int n) { return graph::at_of(n) == At::start ? s[graph::step_of(n)].start : s[graph::step_of(n)].end(); };
    EXPECT_LE(time(e.from), time(e.to) + 0.001 + 1e-9) << plan_path << " " << e.fact;
  }
  });
  EXPECT_EQ(plans, 47);
}

TEST(PlanGraph, AConditionOnADerivedFactFollowsWhatItIsDerivedFrom) {
  // r2 may go to the lab once the door r1 opens makes the lab reachable: the derived
  // (reachable r2 lab) links the go to the door's END. r2's inspection is independent of r1.
  const auto d = std::filesystem::path(PAREX_SOURCE_DIR) / "tests/data/derived";
  const auto loaded = pddl::load_plan_texts(
      "doors-domain.pddl", pddl::load_source((d / "doors-domain.pddl").string())->text, "two.pddl",
      "(define (problem two) (:domain doors) (:objects hall lab - room r1 r2 - robot)\n"
      " (:init (at r1 hall) (at r2 hall) (door hall lab)) (:goal (and (at r2 lab) (inspected hall))))",
      "two.plan", "0.000: (open-door r1 hall lab) [2]\n0.000: (inspect r2 hall) [1]\n2.001: (go r2 hall lab) [3]\n");
  const auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
  const auto rows = test::order_edges(g);
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{0, E, 2, S, C}), rows.end());
  EXPECT_NE(std::find(rows.begin(), rows.end(), EdgeRow{1, E, 2, S, T}), rows.end());  // inspect needs r2 in the hall
  for (const auto& r : rows) EXPECT_FALSE(std::get<0>(r) + std::get<2>(r) == 1) << "open-door and inspect are independent";
}

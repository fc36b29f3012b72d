// Run metrics (bt::measure): makespan, the critical-path bound, the concurrency shares — also
// for the step records a resumed run produces (steps done before the crash sit at time 0).
#include <gtest/gtest.h>

#include <numeric>

#include "../graph/graph_fixtures.hpp"
#include "parex/bt/trace.hpp"
#include "parex/sim/simulation.hpp"

using namespace parex;

namespace {

// A chain of three 1 s steps: t0 -> t1 -> t2 -> t3.
const char* kChain = "0.000: (make t0 t1) [1]\n1.001: (make t1 t2) [1]\n2.002: (make t2 t3) [1]\n";

double share_sum(const bt::RunMetrics& m) { return std::accumulate(std::begin(m.share), std::end(m.share), 0.0); }

}  // namespace

TEST(RunMetrics, ResumedRunCountsOnlyTheWorkLeft) {
  const auto b = test::tokens(kChain);
  sim::SimulatedFleet fleet({1.0, 1.0, 1.0});
  bt::Runtime runtime(b.loaded.task, b.loaded.ground, b.graph, fleet, fleet);
  bt::RunOptions o;
  o.resume_succeeded = {0};  // step 0 had succeeded before the crash
  const bt::RunResult r = runtime.run(o);
  ASSERT_TRUE(r.success) << r.failure;
  ASSERT_TRUE(r.steps[0].resumed);
  EXPECT_EQ(r.steps[0].start, 0.0);
  EXPECT_EQ(r.steps[0].done, 0.0);
  EXPECT_EQ(fleet.started_count(0), 0);

  const bt::RunMetrics m = bt::measure(b.graph, r.steps);
  EXPECT_DOUBLE_EQ(m.makespan, 2.0);
  EXPECT_DOUBLE_EQ(m.realised[0], 0.0);
  EXPECT_DOUBLE_EQ(m.realised[1], 1.0);
  EXPECT_DOUBLE_EQ(m.bound, 2.0);
  EXPECT_DOUBLE_EQ(m.ratio, 1.0);
  // One step ran at every moment of this run; the resumed one never counts as running.
  EXPECT_DOUBLE_EQ(m.share[0], 0.0);
  EXPECT_DOUBLE_EQ(m.share[1], 1.0);
  EXPECT_NEAR(share_sum(m), 1.0, 1e-12);
}

TEST(RunMetrics, AdoptedStepRunsFromTheResumeUntilItsAgentReportsDone) {
  // Two independent steps: step 0 adopted from its agent (START before the crash, done at
  // 0.5 in the new run), step 1 started fresh at 0 and done at 1; step 2 had succeeded.
  const auto b = test::tokens("0.000: (make t0 t1) [1]\n0.000: (make t0 t2) [1]\n0.000: (make t0 t3) [1]\n");
  std::vector<bt::StepRecord> steps(3);
  steps[0] = {bt::StepState::succeeded, 0.0, 0.5, 0.5, "a", true};
  steps[1] = {bt::StepState::succeeded, 0.0, 1.0, 1.0, "b", false};
  steps[2] = {bt::StepState::succeeded, 0.0, 0.0, 0.0, "c", true};
  const bt::RunMetrics m = bt::measure(b.graph, steps);
  EXPECT_DOUBLE_EQ(m.makespan, 1.0);
  EXPECT_DOUBLE_EQ(m.bound, 1.0);
  EXPECT_DOUBLE_EQ(m.share[2], 0.5);  // both running until 0.5
  EXPECT_DOUBLE_EQ(m.share[1], 0.5);
  EXPECT_DOUBLE_EQ(m.share[0], 0.0);
  EXPECT_NEAR(share_sum(m), 1.0, 1e-12);
}

TEST(RunMetrics, BackToBackStepsNeverCountBelowZero) {
  // Step 1 starts the instant step 0 is done, and a zero-length step sits at that instant.
  const auto b = test::tokens("0.000: (make t0 t1) [1]\n1.001: (make t1 t2) [1]\n1.001: (quick t1 t3) [1]\n");
  std::vector<bt::StepRecord> steps(3);
  steps[0] = {bt::StepState::succeeded, 0.0, 1.0, 1.0, "a", false};
  steps[1] = {bt::StepState::succeeded, 1.0, 2.0, 2.0, "a", false};
  steps[2] = {bt::StepState::succeeded, 1.0, 1.0, 1.0, "b", false};
  const bt::RunMetrics m = bt::measure(b.graph, steps);
  EXPECT_DOUBLE_EQ(m.share[0], 0.0);
  EXPECT_DOUBLE_EQ(m.share[1], 1.0);
  EXPECT_NEAR(share_sum(m), 1.0, 1e-12);
}

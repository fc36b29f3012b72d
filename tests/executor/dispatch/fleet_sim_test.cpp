// The dispatch policy over simulated fleets in virtual time (FleetSimulator): a thousand agents
// and ten thousand steps, the makespan against the plan's critical path (known before the run)
// and against the fleet's work bound, every step run once.
#include "parex/dispatch/fleet_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "parex/pddl/loader.hpp"
#include "parex/sim/lattice.hpp"

namespace parex::dispatch {
namespace {

struct Lattice {
  pddl::LoadedPlan loaded;
  graph::PlanGraph graph;
};

Lattice lattice(int width, int depth, bool robot_bound) {
  sim::Lattice l;
  l.width = width;
  l.depth = depth;
  l.robot_bound = robot_bound;
  const auto f = sim::make_lattice(l);
  auto loaded = pddl::load_plan_texts("lattice-domain.pddl", f.domain, "lattice-problem.pddl", f.problem, "lattice.plan", f.plan);
  auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
  return {std::move(loaded), std::move(g)};
}

std::vector<SimAgentSpec> fleet(int agents, int width, bool robot_bound) {
  sim::Lattice l;
  l.width = width;
  l.robot_bound = robot_bound;
  std::vector<SimAgentSpec> out;
  for (int i = 0; i < agents; ++i) {
    SimAgentSpec a;
    a.id = sim::lattice_agent_id(i);
    for (const auto& c : sim::lattice_capabilities(l, i)) a.capabilities.push_back(bus::parse_capability(c));
    out.push_back(std::move(a));
  }
  return out;
}

FleetRun run(const Lattice& l, const std::vector<SimAgentSpec>& agents, FleetSimOptions o = {}) {
  return simulate_fleet(l.loaded.task, l.loaded.ground, l.graph, agents, o);
}

void expect_every_step_once(const FleetRun& r, int steps) {
  ASSERT_TRUE(r.result.success) << r.result.failure;
  EXPECT_EQ(r.steps_started_twice, 0);
  EXPECT_EQ(static_cast<int>(r.result.steps.size()), steps);
}

// The plan's critical path is `depth` plan seconds; zero latency: the policy alone decides.
TEST(FleetSimulator, AThousandInterchangeableAgentsRunTenThousandStepsAtTheCriticalPath) {
  const auto l = lattice(100, 100, false);
  const auto r = run(l, fleet(1000, 100, false));
  expect_every_step_once(r, 10000);
  EXPECT_NEAR(r.makespan, r.critical_path, 1e-6);
  // A few asked per step (max_bidders), not the thousand.
  EXPECT_LE(r.counts.calls, 10000u * 8u);
}

TEST(FleetSimulator, AThousandWideLayerOfAThousandAgentsRunsAtTheCriticalPath) {
  // Every agent is needed in every layer: a step won ahead must go to an agent that is free
  // when the step is enabled, or a layer waits.
  const auto l = lattice(1000, 10, false);
  const auto r = run(l, fleet(1000, 1000, false));
  expect_every_step_once(r, 10000);
  EXPECT_NEAR(r.makespan, r.critical_path, 1e-6);
}

TEST(FleetSimulator, AThousandRobotBoundAgentsRunTheirOwnStepsAtTheCriticalPath) {
  const auto l = lattice(1000, 10, true);
  const auto agents = fleet(1000, 1000, true);
  const auto r = run(l, agents);
  expect_every_step_once(r, 10000);
  EXPECT_NEAR(r.makespan, r.critical_path, 1e-6);
  EXPECT_EQ(r.counts.calls, 0u) << "a step only one agent can do is assigned without an auction";
  for (std::size_t s = 0; s < r.result.steps.size(); ++s) {
    const auto& step = l.loaded.ground.steps[s];
    const std::string robot = l.loaded.task.object_name(step.action.args.front());
    EXPECT_EQ(r.result.steps[s].agent, "a" + robot.substr(1)) << "step " << s << " ran on another robot";
  }
}

TEST(FleetSimulator, FewerAgentsThanALayerNeedsRunAtTheirWorkBound) {
  // 50 agents, layers of 100 one-second steps: no schedule beats the work bound, 2 s a layer.
  const auto l = lattice(100, 10, false);
  const auto r = run(l, fleet(50, 100, false));
  expect_every_step_once(r, 1000);
  const double work_bound = 1000.0 / 50.0;
  EXPECT_NEAR(r.makespan, work_bound, 1e-6);
}

TEST(FleetSimulator, EachLayerCostsTheTwoMessagesOfAStepWonAhead) {
  // With latency, a step won ahead starts one message after the END it waits for is heard: the
  // agent's report of that END, then the start call. Bidding is hidden behind the work.
  FleetSimOptions o;
  o.latency = 0.005;
  const auto l = lattice(100, 20, false);
  const auto r = run(l, fleet(200, 100, false), o);
  expect_every_step_once(r, 2000);
  // The first layer is auctioned at the start (call, bid, award, report back: four messages).
  const double bound = r.critical_path + 4 * o.latency + (20 - 1) * 2 * o.latency + o.latency;
  EXPECT_GE(r.makespan, r.critical_path + 20 * 2 * o.latency - 1e-6);
  EXPECT_LE(r.makespan, bound + 1e-6);
}

TEST(FleetSimulator, WithoutBiddingAheadEveryLayerPaysItsAuction) {
  // The check above can fail: off, each layer's steps are auctioned when they are enabled.
  FleetSimOptions o;
  o.latency = 0.005;
  o.dispatch.bid_ahead = false;
  const auto l = lattice(100, 20, false);
  const auto r = run(l, fleet(200, 100, false), o);
  expect_every_step_once(r, 2000);
  EXPECT_GE(r.makespan, r.critical_path + 20 * 4 * o.latency - 1e-6);
}

}  // namespace
}  // namespace parex::dispatch

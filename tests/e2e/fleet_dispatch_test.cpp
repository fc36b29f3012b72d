// Dispatch at fleet scale, on processes over loopback DDS: the bound is made of the agents' own
// working times (with fixed durations it is the plan's critical path exactly), no first call is
// lost to discovery, and simultaneous calls spread over idle agents. Each test starts agent
// processes and one executor on its own domain id; ChildProcess kills them all on destruction.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <thread>

#include "child_process.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/bt/trace.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/sim/lattice.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kSciRoc;

fs::path temp_path(const std::string& name) { return fs::temp_directory_path() / ("parex-fleet-" + std::to_string(::getpid()) + "-" + name); }

// The plan's critical path at planned durations: known before the run.
double planned_bound(const std::string& domain, const std::string& problem, const std::string& plan) {
  auto loaded = pddl::load_plan_files(domain, problem, plan);
  const auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
  return graph::critical_path(g, graph::planned_durations(g)).bound;
}

// "makespan M  bound B  ratio R  overhead O plan s" from the executor's summary.
std::optional<std::pair<double, double>> makespan_and_bound(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(R"(makespan ([0-9.]+)  bound ([0-9.]+)  ratio [0-9.]+  overhead -?[0-9.]+ plan s)"))) return std::nullopt;
  return std::make_pair(std::stod(m[1]), std::stod(m[2]));
}

struct Lattice {
  fs::path domain, problem, plan;
};

Lattice write_lattice(const sim::Lattice& l, const std::string& name) {
  const auto files = sim::make_lattice(l);
  Lattice out{temp_path(name + "-domain.pddl"), temp_path(name + "-problem.pddl"), temp_path(name + ".plan")};
  std::ofstream(out.domain) << files.domain;
  std::ofstream(out.problem) << files.problem;
  std::ofstream(out.plan) << files.plan;
  return out;
}

}  // namespace

// With agents whose steps take exactly their planned durations, the bound the executor prints
// is the plan's critical path at planned durations (to the printed digit): the bidding, the
// wire and the queueing are overhead, never work.
TEST(WorkingTime, WithFixedDurationsTheBoundIsThePlansCriticalPath) {
  const int d = test::domain::id();
  auto fleet = test::sciroc_agents("fastdds", d, 0.05, {"--durations", "fixed"});
  const auto dom = (kSciRoc / "domain.pddl").string(), prob = (kSciRoc / "problem-3.pddl").string(), plan = (kSciRoc / "plan-3.plan").string();
  const auto trace = temp_path("fixed.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {dom, prob, plan, "--domain-id", std::to_string(d), "--time-scale", "0.05",
                                                     "--wait-agents", "4", "--agent-timeout", "30", "--trace", trace.string(), "-q"});
  const std::string out = exec.read_all(90s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  const auto mb = makespan_and_bound(out);
  ASSERT_TRUE(mb) << out;
  const double expected = planned_bound(dom, prob, plan);
  EXPECT_NEAR(mb->second, expected, 0.0005) << out;
  EXPECT_GE(mb->first, mb->second) << out;
  // Every done event carries the agent's working time: the planned duration.
  auto loaded = pddl::load_plan_files(dom, prob, plan);
  int dones = 0;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event != "done") continue;
    ++dones;
    EXPECT_NEAR(r.work, loaded.ground.steps[static_cast<std::size_t>(r.step)].duration, 1e-6) << "step " << r.step;
  }
  EXPECT_EQ(dones, static_cast<int>(loaded.ground.steps.size()));
  fs::remove(trace);
}

// Agents up before the executor, no --wait-agents: the executor's first calls go out just
// after discovery. Every step gets its assignment within 100 ms wall of its START (a lost first
// call not sent again would cost the whole bid timeout, here 5 s, so a lost call cannot hide).
class FirstCall : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(FirstCall, NoStepWaitsForItsAssignment) {
  const auto [exec_vendor, agent_vendor] = GetParam();
  const int d = test::domain::id((exec_vendor == "cyclonedds") * 2 + (agent_vendor == "cyclonedds"));
  const double scale = 0.05;
  auto fleet = test::sciroc_agents(agent_vendor, d, scale, {"--durations", "fixed"});
  std::this_thread::sleep_for(3s);  // the agents are up and announced before the executor starts
  const auto trace = temp_path("first-call-" + exec_vendor + "-" + agent_vendor + ".jsonl");
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--dds", exec_vendor, "--domain-id", std::to_string(d), "--time-scale", std::to_string(scale), "--bid-timeout",
                           "5", "--trace", trace.string(), "-q"});
  const std::string out = exec.read_all(120s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  // A step waits for its assignment from its START (the trace's start event: enabled, handed
  // to the dispatcher) to the award it runs under; one won ahead of its START waits not at all.
  std::map<int, double> started, assigned;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "start") started.try_emplace(r.step, r.t);
    if (r.event == "assign") assigned[r.step] = r.t;  // the last one: a rebid replaces it
  }
  ASSERT_EQ(started.size(), 26u);
  double worst = 0;
  int worst_step = -1;
  for (const auto& [step, t] : started) {
    ASSERT_TRUE(assigned.count(step)) << "step " << step << " never assigned";
    const double wall = std::max(0.0, assigned[step] - t) * scale;
    if (wall > worst) {
      worst = wall;
      worst_step = step;
    }
  }
  std::printf("slowest assignment: step %d, %.1f ms after its call\n", worst_step, worst * 1000);
  EXPECT_LE(worst, 0.100) << "step " << worst_step << " waited " << worst * 1000 << " ms for its assignment\n" << out;
  fs::remove(trace);
}

INSTANTIATE_TEST_SUITE_P(VendorPairs, FirstCall,
                         ::testing::Values(std::make_pair(std::string("fastdds"), std::string("fastdds")),
                                           std::make_pair(std::string("cyclonedds"), std::string("cyclonedds")),
                                           std::make_pair(std::string("fastdds"), std::string("cyclonedds")),
                                           std::make_pair(std::string("cyclonedds"), std::string("fastdds"))),
                         [](const auto& info) { return info.param.first + "_to_" + info.param.second; });

// Twenty interchangeable agents and a lattice twenty steps wide: the calls of a layer close
// together, and the awards spread them — every layer's steps go to twenty distinct agents, so
// no step queues behind another while a capable agent is idle. A plan second is a second of wall
// time here, so that a layer's auctions all end within one step's duration even on a
// loaded 2-core machine (21 processes woken by every call); with shorter steps an agent that
// has already finished may rightly win a second step of the same layer. Auctions at enabling
// only (--no-bid-ahead): the awards of calls that close together are what this pins. Each call
// asks a few of the twenty (--max-bidders 8, --ask-all-up-to 0, the default since it was 32);
// an award whose bidders were all taken by the awards before it asks agents not asked that would
// start it sooner.
TEST(FairAwards, EveryLayerOfATwentyWideLatticeGoesToTwentyDistinctAgents) {
  const int d = test::domain::id();
  const sim::Lattice l{20, 3, false};
  const std::string scale = "1";
  const auto files = write_lattice(l, "fair");
  std::vector<std::unique_ptr<test::ChildProcess>> fleet;
  for (int i = 0; i < 20; ++i) {
    std::vector<std::string> args{"--id", sim::lattice_agent_id(i), "--domain-id", std::to_string(d), "--time-scale", scale, "--durations", "fixed"};
    for (const auto& c : sim::lattice_capabilities(l, i)) {
      args.push_back("--can");
      args.push_back(c);
    }
    fleet.push_back(test::agent(args));
  }
  const auto trace = temp_path("fair.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {files.domain.string(), files.problem.string(), files.plan.string(), "--domain-id",
                                                     std::to_string(d), "--time-scale", scale, "--wait-agents", "20", "--agent-timeout",
                                                     "60", "--trace", trace.string(), "--no-bid-ahead", "--ask-all-up-to", "0", "-q"});
  const std::string out = exec.read_all(120s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  std::map<int, std::set<std::string>> agents_of_layer;
  int assigns = 0;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event != "assign") continue;
    ++assigns;
    agents_of_layer[r.step / l.width].insert(r.agent);
  }
  EXPECT_EQ(assigns, l.width * l.depth);
  for (const auto& [layer, agents] : agents_of_layer) EXPECT_EQ(agents.size(), 20u) << "layer " << layer + 1 << "\n" << out;
  for (const auto& p : {files.domain, files.problem, files.plan, trace}) fs::remove(p);
}

// Robot-bound steps (each robot's own actions): once an agent answered a ping on its channel,
// its assignments and the calls for bids only it can answer travel there. A reader of the
// fleet's calls alone then sees fewer of them than an observer of every channel, which sees them
// all; the run completes. With every call written to the fleet (--no-direct-calls) both would see the
// same calls.
class AgentChannels : public ::testing::TestWithParam<std::string> {};

TEST_P(AgentChannels, ARobotsStepsAreCalledOnItsChannelNotToTheWholeFleet) {
  const std::string vendor = GetParam();
  const int d = test::domain::id(vendor == "cyclonedds");
  const sim::Lattice l{2, 30, true};
  const auto files = write_lattice(l, "channels-" + vendor);
  auto watch = bus::make_bus(bus::parse_vendor(vendor), {d, "", 1000ms});
  test::Collector<bus::Call> fleet_only, every_channel;
  auto r1 = watch->reader<bus::Call>(fleet_only.handlers());
  auto r2 = watch->call_reader_for(every_channel.handlers(), {"*"});
  std::vector<std::unique_ptr<test::ChildProcess>> fleet;
  for (int i = 0; i < l.width; ++i) {
    std::vector<std::string> args{"--id", sim::lattice_agent_id(i), "--dds", vendor, "--domain-id", std::to_string(d), "--time-scale", "0.05",
                                  "--durations", "fixed"};
    for (const auto& c : sim::lattice_capabilities(l, i)) {
      args.push_back("--can");
      args.push_back(c);
    }
    fleet.push_back(test::agent(args));
  }
  test::ChildProcess exec(kBin + "/parex-executor", {files.domain.string(), files.problem.string(), files.plan.string(), "--dds", vendor,
                                                     "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "2",
                                                     "--agent-timeout", "60", "-q"});
  const std::string out = exec.read_all(120s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  std::this_thread::sleep_for(500ms);  // the last calls reach our readers
  auto addressed = [](test::Collector<bus::Call>& c) {
    return c.count_if([](const bus::Call& s) { return s.step_id >= 0 && s.kind != bus::CallKind::call_for_bids; });
  };
  const std::size_t everywhere = addressed(every_channel), on_fleet = addressed(fleet_only);
  EXPECT_GE(everywhere, static_cast<std::size_t>(l.width * l.depth)) << "the observer of every channel missed assignments\n" << out;
  EXPECT_LT(on_fleet, everywhere / 2) << "most assignments still went to the whole fleet (" << on_fleet << " of " << everywhere << ")\n" << out;
  for (const auto& p : {files.domain, files.problem, files.plan}) fs::remove(p);
}

INSTANTIATE_TEST_SUITE_P(Vendors, AgentChannels, ::testing::Values("fastdds", "cyclonedds"));

// Several hosts on one machine: network namespaces joined by veth pairs (NetnsRig), the
// executor in one, an agent in another, default DDS discovery over the link. Skipped, with the
// reason, where namespaces cannot be made. The rig removes its namespaces; every process is
// stopped by the test.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <thread>

#include "child_process.hpp"
#include "netns.hpp"
#include "parex/bt/trace.hpp"
#include "parex/pddl/loader.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kBidding;

std::unique_ptr<test::ChildProcess> start_in(const test::NetnsRig& rig, int host, std::vector<std::string> argv) {
  auto [program, args] = rig.command(host, argv);
  return std::make_unique<test::ChildProcess>(program, args);
}


}  // namespace

TEST(MultiHost, ExecutorOnFastDdsAndAgentOnCycloneDdsOnTwoHosts) {
  std::string why;
  auto rig = test::NetnsRig::create(2, 201, why);
  if (!rig) GTEST_SKIP() << why;
  auto agent = start_in(*rig, 1, {kBin + "/parex-agent", "--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--dds",
                                  "cyclonedds", "--domain-id", "7", "--time-scale", "0.1"});
  auto exec = start_in(*rig, 0, {kBin + "/parex-executor", (kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(),
                                 (kBidding / "plan.plan").string(), "--domain-id", "7", "--time-scale", "0.1", "--wait-agents", "1",
                                 "--agent-timeout", "30", "-q"});
  const std::string out = exec->read_all(60s);
  EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("ratio"), std::string::npos) << out;
}

// Fault: the link between the executor's host and the agent's is cut for 3 s while the agent
// runs a 2 s step. Expected (pinned): the executor hears nothing for longer than its silence
// bound (lease + 1 s), calls for bids again, and when the link is back the agent answers and
// reports the step it already finished under the new call instead of running it again — the
// plan completes and the step ran exactly once.
TEST(MultiHost, LinkCutWhileAStepRunsCompletesWithNothingRunTwice) {
  std::string why;
  auto rig = test::NetnsRig::create(2, 202, why);
  if (!rig) GTEST_SKIP() << why;
  const fs::path trace = fs::temp_directory_path() / ("parex-linkcut-" + std::to_string(::getpid()) + ".jsonl");
  auto agent = start_in(*rig, 1, {kBin + "/parex-agent", "--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id",
                                  "8", "--time-scale", "2"});
  auto exec = start_in(*rig, 0, {kBin + "/parex-executor", (kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(),
                                 (kBidding / "plan.plan").string(), "--domain-id", "8", "--time-scale", "2", "--wait-agents", "1",
                                 "--agent-timeout", "30", "--bid-timeout", "2", "--bid-retries", "5", "--trace", trace.string(), "-q"});
  // wait for the step to start, then cut
  ASSERT_TRUE(test::wait_for_trace_event(trace, "assign", 40s));
  std::this_thread::sleep_for(300ms);
  rig->cut(1);
  std::this_thread::sleep_for(3s);
  rig->restore(1);
  const std::string out = exec->read_all(60s);
  EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  std::map<std::string, int> events;
  for (const auto& r : bt::read_trace(trace.string())) ++events[r.event];
  EXPECT_GE(events["rebid"], 1) << "the cut went unnoticed";
  EXPECT_EQ(events["end"], 1);
  kill(agent->pid(), SIGTERM);
  const std::string agent_out = agent->read_all(10s);
  EXPECT_NE(agent_out.find("stopped after 1 step(s)"), std::string::npos) << agent_out;
  if (!HasFailure()) fs::remove(trace);
}

// Robots on Wi-Fi: each side of the link drops a fifth of the UDP it sends (PAREX_TEST_LOSS
// overrides the share). The SciRoc run for two robots completes with every step started and
// ended exactly once, on both vendors; the executor's summary (its overhead over the bound)
// is printed for the record, not asserted (a benchmark's business).
class LossyLink : public ::testing::TestWithParam<const char*> {};

TEST_P(LossyLink, TwentyPercentUdpLossEachWayCompletesWithEveryStepOnce) {
  const std::string vendor = GetParam();
  std::string why;
  auto rig = test::NetnsRig::create(2, vendor == "fastdds" ? 203 : 204, why);
  if (!rig) GTEST_SKIP() << why;
  const char* env = std::getenv("PAREX_TEST_LOSS");
  const double share = env ? std::atof(env) : 0.2;
  if (share > 0 && !rig->lose(1, share, why)) GTEST_SKIP() << why;
  const int domain = vendor == "fastdds" ? 9 : 10;
  const fs::path trace = fs::temp_directory_path() / ("parex-lossy-" + vendor + "-" + std::to_string(::getpid()) + ".jsonl");
  const auto sciroc = fs::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";
  auto agents = start_in(*rig, 1, {kBin + "/parex-agent", "--fleet", (sciroc / "fleet.yaml").string(), "--id", "robot1", "robot2", "diners",
                                   "--dds", vendor, "--domain-id", std::to_string(domain), "--time-scale", "0.1", "--durations", "fixed"});
  auto exec = start_in(*rig, 0, {kBin + "/parex-executor", (sciroc / "domain.pddl").string(), (sciroc / "problem-2.pddl").string(),
                                 (sciroc / "plan-2.plan").string(), "--dds", vendor, "--domain-id", std::to_string(domain), "--time-scale",
                                 "0.1", "--wait-agents", "3", "--agent-timeout", "60", "--trace", trace.string(), "-q"});
  const std::string out = exec->read_all(180s);
  ASSERT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  std::map<int, int> starts, ends;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "start") ++starts[r.step];
    if (r.event == "end") ++ends[r.step];
  }
  const auto plan = pddl::load_plan_files((sciroc / "domain.pddl").string(), (sciroc / "problem-2.pddl").string(), (sciroc / "plan-2.plan").string());
  EXPECT_EQ(starts.size(), plan.ground.steps.size());
  for (const auto& [step, n] : starts) EXPECT_EQ(n, 1) << "step " << step << " started " << n << " times";
  for (const auto& [step, n] : ends) EXPECT_EQ(n, 1) << "step " << step << " ended " << n << " times";
  EXPECT_EQ(ends.size(), starts.size());
  std::cout << vendor << " at " << share * 100 << " % loss each way: " << out.substr(out.find("makespan") == std::string::npos ? 0 : out.find("makespan"));
  if (!HasFailure()) fs::remove(trace);
}

INSTANTIATE_TEST_SUITE_P(Vendors, LossyLink, ::testing::Values("fastdds", "cyclonedds"), [](const auto& info) { return std::string(info.param); });

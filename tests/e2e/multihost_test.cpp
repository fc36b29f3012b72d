// Several hosts on one machine: network namespaces joined by veth pairs (NetnsRig), the
// executor in one, an agent in another, default DDS discovery over the link. Skipped, with the
// reason, where namespaces cannot be made. The rig removes its namespaces; every process is
// stopped by the test.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <map>
#include <thread>

#include "child_process.hpp"
#include "netns.hpp"
#include "parex/bt/trace.hpp"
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

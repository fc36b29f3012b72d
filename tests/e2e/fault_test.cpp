// Faults on real processes: an agent SIGKILLed (by itself, --crash-after) mid-step, with and
// without a second capable agent; SIGINT to the executor mid-run. Each test states the fault,
// the expectation, and bounds every wait; every process is stopped by the test.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <map>
#include <regex>
#include <thread>

#include "child_process.hpp"
#include "domains.hpp"
#include "parex/bt/trace.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kBidding;
using test::kSciRoc;


fs::path temp_file(const std::string& name) { return fs::temp_directory_path() / ("parex-fault-" + std::to_string(::getpid()) + "-" + name); }

}  // namespace

// Fault: the winning agent dies (abort) halfway through the step; a second capable agent is up.
// Expected: the executor notices within the lease, calls for bids again, the other agent runs
// the step; the plan completes and the step ended exactly once.
TEST(AgentLoss, KilledAgentMidStepIsReplacedByRebidding) {
  const int d = test::domain::id();
  test::ChildProcess doomed(kBin + "/parex-agent", {"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id",
                                                    std::to_string(d), "--time-scale", "0.5", "--crash-after", "1", "--lease", "300"});
  test::ChildProcess backup(kBin + "/parex-agent", {"--fleet", (kBidding / "slow.yaml").string(), "--id", "alpha", "--domain-id",
                                                    std::to_string(d), "--time-scale", "0.05", "--lease", "300"});
  const auto trace = temp_file("rebid.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(), (kBidding / "plan.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "2", "--agent-timeout", "30",
                           "--trace", trace.string(), "--lease", "300", "-q"});
  const auto t0 = std::chrono::steady_clock::now();
  const std::string out = exec.read_all(60s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  // the loss is noticed within the lease plus a margin (the whole run: well under 10 s)
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  std::map<std::string, int> events;
  std::vector<std::string> assigned;
  for (const auto& r : bt::read_trace(trace.string())) {
    ++events[r.event];
    if (r.event == "assign") assigned.push_back(r.agent);
  }
  EXPECT_EQ(assigned, (std::vector<std::string>{"zeta", "alpha"}));
  EXPECT_EQ(events["rebid"], 1);
  EXPECT_EQ(events["start"], 1);
  EXPECT_EQ(events["end"], 1);
  EXPECT_EQ(doomed.wait_exit(5s).value_or(0), 128 + SIGABRT);
  fs::remove(trace);
}

// Fault: the only capable agent dies mid-step, --on-agent-loss fail.
// Expected: exit 1 within the lease plus a bounded margin, naming the agent and the step.
TEST(AgentLoss, WithFailPolicyThePlanFailsNamingAgentAndStep) {
  const int d = test::domain::id();
  test::ChildProcess doomed(kBin + "/parex-agent", {"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id",
                                                    std::to_string(d), "--time-scale", "1", "--crash-after", "1", "--lease", "300"});
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(), (kBidding / "plan.plan").string(),
                           "--domain-id", std::to_string(d), "--wait-agents", "1", "--agent-timeout", "30", "--on-agent-loss", "fail", "--lease", "300", "-q"});
  const std::string out = exec.read_all(60s);
  EXPECT_EQ(exec.wait_exit(10s).value_or(-1), 1) << out;
  EXPECT_NE(out.find("agent zeta lost liveliness while running step 0 (move r home depot)"), std::string::npos) << out;
  EXPECT_NE(out.find("0 of 1 steps succeeded"), std::string::npos) << out;
}

// Fault: SIGINT to the executor mid-run. Expected: running steps are cancelled at the agents,
// the trace is written (with the cancel events) and the executor exits 1 with a summary.
TEST(Cancel, SigintCancelsRunningStepsAndExitsOne) {
  const int d = test::domain::id();
  auto fleet = test::sciroc_agents("fastdds", d, 0.2);
  const auto trace = temp_file("cancel.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.2", "--wait-agents", "4", "--agent-timeout", "30",
                           "--trace", trace.string(), "-q"});
  // Wait until steps run (the trace shows starts), then interrupt.
  ASSERT_TRUE(test::wait_for_trace_event(trace, "start", 30s));
  std::this_thread::sleep_for(300ms);
  kill(exec.pid(), SIGINT);
  const std::string out = exec.read_all(30s);
  EXPECT_EQ(exec.wait_exit(10s).value_or(-1), 1) << out;
  EXPECT_NE(out.find("FAILED: interrupted by a signal"), std::string::npos) << out;
  EXPECT_NE(out.find("steps succeeded (no bound: the run did not complete)"), std::string::npos) << out;
  int cancels = 0;
  for (const auto& r : bt::read_trace(trace.string())) cancels += r.event == "cancel";
  EXPECT_GE(cancels, 1);
  fs::remove(trace);
}

// Fault: SIGKILL of the executor mid-plan, then `--resume RUN_ID` in a new executor.
// Expected: the plan completes; no step ran twice — checked on the agents' own tallies, which
// must add up to the plan's 26 steps exactly.
TEST(ExecutorCrash, ResumeCompletesThePlanWithNoStepRunTwice) {
  const int d = test::domain::id();
  auto fleet = test::sciroc_agents("fastdds", d, 0.2);
  const std::string common = (kSciRoc / "domain.pddl").string() + " " + (kSciRoc / "problem-3.pddl").string() + " " +
                             (kSciRoc / "plan-3.plan").string() + " --domain-id " + std::to_string(d) +
                             " --time-scale 0.2 --wait-agents 4 --agent-timeout 30 -q";
  // stderr joined to stdout: the run id is printed there first
  test::ChildProcess first("/bin/sh", {"-c", "exec " + kBin + "/parex-executor " + common + " 2>&1"});
  auto line = first.read_line(30s);
  ASSERT_TRUE(line && line->rfind("run ", 0) == 0) << line.value_or("(nothing)");
  const std::string run = line->substr(4);
  std::this_thread::sleep_for(2500ms);  // the run takes ~6 s: part of it is done, part running
  first.kill_hard();
  test::ChildProcess second(kBin + "/parex-executor",
                            {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                             "--domain-id", std::to_string(d), "--time-scale", "0.2", "--wait-agents", "4", "--agent-timeout", "30",
                             "--resume", run, "-q"});
  const std::string out = second.read_all(60s);
  ASSERT_EQ(second.wait_exit(10s).value_or(-1), 0) << out;
  int total = 0;
  for (auto& a : fleet) {
    kill(a->pid(), SIGTERM);
    const std::string said = a->read_all(10s);
    const auto at = said.find("stopped after ");
    ASSERT_NE(at, std::string::npos) << said;
    total += std::stoi(said.substr(at + 14));
  }
  EXPECT_EQ(total, 26) << "steps were run twice or not at all";
}

// Fault: fewer agents than --wait-agents asks for (three started, one SIGKILLed before the
// executor starts). Expected: exit 1 within the agent timeout plus a bounded margin, with the
// one-line error that counts and names the agents seen — never a crash (the message is built
// from one copy of the agent list).
class TooFewAgents : public ::testing::TestWithParam<std::string> {};

TEST_P(TooFewAgents, ExecutorExitsOneNamingTheAgentsSeen) {
  const std::string vendor = GetParam();
  const int d = test::domain::id();
  auto fleet = test::sciroc_agents(vendor, d, 0.1);
  fleet[2]->kill_hard();  // robot3: gone before the executor's first ping
  const std::string cmd = kBin + "/parex-executor " + (kSciRoc / "domain.pddl").string() + " " + (kSciRoc / "problem-3.pddl").string() +
                          " " + (kSciRoc / "plan-3.plan").string() + " --dds " + vendor + " --domain-id " + std::to_string(d) +
                          " --wait-agents 4 --agent-timeout 6 -q";
  const auto t0 = std::chrono::steady_clock::now();
  test::ChildProcess exec("/bin/sh", {"-c", "exec " + cmd + " 2>&1"});  // the error goes to stderr
  const std::string out = exec.read_all(30s);
  const auto code = exec.wait_exit(10s);
  ASSERT_TRUE(code.has_value()) << "the executor did not exit\n" << out;
  EXPECT_EQ(*code, 1) << out;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 6s + 10s) << out;
  // Three live (a loaded machine may leave one of them unanswered in time: it is then named "(silent)").
  EXPECT_TRUE(std::regex_search(out, std::regex("parex-executor: error: only [0-3] of 4 agent\\(s\\) answered within 6\\.0 s: "))) << out;
  for (const char* id : {"robot1", "robot2", "diners"}) EXPECT_NE(out.find(id), std::string::npos) << id << " not named\n" << out;
}

INSTANTIATE_TEST_SUITE_P(Vendors, TooFewAgents, ::testing::Values("fastdds", "cyclonedds"),
                         [](const auto& info) { return info.param; });

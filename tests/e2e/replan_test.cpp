// Replanning on processes: the only agent fails one specific step (the road home -> depot is
// closed); with --replan the executor plans again from the state the run left, without that
// step, and reaches the goal through the yard under a new run id that names the old one.
// Nothing runs twice. Without --replan, and past --max-replans, the failure ends the run. What
// another robot is doing when the step fails is adopted by the new plan: not cancelled, not done again.
// parex-plan check-trace replays the chain of runs as one execution.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <map>

#include "child_process.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/bt/trace.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBidding;
using test::kBin;

const fs::path kReplan = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "replan";

fs::path temp_file(const std::string& name) { return fs::temp_directory_path() / ("parex-replan-" + std::to_string(::getpid()) + "-" + name); }

test::ChildProcess courier(int domain, const std::vector<std::string>& fail_on) {
  std::vector<std::string> args{"--id", "zeta", "--can", "move r * *", "--domain-id", std::to_string(domain), "--time-scale", "0.05",
                                "--durations", "fixed"};
  for (const auto& f : fail_on) {
    args.push_back("--fail-on");
    args.push_back(f);
  }
  return test::ChildProcess(kBin + "/parex-agent", args);
}

std::vector<std::string> executor_args(int domain, const fs::path& trace, std::vector<std::string> extra) {
  std::vector<std::string> a{(kBidding / "domain.pddl").string(), (kReplan / "problem.pddl").string(), (kReplan / "plan.plan").string(),
                             "--domain-id", std::to_string(domain), "--time-scale", "0.05", "--wait-agents", "1", "--agent-timeout", "30",
                             "--trace", trace.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// parex-plan check-trace on a chain: it passes (exit 0) and says `expected`; its verdict.
std::string expect_chain_checks(const fs::path& domain, const fs::path& problem, const fs::path& trace, const std::string& expected) {
  test::ChildProcess check(kBin + "/parex-plan", {"check-trace", domain.string(), problem.string(), trace.string()});
  const std::string verdict = check.read_all(30s);
  EXPECT_EQ(check.wait_exit(10s).value_or(-1), 0) << verdict;
  EXPECT_NE(verdict.find(expected), std::string::npos) << verdict;
  return verdict;
}

}  // namespace

TEST(Replan, AFailedStepIsPlannedAroundAndTheGoalIsReached) {
  const int d = test::domain::id();
  auto agent = courier(d, {"move r home depot"});
  const auto trace = temp_file("around.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", executor_args(d, trace, {"--replan"}));
  const std::string out = exec.read_all(90s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("replanning from the state"), std::string::npos) << out;
  EXPECT_NE(out.find("without (move r home depot)"), std::string::npos) << out;

  std::vector<std::string> runs;
  std::map<std::string, std::map<std::string, int>> events;  // run -> event -> count
  std::map<std::string, std::vector<std::string>> started;   // run -> actions started
  for (const auto& r : bt::read_trace(trace.string())) {
    if (runs.empty() || runs.back() != r.run) runs.push_back(r.run);
    ++events[r.run][r.event];
    if (r.event == "start") {
      std::string a = "(" + r.action;
      for (const auto& x : r.args) a += " " + x;
      started[r.run].push_back(a + ")");
    }
  }
  ASSERT_GE(runs.size(), 2u) << out;
  const std::string first = runs.front(), second = runs.back();
  EXPECT_NE(first, second);
  // The first run: its one step started, failed; then the replan record.
  EXPECT_EQ(started[first], (std::vector<std::string>{"(move r home depot)"}));
  EXPECT_EQ(events[first]["fail"], 1);
  EXPECT_EQ(events[first]["replan"], 1);
  // The second: through the yard, each step started and ended once, the closed road never again.
  EXPECT_EQ(started[second], (std::vector<std::string>{"(move r home yard)", "(move r yard depot)"}));
  EXPECT_EQ(events[second]["end"], 2);
  EXPECT_EQ(events[second]["fail"], 0);
  EXPECT_NE(out.find("replanned: 2 step(s)"), std::string::npos) << out;
  // The chain re-validates as one execution: the failed move left out, the goal reached.
  const std::string verdict = expect_chain_checks(kBidding / "domain.pddl", kReplan / "problem.pddl", trace,
                                                     "OK: 2 steps of 2 runs replanned in a chain");
  EXPECT_NE(verdict.find("step 0 (move) of run " + first + " never ended and was replanned"), std::string::npos) << verdict;
  fs::remove(trace);
}

TEST(Replan, WithoutReplanOrPastMaxReplansTheFailureEndsTheRun) {
  const int d = test::domain::id();
  // Both roads out of home are closed: the replan's plan fails too, and --max-replans 1 stops there.
  auto agent = courier(d, {"move r home depot", "move r home yard"});
  const auto trace = temp_file("limit.jsonl");
  {
    test::ChildProcess exec(kBin + "/parex-executor", executor_args(d, trace, {}));
    const std::string out = exec.read_all(60s);
    EXPECT_EQ(exec.wait_exit(10s).value_or(-1), 1) << out;
    EXPECT_EQ(out.find("replanning"), std::string::npos) << out;
  }
  test::ChildProcess exec(kBin + "/parex-executor", executor_args(d, trace, {"--max-replans", "1", "--replan", "builtin"}));
  const std::string out = exec.read_all(90s);
  EXPECT_EQ(exec.wait_exit(10s).value_or(-1), 1) << out;
  EXPECT_NE(out.find("without (move r home depot)"), std::string::npos) << out;
  EXPECT_NE(out.find("not replanning again: --max-replans 1 reached"), std::string::npos) << out;
  int starts = 0;
  for (const auto& r : bt::read_trace(trace.string())) starts += r.event == "start";
  EXPECT_EQ(starts, 2) << out;  // home -> depot once, home -> yard once: nothing twice
  fs::remove(trace);
}

// A replan adopts another robot's running move: r's road to the depot fails after 0.5 plan s
// while s is on its 4 s way to the yard. The new plan holds s's move under way (not cancelled,
// not started again: its agent's own tally says it ran one step), its END a happening of the new
// run, and r goes through the yard meanwhile. The chained trace re-validates. Both vendors.
class AdoptingReplan : public ::testing::TestWithParam<std::string> {};

TEST_P(AdoptingReplan, AnotherRobotsRunningMoveIsAdoptedNotCancelledNorRunAgain) {
  const int d = test::domain::id();
  const std::string vendor = GetParam();
  auto agent = [&](const char* id, const char* can, std::vector<std::string> extra) {
    std::vector<std::string> a{"--id", id, "--can", can, "--dds", vendor, "--domain-id", std::to_string(d), "--time-scale", "0.05",
                               "--durations", "fixed"};
    a.insert(a.end(), extra.begin(), extra.end());
    return std::make_unique<test::ChildProcess>(kBin + "/parex-agent", a);
  };
  auto zeta = agent("zeta", "move r * *", {"--fail-on", "move r home depot"});
  auto eta = agent("eta", "move s * *", {});
  const auto trace = temp_file("adopts-" + vendor + ".jsonl");
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kReplan / "pair-domain.pddl").string(), (kReplan / "pair-problem.pddl").string(), (kReplan / "pair.plan").string(),
                           "--dds", vendor, "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "2",
                           "--agent-timeout", "30", "--trace", trace.string(), "--replan"});
  const std::string out = exec.read_all(90s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("1 step(s) under way adopted"), std::string::npos) << out;
  std::vector<std::string> runs;
  std::map<std::string, std::map<std::string, int>> events;
  std::map<std::string, std::vector<std::string>> started, ended;
  std::vector<std::pair<int, int>> adopted;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "replan") {
      adopted = r.adopted;
      continue;
    }
    if (runs.empty() || runs.back() != r.run) runs.push_back(r.run);
    ++events[r.run][r.event];
    std::string a = "(" + r.action;
    for (const auto& x : r.args) a += " " + x;
    if (r.event == "start") started[r.run].push_back(a + ")");
    if (r.event == "end") ended[r.run].push_back(a + ")");
  }
  ASSERT_EQ(runs.size(), 2u) << out;
  const std::string first = runs.front(), second = runs.back();
  EXPECT_EQ(events[first]["fail"], 1);
  EXPECT_EQ(events[first]["cancel"], 0) << "s's move was cancelled instead of adopted";
  EXPECT_TRUE(ended[first].empty()) << "the first run waited for s's move";
  ASSERT_EQ(adopted.size(), 1u);
  EXPECT_EQ(adopted[0].first, 1);  // pair.plan's step 1, (move s home yard)
  // The new run starts only r's moves; s's adopted move ends in it.
  EXPECT_EQ(started[second], (std::vector<std::string>{"(move r home yard)", "(move r yard depot)"}));
  EXPECT_EQ(ended[second], (std::vector<std::string>{"(move s home yard)", "(move r home yard)", "(move r yard depot)"}));
  expect_chain_checks(kReplan / "pair-domain.pddl", kReplan / "pair-problem.pddl", trace, "OK: 3 steps of 2 runs");
  // The agents' own tallies: s's move ran once; r's failed move and its two others, three.
  ::kill(eta->pid(), SIGTERM);
  ::kill(zeta->pid(), SIGTERM);
  const std::string eta_said = eta->read_all(20s), zeta_said = zeta->read_all(20s);
  EXPECT_NE(eta_said.find("parex-agent eta: stopped after 1 step(s)"), std::string::npos) << eta_said;
  EXPECT_NE(zeta_said.find("parex-agent zeta: stopped after 3 step(s)"), std::string::npos) << zeta_said;
  fs::remove(trace);
}

INSTANTIATE_TEST_SUITE_P(Vendors, AdoptingReplan, ::testing::Values("fastdds", "cyclonedds"),
                         [](const auto& info) { return info.param; });

// --sim replans with the same loop, in virtual time: --fail-on fails the simulated step.
TEST(Replan, InVirtualTimeAFailedStepIsPlannedAroundAndTheChainChecks) {
  const auto trace = temp_file("sim.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {(kBidding / "domain.pddl").string(), (kReplan / "problem.pddl").string(),
                                                     (kReplan / "plan.plan").string(), "--sim", "--durations", "fixed", "--fail-on",
                                                     "move r home depot", "--replan", "--trace", trace.string()});
  const std::string out = exec.read_all(60s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("replanning from the state at 1.000 plan s without (move r home depot)"), std::string::npos) << out;
  EXPECT_NE(out.find("replanned: 2 step(s)"), std::string::npos) << out;
  std::vector<std::string> runs;
  for (const auto& r : bt::read_trace(trace.string()))
    if (r.event != "replan" && (runs.empty() || runs.back() != r.run)) runs.push_back(r.run);
  EXPECT_EQ(runs.size(), 2u);
  expect_chain_checks(kBidding / "domain.pddl", kReplan / "problem.pddl", trace, "OK: 2 steps of 2 runs replanned in a chain");
  fs::remove(trace);
  // Without --replan the failure ends the run; --fail-on is refused over DDS (the agent has its own).
  test::ChildProcess plain(kBin + "/parex-executor", {(kBidding / "domain.pddl").string(), (kReplan / "problem.pddl").string(),
                                                      (kReplan / "plan.plan").string(), "--sim", "--fail-on", "move r home depot"});
  const std::string failed = plain.read_all(30s);
  EXPECT_EQ(plain.wait_exit(10s).value_or(-1), 1) << failed;
  EXPECT_EQ(failed.find("replanning"), std::string::npos) << failed;
  test::ChildProcess refused(kBin + "/parex-executor", {(kBidding / "domain.pddl").string(), (kReplan / "problem.pddl").string(),
                                                        (kReplan / "plan.plan").string(), "--fail-on", "move r home depot"});
  const std::string why = refused.read_all(30s);  // (the error goes to stderr)
  EXPECT_EQ(refused.wait_exit(10s).value_or(-1), 2) << why;
}

// In virtual time the same adoption: s's move, under way when r's road fails at 0.5, goes on in
// the new run and ends at 4.0 of the chain (not 0.5 + 4.0); r reaches the depot at 5.5 instead of
// 9.0 (waiting for s first). A plan with a step before 0 that nothing adopts is refused.
TEST(Replan, InVirtualTimeTheStepsUnderWayAreAdopted) {
  const auto trace = temp_file("sim-adopt.jsonl");
  test::ChildProcess exec(kBin + "/parex-executor", {(kReplan / "pair-domain.pddl").string(), (kReplan / "pair-problem.pddl").string(),
                                                     (kReplan / "pair.plan").string(), "--sim", "--durations", "fixed", "--fail-on",
                                                     "move r home depot", "--replan", "--trace", trace.string()});
  const std::string out = exec.read_all(60s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("1 of them under way and adopted"), std::string::npos) << out;
  EXPECT_NE(out.find("makespan 5.000"), std::string::npos) << out;  // the second run's
  int s_starts = 0;
  double s_end = -1, r_end = -1, offset = 0;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "replan") offset = r.t;
    if (r.event == "start" && r.args.at(0) == "s") ++s_starts;
    if (r.event == "end" && r.args.at(0) == "s") s_end = offset + r.t;
    if (r.event == "end" && r.args == std::vector<std::string>{"r", "yard", "depot"}) r_end = offset + r.t;
  }
  EXPECT_EQ(s_starts, 1);
  EXPECT_NEAR(s_end, 4.0, 1e-6);
  EXPECT_NEAR(r_end, 5.5, 1e-6);
  expect_chain_checks(kReplan / "pair-domain.pddl", kReplan / "pair-problem.pddl", trace, "OK: 3 steps of 2 runs");
  fs::remove(trace);

  const auto plan = temp_file("before-zero.plan");
  std::ofstream(plan) << "-0.500: (move s home yard) [4.000]\n0.000: (move r home depot) [1.000]\n";
  test::ChildProcess refused(kBin + "/parex-executor", {(kReplan / "pair-domain.pddl").string(), (kReplan / "pair-problem.pddl").string(),
                                                        plan.string(), "--sim", "--durations", "fixed"});
  const std::string why = refused.read_all(30s);
  EXPECT_EQ(refused.wait_exit(10s).value_or(-1), 1) << why;
  EXPECT_NE(why.find("under way when the plan begins"), std::string::npos) << why;
  fs::remove(plan);
}

// External planners, process handling only: small scripts stand in for a planner binary (one
// prints a plan among its chatter, one sleeps past the time limit with a child of its own, one
// exits non-zero, one prints garbage, one proves the problem unsolvable, one writes a plan
// file). Then parex-plan solve on them: the plan is checked before it is called solved.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "shell.hpp"
#include "parex/planner/external.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const fs::path kBidding = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "bidding";
const std::string kBin = PAREX_BIN_DIR;

class Scripts : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("parex-planner-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // An executable script; returns its path.
  std::string script(const std::string& name, const std::string& body) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << "#!/bin/sh\n" << body;
    fs::permissions(p, fs::perms::owner_all);
    return p.string();
  }
  std::string domain() const { return (kBidding / "domain.pddl").string(); }
  std::string problem() const { return (kBidding / "problem.pddl").string(); }
  fs::path dir_;
};

using test::run;
using test::Shell;

}  // namespace

TEST(ExtractPlan, TheLastPlanOfAnAnytimePlannerWithLpgDurationsRead) {
  const std::string out =
      "Number of literals: 12\n; Plan found with metric 9.000\n0.000: (move r home depot)  [5.000]\n5.001: (move r depot home)  [4.000]\n"
      "\n; Plan found with metric 2.000\n; States evaluated: 20\n0.000: (move r home depot)  [2.000]\n; Time 0.01\n";
  EXPECT_EQ(planner::extract_plan(out), "0.000: (move r home depot)  [2.000]\n");
  EXPECT_EQ(planner::extract_plan("0.0003:   (MOVE R HOME DEPOT) [D:2.0000; C:0.1000]\n"), "0.0003:   (MOVE R HOME DEPOT) [2.0000]\n");
  EXPECT_EQ(planner::extract_plan("(move r home depot)\n; cost = 1 (unit cost)\n"), "(move r home depot)\n");
  EXPECT_EQ(planner::extract_plan("search failed\nno solution\n"), "");
}

TEST_F(Scripts, APlanAmongTheChatterIsRead) {
  const auto p = planner::external_planner("cmd:" + script("popf-like", "echo 'Initial heuristic = 1'\necho ';;;; Solution Found'\n"
                                                                        "echo '0.000: (move r home depot)  [2.000]'\necho '; Time 0.00'\n") +
                                           " {domain} {problem}");
  const auto o = planner::run_external(p, domain(), problem(), 10s);
  EXPECT_EQ(o.kind, planner::ExternalOutcome::Kind::plan) << o.message;
  EXPECT_EQ(o.plan, "0.000: (move r home depot)  [2.000]\n");
  EXPECT_EQ(o.exit_code, 0);
}

TEST_F(Scripts, TheTimeoutEndsThePlannerAndEverythingItStarted) {
  const fs::path child_pid = dir_ / "child.pid";
  const auto p = planner::external_planner("cmd:" + script("sleepy", "sleep 60 &\necho $! > '" + child_pid.string() + "'\nwait\n") +
                                           " {domain} {problem}");
  const auto t0 = std::chrono::steady_clock::now();
  const auto o = planner::run_external(p, domain(), problem(), 1000ms);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  EXPECT_EQ(o.kind, planner::ExternalOutcome::Kind::timed_out);
  EXPECT_NE(o.message.find("time limit"), std::string::npos) << o.message;
  pid_t child = 0;
  std::ifstream(child_pid) >> child;
  ASSERT_GT(child, 0);
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = ::kill(child, 0) != 0;  // its sleep got the group's SIGTERM/SIGKILL too
    if (!gone) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(gone) << "the planner's child " << child << " outlived the timeout";
}

TEST_F(Scripts, ANonZeroExitIsReportedWithTheTailOfStderr) {
  const auto p = planner::external_planner("cmd:" + script("crash", "echo 'parsing' >&2\necho 'boom: bad requirement' >&2\nexit 3\n") +
                                           " {domain} {problem}");
  const auto o = planner::run_external(p, domain(), problem(), 10s);
  EXPECT_EQ(o.kind, planner::ExternalOutcome::Kind::failed);
  EXPECT_EQ(o.exit_code, 3);
  EXPECT_NE(o.stderr_tail.find("boom: bad requirement"), std::string::npos) << o.stderr_tail;
  EXPECT_NE(o.message.find("exited 3"), std::string::npos) << o.message;
}

TEST_F(Scripts, GarbageIsNoPlanAndUnsolvableIsSaid) {
  const auto garbage = planner::external_planner("cmd:" + script("garbage", "echo 'hello world'\necho '@@@ 12 ]['\n") + " {domain} {problem}");
  const auto g = planner::run_external(garbage, domain(), problem(), 10s);
  EXPECT_EQ(g.kind, planner::ExternalOutcome::Kind::failed);
  EXPECT_NE(g.message.find("printed no plan"), std::string::npos) << g.message;
  const auto proven = planner::external_planner("cmd:" + script("exhausted", "echo ';; Problem unsolvable!'\nexit 0\n") + " {domain} {problem}");
  EXPECT_EQ(planner::run_external(proven, domain(), problem(), 10s).kind, planner::ExternalOutcome::Kind::no_plan);
}

TEST_F(Scripts, APlanWrittenToItsFileIsRead) {
  const auto p = planner::external_planner("cmd:" + script("writer", "echo '(move r home depot)' > \"$3\"\n") + " {domain} {problem} {plan}");
  EXPECT_TRUE(p.plan_from_file);
  const auto o = planner::run_external(p, domain(), problem(), 10s);
  EXPECT_EQ(o.kind, planner::ExternalOutcome::Kind::plan) << o.message;
  EXPECT_EQ(o.plan, "(move r home depot)\n");
}

TEST_F(Scripts, UnknownPlannersAndTemplatesWithoutTheFilesAreRefused) {
  EXPECT_THROW(planner::external_planner("metric-ff"), std::invalid_argument);
  EXPECT_THROW(planner::external_planner("cmd:echo hello"), std::invalid_argument);
  EXPECT_THROW(planner::external_planner("popf", (dir_ / "no-such-popf").string()), std::invalid_argument);
}

// parex-plan solve: exit 0 and the plan (checked), 1 when the planner's plan does not hold or
// there is none, 2 for bad input and for the embedded planner, which is not built yet.
TEST_F(Scripts, SolveChecksThePlanBeforeItClaimsSuccess) {
  const std::string solve = kBin + "/parex-plan solve '" + domain() + "' '" + problem() + "' --timeout 10 --planner ";
  const auto good = script("good", "echo '0.000: (move r home depot)  [2.000]'\n");
  const Shell ok = run(solve + "'cmd:" + good + " {domain} {problem}' -o '" + (dir_ / "out.plan").string() + "'");
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("VALID plan: 1 steps"), std::string::npos) << ok.out;
  std::stringstream written;
  written << std::ifstream(dir_ / "out.plan").rdbuf();
  EXPECT_EQ(written.str(), "0.000: (move r home depot)  [2.000]\n");
  const auto wrong = script("wrong", "echo '0.000: (move r depot home)  [2.000]'\n");  // r is not at depot
  const Shell invalid = run(solve + "'cmd:" + wrong + " {domain} {problem}'");
  EXPECT_EQ(invalid.code, 1) << invalid.out;
  EXPECT_NE(invalid.out.find("NO PLAN: the planner's plan is INVALID"), std::string::npos) << invalid.out;
  const auto sleepy = script("sleepy2", "sleep 30\n");
  const Shell late = run(kBin + "/parex-plan solve '" + domain() + "' '" + problem() + "' --timeout 0.5 --planner 'cmd:" + sleepy +
                       " {domain} {problem}'");
  EXPECT_EQ(late.code, 1) << late.out;
  EXPECT_NE(late.out.find("time limit"), std::string::npos) << late.out;
  // Without --planner: the embedded one (its own tests are in builtin_test.cpp).
  const Shell builtin = run(kBin + "/parex-plan solve '" + domain() + "' '" + problem() + "'");
  EXPECT_EQ(builtin.code, 0) << builtin.out;
  EXPECT_NE(builtin.out.find("VALID plan"), std::string::npos) << builtin.out;
}

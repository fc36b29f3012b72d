// The runtime: tick semantics, singletons, failure and halting, the three modes, and the
// central claim — in virtual time with zero latency, bt mode's makespan is the critical-path
// bound of the realised durations.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "../graph/graph_fixtures.hpp"
#include "parex/bt/tree_runner.hpp"
#include "parex/sim/simulation.hpp"

using namespace parex;
using bt::NodeKind;
using bt::Status;
using bt::WaitFor;

namespace {

bt::Tree tree_of(std::vector<bt::Node> nodes, int root) {
  bt::Tree t;
  t.nodes = std::move(nodes);
  t.root = root;
  return t;
}

bt::Node leaf(NodeKind k, int step, WaitFor w = WaitFor::succeeded) { return bt::Node{k, step, w, {}}; }
bt::Node control(NodeKind k, std::vector<int> children) { return bt::Node{k, -1, WaitFor::succeeded, std::move(children)}; }

sim::SimRun run(const test::Built& b, bt::Mode mode, const std::vector<double>& durations, const std::string& builder = "compact",
                std::ostream* trace = nullptr) {
  sim::SimRunOptions o;
  o.mode = mode;
  o.builder = builder;
  o.durations = durations;
  o.trace = trace;
  return sim::simulate(b.loaded.task, b.loaded.ground, b.graph, o);
}

// check_trace on a trace given as text (written to a file of this process, read back, removed).
bt::TraceCheck check_trace_text(pddl::Task& task, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("parex-trace-" + std::to_string(::getpid()) + ".jsonl");
  {
    std::ofstream out(tmp);
    out << text;
  }
  auto c = bt::check_trace(task, bt::read_trace(tmp.string()), tmp.string());
  fs::remove(tmp);
  return c;
}

}  // namespace

TEST(TickSemantics, SequenceRunsChildrenInOrderAndRemembersWhereItIs) {
  std::map<int, Status> leaf_status{{0, Status::running}, {1, Status::running}};
  std::vector<int> ticked;
  const auto t = tree_of({leaf(NodeKind::action, 0), leaf(NodeKind::action, 1), control(NodeKind::sequence, {0, 1})}, 2);
  bt::detail::TreeRunner r(t, [&](int s) { ticked.push_back(s); return leaf_status[s]; }, [](int, WaitFor) { return Status::success; });
  EXPECT_EQ(r.tick(), Status::running);
  EXPECT_EQ(ticked, (std::vector<int>{0}));
  leaf_status[0] = Status::success;
  EXPECT_EQ(r.tick(), Status::running);
  leaf_status[0] = Status::failure;  // a finished child is not ticked again
  leaf_status[1] = Status::success;
  EXPECT_EQ(r.tick(), Status::success);
  EXPECT_EQ(ticked, (std::vector<int>{0, 0, 1, 1}));
}

TEST(TickSemantics, SequenceFailsOnTheFirstFailure) {
  const auto t = tree_of({leaf(NodeKind::action, 0), leaf(NodeKind::action, 1), control(NodeKind::sequence, {0, 1})}, 2);
  int ticks1 = 0;
  bt::detail::TreeRunner r(t, [&](int s) { ticks1 += s == 1; return s == 0 ? Status::failure : Status::success; },
                           [](int, WaitFor) { return Status::success; });
  EXPECT_EQ(r.tick(), Status::failure);
  EXPECT_EQ(ticks1, 0);
}

TEST(TickSemantics, ParallelSucceedsWhenAllDidAndFailsOnTheFirstFailure) {
  std::map<int, Status> st{{0, Status::success}, {1, Status::running}, {2, Status::running}};
  const auto t = tree_of({leaf(NodeKind::action, 0), leaf(NodeKind::action, 1), leaf(NodeKind::action, 2), control(NodeKind::parallel, {0, 1, 2})}, 3);
  bt::detail::TreeRunner r(t, [&](int s) { return st[s]; }, [](int, WaitFor) { return Status::success; });
  EXPECT_EQ(r.tick(), Status::running);
  st[1] = Status::success;
  st[2] = Status::success;
  EXPECT_EQ(r.tick(), Status::success);
  std::map<int, Status> st2{{0, Status::running}, {1, Status::failure}, {2, Status::running}};
  bt::detail::TreeRunner r2(t, [&](int s) { return st2[s]; }, [](int, WaitFor) { return Status::success; });
  EXPECT_EQ(r2.tick(), Status::failure);
}

TEST(TickSemantics, AFailedWaitFailsItsSequence) {
  const auto t = tree_of({leaf(NodeKind::wait, 5, WaitFor::started), leaf(NodeKind::action, 1), control(NodeKind::sequence, {0, 1})}, 2);
  bool action_ticked = false;
  bt::detail::TreeRunner r(t, [&](int) { action_ticked = true; return Status::success; }, [](int, WaitFor) { return Status::failure; });
  EXPECT_EQ(r.tick(), Status::failure);
  EXPECT_FALSE(action_ticked);
}

TEST(Singletons, APaperTreeWithRepeatedSubtreesRunsEachStepOnce) {
  // A diamond: the paper's tree repeats step 3 under both 1 and 2.
  auto b = test::tokens("0: (make t0 t1) [1]\n1.001: (make t1 t2) [1]\n1.001: (make t1 t3) [1]\n2.002: (join t2 t3 t4) [1]\n");
  const auto paper = bt::build_paper(b.graph);
  int occurrences = 0;
  for (const auto& n : paper.nodes) occurrences += n.kind == NodeKind::action && n.step == 3;
  ASSERT_EQ(occurrences, 2);
  sim::SimulatedFleet fleet({1, 1, 1, 1});
  bt::Runtime rt(b.loaded.task, b.loaded.ground, b.graph, fleet, fleet);
  bt::RunOptions o;
  o.builder = "paper";
  const auto r = rt.run(o);
  ASSERT_TRUE(r.success) << r.failure;
  for (int s = 0; s < 4; ++s) EXPECT_EQ(fleet.started_count(s), 1) << s;
}

TEST(Failure, AFailedStepFailsThePlanNamingItAndCancelsWhatRuns) {
  auto b = test::tokens("0: (make t0 t1) [1]\n0: (hold t0) [5]\n1.001: (make t1 t2) [1]\n");
  sim::SimRunOptions o;
  o.durations = {1, 5, 1};
  o.fail_steps[0] = "gripper jammed";
  std::ostringstream trace;
  o.trace = &trace;
  const auto r = sim::simulate(b.loaded.task, b.loaded.ground, b.graph, o);
  EXPECT_FALSE(r.result.success);
  EXPECT_EQ(r.result.failed_step, 0);
  EXPECT_NE(r.result.failure.find("gripper jammed"), std::string::npos) << r.result.failure;
  EXPECT_EQ(r.result.steps[1].state, bt::StepState::cancelled);  // hold was running
  EXPECT_EQ(r.result.steps[2].state, bt::StepState::pending);    // never started: its Wait failed
  EXPECT_NE(trace.str().find("\"event\":\"cancel\",\"step\":1"), std::string::npos) << trace.str();
}

TEST(Failure, WithFinishRunningTheStepsUnderWayEndAndNothingNewStarts) {
  // What a replan starts from: make fails at 1, hold (under way) ends at 5, make t1 t2 never starts.
  auto b = test::tokens("0: (make t0 t1) [1]\n0: (hold t0) [5]\n1.001: (make t1 t2) [1]\n");
  sim::SimRunOptions o;
  o.durations = {1, 5, 1};
  o.fail_steps[0] = "gripper jammed";
  o.finish_running = true;
  std::ostringstream trace;
  o.trace = &trace;
  const auto r = sim::simulate(b.loaded.task, b.loaded.ground, b.graph, o);
  EXPECT_FALSE(r.result.success);
  EXPECT_EQ(r.result.failed_step, 0);
  EXPECT_NE(r.result.failure.find("gripper jammed"), std::string::npos) << r.result.failure;
  EXPECT_EQ(r.result.steps[1].state, bt::StepState::succeeded);
  EXPECT_DOUBLE_EQ(r.result.steps[1].end, 5.0);
  EXPECT_EQ(r.result.steps[2].state, bt::StepState::pending);
  EXPECT_EQ(trace.str().find("\"event\":\"cancel\""), std::string::npos) << trace.str();
  EXPECT_NE(trace.str().find("\"event\":\"end\",\"step\":1"), std::string::npos) << trace.str();
}

TEST(Failure, ABrokenOverAllHaltsTheRunNamingStepConditionAndTime) {
  // A timed literal removes (has t0) at 5; hold needs it over all and overruns to 6.
  const char* problem = R"PDDL((define (problem t) (:domain tokens) (:objects t0 t1 - token)
    (:init (has t0) (at 5 (not (has t0)))) (:goal (and))))PDDL";
  auto b = test::build(test::kTokensDomain, problem, "0: (hold t0) [5]\n");
  const auto r = run(b, bt::Mode::bt, {6.0});
  EXPECT_FALSE(r.result.success);
  EXPECT_EQ(r.result.failed_step, 0);
  EXPECT_NE(r.result.failure.find("over-all condition (has t0) broken at 5.000"), std::string::npos) << r.result.failure;
}

TEST(Modes, TimestampNeverStartsBeforeThePlanTimeAndSequentialNeverOverlaps) {
  const auto plans = test::random_token_plans(40, 3);
  for (const auto& plan : plans) {
    auto b = test::tokens(plan);
    sim::DurationModel model;
    const auto d = model.draw(b.loaded.ground, 5);
    const auto ts = run(b, bt::Mode::timestamp, d);
    ASSERT_TRUE(ts.result.success) << ts.result.failure << "\n" << plan;
    for (std::size_t s = 0; s < ts.result.steps.size(); ++s) {
      EXPECT_GE(ts.result.steps[s].start + 1e-9, b.loaded.ground.steps[s].start) << plan;
    }
    const auto seq = run(b, bt::Mode::sequential, d);
    ASSERT_TRUE(seq.result.success) << seq.result.failure;
    std::vector<std::pair<double, double>> intervals;  // the agents' work: START to done
    for (const auto& st : seq.result.steps) intervals.emplace_back(st.start, st.done);
    std::sort(intervals.begin(), intervals.end());
    for (std::size_t i = 1; i < intervals.size(); ++i) EXPECT_GE(intervals[i].first + 1e-9, intervals[i - 1].second) << plan;
  }
}

TEST(CriticalPathClaim, BtMakespanEqualsTheBoundOnGeneratedPlans) {
  for (const auto& plan : test::random_token_plans(60, 21)) {
    auto b = test::tokens(plan);
    sim::DurationModel model;
    const auto d = model.draw(b.loaded.ground, 9);
    for (const char* builder : {"compact", "paper"}) {
      const auto r = run(b, bt::Mode::bt, d, builder);
      if (std::string(builder) == "paper" && !r.result.success && r.result.failure.find("stuck") != std::string::npos) {
        continue;  // the paper's tree can deadlock where an END needs a later START: reported, not hidden
      }
      ASSERT_TRUE(r.result.success) << builder << ": " << r.result.failure << "\n" << plan;
      if (std::string(builder) == "compact") {
        EXPECT_NEAR(r.metrics.makespan, r.metrics.bound, 1e-9) << plan;
      } else {
        EXPECT_GE(r.metrics.makespan + 1e-9, r.metrics.bound);
      }
    }
  }
}

TEST(CriticalPathClaim, BtMakespanEqualsTheBoundOnEveryCorpusPlanAndItsTracesCheck) {
  namespace fs = std::filesystem;
  if (!fs::exists(test::corpus_dir())) GTEST_SKIP() << "corpus not found at " << test::corpus_dir();
  int paper_at_bound = 0;
  const int plans = test::for_each_corpus_plan([&](const fs::path& plan_path, pddl::LoadedPlan& l, const graph::PlanGraph& g) {
  test::Built b{std::move(l), g};
  sim::DurationModel model;
  const auto d = model.draw(b.loaded.ground, 17);
  for (const char* builder : {"compact", "paper"}) {
    std::ostringstream trace;
    const auto r = run(b, bt::Mode::bt, d, builder, &trace);
    ASSERT_TRUE(r.result.success) << plan_path << " " << builder << ": " << r.result.failure;
    if (std::string(builder) == "compact") {
      EXPECT_NEAR(r.metrics.makespan, r.metrics.bound, 1e-9) << plan_path;
    } else {
      // The paper's Wait nodes wait for a step's END where the plan may need only its START,
      // so its tree can be slower, never faster; count where it reaches the bound.
      EXPECT_GE(r.metrics.makespan + 1e-9, r.metrics.bound) << plan_path;
      paper_at_bound += std::fabs(r.metrics.makespan - r.metrics.bound) < 1e-9;
    }
    // the trace passes check-trace
    const auto check = check_trace_text(b.loaded.task, trace.str());
    EXPECT_TRUE(check.ok()) << plan_path << " " << builder << ": "
                            << (check.result.violation ? check.result.violation->message : check.problems.empty() ? "" : check.problems[0]);
    EXPECT_EQ(check.steps, b.loaded.ground.steps.size());
  }
  });
  EXPECT_EQ(plans, 47);
  std::cout << "paper builder reaches the bound on " << paper_at_bound << " of " << plans << " corpus plans\n";
}

TEST(CheckTrace, CatchesAStepStartedBeforeAThreatWasResolved) {
  // take deletes (has t0) at its start; hold needs it over all: take must wait for hold's end.
  auto b = test::tokens("0: (hold t0) [5]\n5.001: (take t0 t1) [1]\n");
  std::ostringstream trace;
  const auto r = run(b, bt::Mode::bt, {4.0, 1.0}, "compact", &trace);
  ASSERT_TRUE(r.result.success);
  auto check_text = [&](const std::string& text) { return check_trace_text(b.loaded.task, text); };
  EXPECT_TRUE(check_text(trace.str()).ok());
  // The same trace with take started at 2.0, while hold still runs: unsafe.
  std::string unsafe;
  std::istringstream in(trace.str());
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  for (auto& l : lines) {
    if (l.find("\"event\":\"start\",\"step\":1") != std::string::npos) l.replace(l.find("\"t\":"), std::string::npos, "\"t\":2.0}");
  }
  std::stable_sort(lines.begin(), lines.end(), [](const std::string& a, const std::string& b2) {
    return std::stod(a.substr(a.find("\"t\":") + 4)) < std::stod(b2.substr(b2.find("\"t\":") + 4));
  });
  for (const auto& l : lines) unsafe += l + "\n";
  const auto c = check_text(unsafe);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.result.violations.front().kind, pddl::Violation::Kind::over_all);
  EXPECT_EQ(c.result.violations.front().step, 0);
}

// A run whose step failed, replanned: the trace holds run A (its failed step started and never
// ended), a replan line naming run B, then run B on a clock of its own. The chain replays as one
// execution: B after A's end, the failed step left out (the replanner took it to be undone).
TEST(CheckTrace, AReplannedChainReplaysAsOneExecution) {
  const char* problem = "(define (problem t) (:domain tokens) (:objects t0 t1 t2 t3 - token) (:init (has t0)) (:goal (has t2)))";
  auto b = test::build(test::kTokensDomain, problem, "0: (make t0 t1) [1]\n1.001: (take t1 t2) [1]\n");
  const std::string a = "aaaaaaaa-0000-4000-8000-000000000001", bb = "bbbbbbbb-0000-4000-8000-000000000002";
  auto line = [](const std::string& run, const std::string& event, int step, const std::string& action, const std::string& args, double t) {
    return "{\"run\":\"" + run + "\",\"event\":\"" + event + "\",\"step\":" + std::to_string(step) + ",\"action\":\"" + action +
           "\",\"args\":[" + args + "],\"agent\":\"r1\",\"plan_start\":0,\"plan_duration\":1,\"t\":" + std::to_string(t) + "}\n";
  };
  // take deletes (has t1) at its start and fails; the new plan makes t2 from t1, which holds
  // only because the failed take is left out.
  const std::string run_a = line(a, "start", 0, "make", "\"t0\",\"t1\"", 0.0) + line(a, "end", 0, "make", "\"t0\",\"t1\"", 1.0) +
                            line(a, "start", 1, "take", "\"t1\",\"t2\"", 1.001) +
                            "{\"run\":\"" + a + "\",\"event\":\"fail\",\"step\":1,\"action\":\"take\",\"args\":[\"t1\",\"t2\"],\"agent\":\"r1\","
                            "\"plan_start\":1.001,\"plan_duration\":1,\"t\":1.5,\"message\":\"gripper\"}\n";
  const std::string replan = "{\"event\":\"replan\",\"run\":\"" + a + "\",\"next\":\"" + bb + "\",\"step\":1,\"t\":1.5,\"message\":\"x\"}\n";
  auto run_b = [&](const std::string& from) {
    return line(bb, "start", 0, "make", from, 0.1) + line(bb, "end", 0, "make", from, 1.1);
  };
  auto check_text = [&](const std::string& text) { return check_trace_text(b.loaded.task, text); };
  const auto ok = check_text(run_a + replan + run_b("\"t1\",\"t2\""));
  EXPECT_TRUE(ok.ok()) << (ok.problems.empty() ? (ok.result.violations.empty() ? "" : ok.result.violations.front().condition) : ok.problems.front());
  EXPECT_EQ(ok.runs, (std::vector<std::string>{a, bb}));
  EXPECT_EQ(ok.steps, 2u);  // make of A, make of B; the failed take left out
  ASSERT_EQ(ok.undone.size(), 1u);
  EXPECT_NE(ok.undone.front().find("step 1 (take)"), std::string::npos);
  // Run A alone never reaches the goal, and its failed step never ended.
  const auto alone = check_text(run_a);
  EXPECT_FALSE(alone.ok());
  ASSERT_FALSE(alone.problems.empty());
  EXPECT_NE(alone.problems.front().find("started and never ended"), std::string::npos);
  // B's step needs what nothing made (has t3): a violation, at B's START in the chain's time.
  const auto bad = check_text(run_a + replan + run_b("\"t3\",\"t2\""));
  ASSERT_FALSE(bad.ok());
  ASSERT_FALSE(bad.result.violations.empty());
  EXPECT_EQ(bad.result.violations.front().kind, pddl::Violation::Kind::at_start);
  EXPECT_NEAR(bad.result.violations.front().time, 1.6, 1e-9);
  // Without the replan line, B is another run mixed in, as before.
  const auto mixed = check_text(run_a + run_b("\"t1\",\"t2\""));
  ASSERT_FALSE(mixed.ok());
  EXPECT_TRUE(std::any_of(mixed.problems.begin(), mixed.problems.end(), [](const std::string& p) { return p.find("mixes runs") != std::string::npos; }));
}

TEST(Failure, AStepThatOverrunsIsCancelledAndFailsTheRun) {
  auto b = test::tokens("0: (make t0 t1) [1]\n1.001: (make t1 t2) [1]\n");
  sim::SimRunOptions o;
  o.durations = {1.5, 3.0};  // the second takes three times its planned second
  o.overrun = 2.0;
  std::ostringstream trace;
  o.trace = &trace;
  const auto r = sim::simulate(b.loaded.task, b.loaded.ground, b.graph, o);
  EXPECT_FALSE(r.result.success);
  EXPECT_EQ(r.result.failed_step, 1);
  EXPECT_NE(r.result.failure.find("ran longer than 2.000 x its planned 1.000 and was cancelled at 3.500"), std::string::npos)
      << r.result.failure;
  EXPECT_NE(trace.str().find("\"event\":\"cancel\",\"step\":1"), std::string::npos);
  o.overrun = 4.0;  // generous enough: the run completes
  EXPECT_TRUE(sim::simulate(b.loaded.task, b.loaded.ground, b.graph, o).result.success);
}

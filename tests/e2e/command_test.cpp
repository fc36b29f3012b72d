// The command performer: a step runs as a program (tests/data/exec), once whatever the wire
// repeats, with its progress and message reported; a failing or missing command fails its step
// with the reason; a cancel ends the command's whole process group before CANCELLED is said.
// In-process agents face a scripted executor; the last tests run parex-agent --exec processes
// under parex-executor. Every process is stopped by the test (ChildProcess, or the agent's own
// performer, which kills its group on the way out).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/agents/agent.hpp"
#include "parex/agents/command.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
const fs::path kExec = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "exec";

// A folder the scripts count their runs in ($PAREX_TEST_COUNTS), fresh for each test.
struct Counts {
  Counts() : dir(fs::temp_directory_path() / ("parex-exec-" + std::to_string(::getpid()) + "-" + std::to_string(next++))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    ::setenv("PAREX_TEST_COUNTS", dir.c_str(), 1);
  }
  ~Counts() { fs::remove_all(dir); }
  std::vector<std::string> lines(const std::string& file) const {
    std::vector<std::string> out;
    std::ifstream in(dir / file);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
  fs::path dir;
  static inline int next = 0;
};

struct Seen {
  bus::ActionStatus status;
  Clock::time_point at;
};

// An agent whose steps run as commands, on a thread of its own, and a scripted executor.
struct Rig {
  Rig(const std::vector<std::string>& rules, std::chrono::milliseconds grace = 5000ms) : d(test::domain::id()) {
    agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
    exec_bus = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
    agents::AgentOptions ao;
    ao.id = "cmd-agent";
    ao.time_scale = 0.5;
    ao.progress_period = 100ms;
    std::vector<agents::CommandRule> parsed;
    for (const auto& r : rules) {
      parsed.push_back(agents::parse_command_rule(r));
      ao.capabilities.push_back(parsed.back().pattern);
    }
    agents::CommandOptions co;
    co.agent_id = ao.id;
    co.time_scale = ao.time_scale;
    co.cancel_grace = grace;
    agent = std::make_unique<agents::Agent>(*agent_bus, ao, agents::command_performers(parsed, co));
    thread = std::thread([this] { agent->run(); });
    calls = exec_bus->writer<bus::Call>();
    statuses = exec_bus->reader<bus::ActionStatus>({[this](const bus::ActionStatus& s) {
                                                      if (s.agent_id != "cmd-agent") return;
                                                      std::lock_guard l(m);
                                                      seen.push_back({s, Clock::now()});
                                                    },
                                                    {}});
  }
  ~Rig() {
    statuses.reset();
    agent->stop();
    thread.join();
  }
  bus::Call call(int step, const std::string& action, std::vector<std::string> args, double duration = 2.0) const {
    bus::Call c;
    c.run_id = run;
    c.step_id = step;
    c.call_id = "cmd-call-" + std::to_string(step);
    c.kind = bus::CallKind::assign;
    c.action = action;
    c.args = std::move(args);
    c.expected_duration = duration;
    c.target_agent = "cmd-agent";
    return c;
  }
  std::optional<Seen> first(int step, bus::ActionState state) {
    std::lock_guard l(m);
    for (const auto& s : seen) {
      if (s.status.step_id == step && s.status.state == state) return s;
    }
    return std::nullopt;
  }
  std::vector<Seen> all(int step) {
    std::lock_guard l(m);
    std::vector<Seen> out;
    for (const auto& s : seen) {
      if (s.status.step_id == step) out.push_back(s);
    }
    return out;
  }
  // Written again until the agent says it has the step (a first call to a new reader may be lost).
  bool assign(const bus::Call& c) {
    const auto deadline = Clock::now() + 30s;
    while (!first(c.step_id, bus::ActionState::assigned) && !first(c.step_id, bus::ActionState::running) && Clock::now() < deadline) {
      calls->write(c);
      std::this_thread::sleep_for(50ms);
    }
    return first(c.step_id, bus::ActionState::assigned) || first(c.step_id, bus::ActionState::running);
  }
  std::optional<Seen> wait_for(int step, bus::ActionState state, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!first(step, state) && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
    return first(step, state);
  }

  int d;
  const std::string run = "7e57c0de-0000-4000-8000-0000000c0de0";
  std::unique_ptr<bus::Bus> agent_bus, exec_bus;
  std::unique_ptr<agents::Agent> agent;
  std::thread thread;
  std::unique_ptr<bus::Writer<bus::Call>> calls;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> statuses;
  std::mutex m;
  std::vector<Seen> seen;
};

bool group_gone(pid_t pgid) { return ::kill(-pgid, 0) != 0 && errno == ESRCH; }

std::optional<pid_t> read_pgid(const Counts& counts, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const auto l = counts.lines("cmd-agent-pgid");
    if (!l.empty() && !l.front().empty()) return static_cast<pid_t>(std::stol(l.front()));
    std::this_thread::sleep_for(20ms);
  }
  return std::nullopt;
}

}  // namespace

TEST(CommandRules, PlaceholdersQuotesAndTheirErrors) {
  const auto r = agents::parse_command_rule("move r * *=sh -c 'echo {1} to \"{3}\"' {run}:{step} {0}");
  EXPECT_EQ(bus::to_string(r.pattern), "move r * *");
  bus::Call c;
  c.run_id = "RUN";
  c.step_id = 7;
  c.action = "move";
  c.args = {"r", "a b", "c"};
  EXPECT_EQ(agents::expand_command(r, c), (std::vector<std::string>{"sh", "-c", "echo r to \"c\"", "RUN:7", "move"}));
  EXPECT_THROW(agents::parse_command_rule("move r * *"), std::invalid_argument);            // no '='
  EXPECT_THROW(agents::parse_command_rule("move r * *= "), std::invalid_argument);          // no command
  EXPECT_THROW(agents::parse_command_rule("move r * *=./x '{1}"), std::invalid_argument);   // unclosed quote
  EXPECT_THROW(agents::parse_command_rule("move r * *=./x {4}"), std::invalid_argument);    // the pattern has 3 arguments
  EXPECT_THROW(agents::parse_command_rule("move r * *=./x {robot}"), std::invalid_argument);
  try {
    agents::parse_command_rule("grip *=./x {2}");
    FAIL() << "{2} of a one-argument pattern was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has 1 argument"), std::string::npos) << e.what();
  }
}

TEST(CommandPerformer, AStepRunsItsCommandOnceWithProgressAndMessageWhateverTheWireRepeats) {
  Counts counts;
  Rig rig({"move r * *=" + (kExec / "drive.sh").string() + " {2} {3}"});
  const auto c = rig.call(0, "move", {"r", "dock", "bay"});  // 2 plan s: 1 s
  ASSERT_TRUE(rig.assign(c));
  for (int i = 0; i < 5; ++i) rig.calls->write(c);  // duplicated on the wire while it runs
  const auto done = rig.wait_for(0, bus::ActionState::succeeded, 30s);
  ASSERT_TRUE(done) << "the step did not succeed";
  for (int i = 0; i < 3; ++i) rig.calls->write(c);  // replayed after it ended
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(counts.lines("cmd-agent").size(), 1u) << "the command ran more than once";
  bool progress = false, message = false;
  for (const auto& s : rig.all(0)) {
    if (s.status.state != bus::ActionState::running) continue;
    progress = progress || (s.status.progress > 0.0 && s.status.progress < 1.0);
    message = message || s.status.message == "driving from dock to bay";
  }
  EXPECT_TRUE(progress) << "no RUNNING sample carried the command's progress";
  EXPECT_TRUE(message) << "no RUNNING sample carried the command's message";
  EXPECT_EQ(rig.first(0, bus::ActionState::failed), std::nullopt);
}

TEST(CommandPerformer, AFailingCommandFailsItsStepWithItsExitCodeAndTheEndOfItsStderr) {
  Counts counts;
  Rig rig({"grip r *=" + (kExec / "fail.sh").string() + " {2}"});
  ASSERT_TRUE(rig.assign(rig.call(0, "grip", {"r", "shelf3"})));
  const auto failed = rig.wait_for(0, bus::ActionState::failed, 30s);
  ASSERT_TRUE(failed);
  EXPECT_NE(failed->status.message.find("exit 3"), std::string::npos) << failed->status.message;
  EXPECT_NE(failed->status.message.find("the gripper is stuck at shelf3"), std::string::npos) << failed->status.message;
}

TEST(CommandPerformer, ACommandThatCannotStartFailsItsStepAndTheAgentGoesOn) {
  Counts counts;
  Rig rig({"grip r *=/nonexistent/parex-gripper {2}", "move r * *=" + (kExec / "drive.sh").string() + " {2} {3}"});
  ASSERT_TRUE(rig.assign(rig.call(0, "grip", {"r", "shelf3"})));
  const auto failed = rig.wait_for(0, bus::ActionState::failed, 30s);
  ASSERT_TRUE(failed);
  EXPECT_NE(failed->status.message.find("cannot run '/nonexistent/parex-gripper shelf3'"), std::string::npos) << failed->status.message;
  EXPECT_NE(failed->status.message.find("No such file"), std::string::npos) << failed->status.message;
  ASSERT_TRUE(rig.assign(rig.call(1, "move", {"r", "a", "b"}, 0.4)));
  EXPECT_TRUE(rig.wait_for(1, bus::ActionState::succeeded, 30s)) << "the agent did not go on after a command that cannot start";
}

class CommandCancel : public ::testing::TestWithParam<bool> {};

TEST_P(CommandCancel, TheCommandsProcessGroupIsGoneBeforeTheStepIsReportedCancelled) {
  const bool ignores_term = GetParam();
  Counts counts;
  const std::string script = (kExec / "stubborn.sh").string() + (ignores_term ? " ignore-term" : "");
  Rig rig({"hold r *=" + script}, 700ms);
  auto c = rig.call(0, "hold", {"r", "x"}, 100.0);
  ASSERT_TRUE(rig.assign(c));
  const auto pgid = read_pgid(counts, 30s);
  ASSERT_TRUE(pgid) << "the command never wrote its process group";
  ASSERT_FALSE(group_gone(*pgid));
  c.kind = bus::CallKind::cancel;
  const auto cancelled_at = Clock::now();
  rig.calls->write(c);
  // Told again until the agent says CANCELLED (a sample may be lost).
  std::optional<Seen> cancelled;
  bool gone_when_cancelled = false;
  const auto deadline = Clock::now() + 30s;
  while (!(cancelled = rig.first(0, bus::ActionState::cancelled)) && Clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
    if (Clock::now() - cancelled_at > 2s) rig.calls->write(c);
  }
  ASSERT_TRUE(cancelled) << "the step was never reported CANCELLED";
  gone_when_cancelled = group_gone(*pgid);
  EXPECT_TRUE(gone_when_cancelled) << "CANCELLED was reported while the command's group still had processes";
  const double took = std::chrono::duration<double>(cancelled->at - cancelled_at).count();
  if (ignores_term) {
    EXPECT_GE(took, 0.6) << "a command that ignores SIGTERM was reported cancelled before the grace ran out";
  }
  EXPECT_LT(took, 15.0);
  EXPECT_EQ(counts.lines("cmd-agent-stubborn").size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Term, CommandCancel, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "IgnoringSigterm" : "EndingOnSigterm"; });

// Processes: SciRoc with three parex-agent processes whose moves run drive.sh (their other
// actions simulated) and the diners, under parex-executor, on each vendor.
class CommandFleet : public ::testing::TestWithParam<std::string> {};

TEST_P(CommandFleet, SciRocMovesRunAsCommandsOnceEachAndTheTraceRevalidates) {
  const std::string vendor = GetParam();
  const int d = test::domain::id();
  Counts counts;
  std::vector<std::unique_ptr<test::ChildProcess>> agents;
  for (const std::string id : {"robot1", "robot2", "robot3"}) {
    agents.push_back(test::agent({"--fleet", (test::kSciRoc / "fleet.yaml").string(), "--id", id, "--dds", vendor, "--domain-id",
                                  std::to_string(d), "--time-scale", "0.05", "--exec",
                                  "move " + id + " * *=" + (kExec / "drive.sh").string() + " {2} {3}"}));
  }
  agents.push_back(test::agent({"--fleet", (test::kSciRoc / "fleet.yaml").string(), "--id", "diners", "--dds", vendor, "--domain-id",
                                std::to_string(d), "--time-scale", "0.05"}));
  const fs::path trace = counts.dir / "trace.jsonl";
  test::ChildProcess exec(test::kBin + "/parex-executor",
                          {(test::kSciRoc / "domain.pddl").string(), (test::kSciRoc / "problem-3.pddl").string(),
                           (test::kSciRoc / "plan-3.plan").string(), "--dds", vendor, "--domain-id", std::to_string(d), "--time-scale",
                           "0.05", "--wait-agents", "4", "--agent-timeout", "60", "--trace", trace.string()});
  const std::string out = exec.read_all(120s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_TRUE(test::sciroc_trace_revalidates(trace));
  std::set<std::string> moves;
  std::size_t runs = 0;
  for (const std::string id : {"robot1", "robot2", "robot3"}) {
    for (const auto& l : counts.lines(id)) {
      ++runs;
      moves.insert(l);
      EXPECT_NE(l.find(" move " + id + " "), std::string::npos) << l;
    }
  }
  EXPECT_EQ(runs, moves.size()) << "a move ran twice";
  EXPECT_EQ(runs, 11u) << "plan-3 has 11 moves";
}

INSTANTIATE_TEST_SUITE_P(Vendors, CommandFleet, ::testing::Values("fastdds", "cyclonedds"));

// A command that fails (exit 3) under --replan: the executor plans around the failed step.
TEST(CommandReplan, AFailingCommandIsPlannedAround) {
  const int d = test::domain::id();
  Counts counts;
  const fs::path replan = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "replan";
  auto agent = test::agent({"--id", "zeta", "--can", "move r * *", "--exec", "move r home depot=" + (kExec / "fail.sh").string() + " {3}",
                            "--domain-id", std::to_string(d), "--time-scale", "0.05", "--durations", "fixed"});
  const fs::path trace = counts.dir / "trace.jsonl";
  test::ChildProcess exec(test::kBin + "/parex-executor",
                          {(test::kBidding / "domain.pddl").string(), (replan / "problem.pddl").string(), (replan / "plan.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "1", "--agent-timeout", "30",
                           "--trace", trace.string(), "--replan"});
  const std::string out = exec.read_all(90s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("exit 3"), std::string::npos) << out;
  EXPECT_NE(out.find("without (move r home depot)"), std::string::npos) << out;
  EXPECT_EQ(counts.lines("zeta-fail").size(), 1u) << "the failing command ran more than once";
}

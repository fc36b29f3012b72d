// End to end over DDS, loopback: each test starts parex-agent processes (and parex-spy) on its
// own domain id, runs parex-executor as a process, and stops every process it started
// (ChildProcess kills on destruction). Every wait is bounded.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "child_process.hpp"
#include "e2e_support.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "parex/agents/fleet.hpp"
#include "parex/bt/trace.hpp"
#include "parex/pddl/loader.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::agent;
using test::kBidding;
using test::kBin;
using test::kSciRoc;
using test::sciroc_agents;

struct ExecutorRun {
  int exit_code = -1;
  std::string out;
  const std::string& text() const { return out; }
};

ExecutorRun executor(const std::vector<std::string>& args, std::chrono::seconds timeout = 90s) {
  test::ChildProcess p(kBin + "/parex-executor", args);
  ExecutorRun r;
  r.out = p.read_all(timeout);
  r.exit_code = p.wait_exit(5s).value_or(-1);
  return r;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("parex-e2e-" + std::to_string(::getpid()) + "-" + name);
}

// Every step started and ended exactly once, was assigned once, to an agent whose patterns match.
void expect_each_step_once_on_a_matching_agent(const fs::path& trace_path, const fs::path& problem, const fs::path& plan) {
  auto loaded = pddl::load_plan_files((kSciRoc / "domain.pddl").string(), problem.string(), plan.string());
  const auto records = bt::read_trace(trace_path.string());
  const auto fleet = agents::load_fleet((kSciRoc / "fleet.yaml").string());
  std::map<int, int> starts, ends, assigns;
  for (const auto& r : records) {
    if (r.event == "start") ++starts[r.step];
    if (r.event == "end") ++ends[r.step];
    if (r.event == "assign") {
      ++assigns[r.step];
      const auto* fa = fleet.find(r.agent);
      ASSERT_NE(fa, nullptr) << r.agent;
      bool ok = false;
      for (const auto& c : fa->capabilities) ok |= bus::matches(c, r.action, r.args);
      EXPECT_TRUE(ok) << "step " << r.step << " assigned to " << r.agent << " who cannot do it";
    }
  }
  for (std::size_t s = 0; s < loaded.ground.steps.size(); ++s) {
    const int i = static_cast<int>(s);
    EXPECT_EQ(starts[i], 1) << "step " << s;
    EXPECT_EQ(ends[i], 1) << "step " << s;
    EXPECT_EQ(assigns[i], 1) << "step " << s;
  }
  const auto check = bt::check_trace(loaded.task, records, trace_path.string());
  EXPECT_TRUE(check.ok()) << (check.result.violation ? check.result.violation->message : check.problems.empty() ? "" : check.problems[0]);
}

void sciroc_end_to_end(const std::string& executor_vendor, const std::string& agent_vendor, int domain) {
  auto fleet = sciroc_agents(agent_vendor, domain, 0.05);
  const auto trace = temp_file("trace-" + std::to_string(domain) + ".jsonl");
  const auto r = executor({(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--dds", executor_vendor, "--domain-id", std::to_string(domain), "--time-scale", "0.05", "--wait-agents", "4",
                           "--agent-timeout", "30", "--trace", trace.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.text();
  EXPECT_NE(r.text().find("ratio"), std::string::npos) << r.text();
  expect_each_step_once_on_a_matching_agent(trace, kSciRoc / "problem-3.pddl", kSciRoc / "plan-3.plan");
  fs::remove(trace);
}

}  // namespace

TEST(Distributed, SciRocThreeRobotsOnFastDds) { sciroc_end_to_end("fastdds", "fastdds", test::domain::id()); }
TEST(Distributed, ExecutorOnFastDdsAgentsOnCycloneDds) { sciroc_end_to_end("fastdds", "cyclonedds", test::domain::id()); }
TEST(Distributed, ExecutorOnCycloneDdsAgentsOnFastDds) { sciroc_end_to_end("cyclonedds", "fastdds", test::domain::id()); }

// Several agents in one parex-agent process (--id repeated) share its DDS participant: the
// SciRoc fleet as one Cyclone DDS process, the executor on Fast DDS. Every agent works, every
// step runs once on an agent that matches it, and SIGTERM stops them all.
TEST(Distributed, AFleetInOneAgentProcess) {
  const int d = test::domain::id();
  test::ChildProcess crew(kBin + "/parex-agent", {"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "robot2", "robot3", "diners",
                                                  "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.05"});
  const auto trace = temp_file("trace-one-process.jsonl");
  const auto r = executor({(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--dds", "fastdds", "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "4",
                           "--agent-timeout", "30", "--trace", trace.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.text();
  expect_each_step_once_on_a_matching_agent(trace, kSciRoc / "problem-3.pddl", kSciRoc / "plan-3.plan");
  std::set<std::string> worked;
  for (const auto& rec : bt::read_trace(trace.string())) {
    if (rec.event == "assign") worked.insert(rec.agent);
  }
  EXPECT_EQ(worked, (std::set<std::string>{"robot1", "robot2", "robot3", "diners"}));
  ::kill(crew.pid(), SIGTERM);
  const std::string out = crew.read_all(20s);
  EXPECT_EQ(crew.wait_exit(10s).value_or(-1), 0) << out;
  for (const char* id : {"robot1", "robot2", "robot3", "diners"}) {
    EXPECT_NE(out.find(std::string("parex-agent ") + id + ": stopped after "), std::string::npos) << out;
  }
  fs::remove(trace);
}

TEST(Bidding, TheLowerCostWinsNotTheSmallerId) {
  const int d = test::domain::id();
  auto fast = agent({"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--domain-id", std::to_string(d), "--time-scale", "0.05"});
  auto slow = agent({"--fleet", (kBidding / "slow.yaml").string(), "--id", "alpha", "--domain-id", std::to_string(d), "--time-scale", "0.05"});
  const auto trace = temp_file("bidding.jsonl");
  const auto r = executor({(kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(), (kBidding / "plan.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "2", "--agent-timeout", "30",
                           "--trace", trace.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.text();
  std::map<std::string, double> bids;
  std::string assigned;
  for (const auto& rec : bt::read_trace(trace.string())) {
    if (rec.event == "assign") assigned = rec.agent;
  }
  std::ifstream in(trace);
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["event"] == "bid") bids[j["agent"]] = j["cost"];
  }
  EXPECT_DOUBLE_EQ(bids["zeta"], 1.0);
  EXPECT_DOUBLE_EQ(bids["alpha"], 4.0);
  EXPECT_EQ(assigned, "zeta");
  fs::remove(trace);
}

TEST(Bidding, WithNoCapableAgentTheStepFailsAfterTheBoundedRetries) {
  const int d = test::domain::id();
  auto other = agent({"--id", "painter", "--can", "paint * *", "--domain-id", std::to_string(d)});
  const auto r = executor({(kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(), (kBidding / "plan.plan").string(),
                           "--domain-id", std::to_string(d), "--wait-agents", "1", "--agent-timeout", "30", "--bid-timeout", "0.3",
                           "--bid-retries", "2", "-q"});
  EXPECT_EQ(r.exit_code, 1) << r.text();
  EXPECT_NE(r.text().find("no agent bid for (move r home depot) after 3 calls for bids; agents seen: painter can [paint * *]"),
            std::string::npos)
      << r.text();
}

TEST(Failure, AnAgentThatFailsItsStepFailsThePlanNamingTheStep) {
  const int d = test::domain::id();
  auto fleet = sciroc_agents("fastdds", d, 0.05, {"--fail-prob", "1"});
  const auto r = executor({(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.05", "--wait-agents", "4", "--agent-timeout", "30", "-q"});
  EXPECT_EQ(r.exit_code, 1) << r.text();
  EXPECT_NE(r.text().find("FAILED: step "), std::string::npos) << r.text();
  EXPECT_NE(r.text().find("simulated failure"), std::string::npos) << r.text();
}

TEST(Spy, OnceJsonDuringARunListsTheAgentsAndTheRunningSteps) {
  const int d = test::domain::id();
  auto fleet = sciroc_agents("fastdds", d, 0.3);
  test::ChildProcess exec(kBin + "/parex-executor",
                          {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(),
                           "--domain-id", std::to_string(d), "--time-scale", "0.3", "--wait-agents", "4", "--agent-timeout", "30", "-q"});
  std::this_thread::sleep_for(1500ms);  // agents discovered, the run under way (it takes ~8 s)
  test::ChildProcess spy(kBin + "/parex-spy", {"--once", "--json", "--domain-id", std::to_string(d), "--wait", "2", "--dds", "cyclonedds"});
  std::string out;
  while (auto line = spy.read_line(20s)) out += *line + "\n";
  ASSERT_EQ(spy.wait_exit(5s).value_or(-1), 0);
  const auto j = nlohmann::json::parse(out);
  std::set<std::string> ids;
  for (const auto& a : j["agents"]) ids.insert(a["id"].get<std::string>());
  EXPECT_EQ(ids, (std::set<std::string>{"diners", "robot1", "robot2", "robot3"}));
  int running = 0;
  for (const auto& s : j["steps"]) running += s["state"] == "RUNNING";
  EXPECT_GE(running, 1) << out;
  ASSERT_EQ(j["runs"].size(), 1u);
  EXPECT_EQ(j["runs"][0]["state"], "RUNNING");
}

// A test publisher duplicates and replays an assignment to a real agent process: the step
// runs once (one SUCCEEDED on the status topic).
TEST(AtMostOnce, DuplicatedAndReplayedAssignmentsRunTheStepOnce) {
  const int d = test::domain::id();
  auto worker = agent({"--id", "worker-at-most-once", "--can", "move * * *", "--domain-id", std::to_string(d), "--durations", "fixed",
                       "--time-scale", "0.1"});
  auto b = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  test::Collector<bus::ActionStatus> statuses;
  test::Collector<bus::Bid> bids;
  auto status_reader = b->reader<bus::ActionStatus>(statuses.handlers());
  auto bid_reader = b->reader<bus::Bid>(bids.handlers());
  auto calls = b->writer<bus::Call>();
  const std::string run = "3f2b8c1e-1111-4abc-9def-0123456789ab";
  // Ping until the agent answers (calls reach it, bids reach us).
  bus::Call ping;
  ping.run_id = run;
  ping.step_id = -1;
  ping.call_id = "ping";
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (bids.samples().empty() && std::chrono::steady_clock::now() < deadline) {
    calls->write(ping);
    bids.wait_for(1, 200ms);
  }
  ASSERT_FALSE(bids.samples().empty()) << "the agent never answered";
  bus::Call assign;
  assign.run_id = run;
  assign.step_id = 7;
  assign.call_id = "call-duplicated-0001";
  assign.kind = bus::CallKind::assign;
  assign.action = "move";
  assign.args = {"r", "home", "depot"};
  assign.expected_duration = 2.0;
  assign.target_agent = "worker-at-most-once";
  for (int i = 0; i < 3; ++i) calls->write(assign);  // duplicated
  auto succeeded = [&] {
    int n = 0;
    for (const auto& s : statuses.samples()) {
      n += s.run_id == run && s.step_id == 7 && s.state == bus::ActionState::succeeded && s.call_id == "call-duplicated-0001";
    }
    return n;
  };
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (succeeded() == 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(20ms);
  ASSERT_EQ(succeeded(), 1);
  calls->write(assign);  // replayed after the step ended
  assign.call_id = "call-replayed-0002";  // and a stale call for the same step
  calls->write(assign);
  std::this_thread::sleep_for(1500ms);  // the fixed duration (0.2 s wall) would have passed several times
  // A replay may be answered again with the outcome (harmless: the executor has it); what
  // must not happen is a second run, which the agent's own tally below shows.
  // The stale call gets the outcome the agent already has, without a second run.
  bool stale_answered = false;
  for (const auto& s : statuses.samples()) stale_answered |= s.call_id == "call-replayed-0002" && s.state == bus::ActionState::succeeded;
  EXPECT_TRUE(stale_answered);
  // Calls it cannot or must not act on: an action it cannot do, steps out of range, another
  // agent's assignment. The agent ignores them and stays up.
  bus::Call odd = assign;
  odd.action = "teleport";
  odd.call_id = "call-odd-0003";
  calls->write(odd);
  odd = assign;
  odd.step_id = 2147483647;
  odd.call_id = "call-odd-0004";
  odd.kind = bus::CallKind::call_for_bids;
  calls->write(odd);
  odd.step_id = -2;
  odd.kind = bus::CallKind::cancel;
  calls->write(odd);
  odd = assign;
  odd.target_agent = "somebody-else-0001";
  odd.step_id = 8;
  odd.call_id = "call-odd-0005";
  calls->write(odd);
  std::this_thread::sleep_for(500ms);
  kill(worker->pid(), SIGTERM);
  std::string out;
  while (auto line = worker->read_line(10s)) out += *line;
  EXPECT_NE(out.find("stopped after 1 step(s)"), std::string::npos) << out;
}

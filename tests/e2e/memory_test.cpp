// Days of missions in a few seconds: a daemon, an agent and a client (in this process, so the
// counts their code keeps can be read) go through three times as many runs as they keep
// (keep_runs = 4). Every per-run map and the runs held on every keyed topic stay at the bound;
// a late spy and parex-ctl (processes) see only the newest runs, and an old run is "too old to
// be known". Both vendors. And a timed literal's knowledge base goes out when it happens.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <algorithm>
#include <filesystem>
#include <mutex>
#include <thread>

#include "collector.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/agents/agent.hpp"
#include "parex/client/client.hpp"
#include "parex/daemon/daemon.hpp"
#include "parex/sim/lattice.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

constexpr std::size_t kKeep = 4;
constexpr int kRuns = 3 * static_cast<int>(kKeep);

bus::BusOptions keeping(int domain) {
  bus::BusOptions o(domain);
  o.keep_runs = kKeep;
  return o;
}

// A 2 x 2 lattice: four steps, each run a few milliseconds.
client::Submission small_lattice() {
  const auto lattice = sim::make_lattice({2, 2, false});
  return client::Submission::from_texts("lattice-domain.pddl", lattice.domain, "lattice-problem.pddl", lattice.problem, "lattice.plan",
                                        lattice.plan);
}

// The in-process daemon and agent of a test, stopped and joined whatever fails (no std::terminate).
struct Joiner {
  daemon::Daemon& d;
  agents::Agent& a;
  std::thread& dt;
  std::thread& at;
  void stop() {
    if (dt.joinable()) {
      d.stop();
      dt.join();
    }
    if (at.joinable()) {
      a.stop();
      at.join();
    }
  }
  ~Joiner() { stop(); }
};

}  // namespace

class KeepRuns : public ::testing::TestWithParam<std::string> {};

TEST_P(KeepRuns, MapsAndTopicsHoldTheNewestRunsOnly) {
  const std::string vendor_name = GetParam();
  const bus::Vendor vendor = bus::parse_vendor(vendor_name);
  const int d = test::domain::id();

  auto agent_bus = bus::make_bus(vendor, keeping(d));
  agents::AgentOptions ao;
  ao.id = "a1";
  ao.capabilities = {bus::parse_capability("work * * *")};
  ao.time_scale = 0.001;
  agents::SimulatedWork work;
  work.durations = "fixed";
  work.time_scale = 0.001;
  agents::Agent agent(*agent_bus, ao, agents::simulated_performers(work));
  std::thread agent_thread([&] { agent.run(); });

  auto daemon_bus = bus::make_bus(vendor, keeping(d));
  daemon::DaemonOptions dopt;
  dopt.name = "keeper";
  dopt.wait_agents = 1;
  dopt.time_scale = 0.001;
  dopt.name_check = 200ms;
  daemon::Daemon daemon(*daemon_bus, dopt);
  daemon::DaemonMemory most;  // the largest counts seen as runs ended
  daemon.on_run_end = [&](const daemon::RunReport&) {
    const auto m = daemon.memory();
    most.replies = std::max(most.replies, m.replies);
    most.ended = std::max(most.ended, m.ended);
    most.plan_runs = std::max(most.plan_runs, m.plan_runs);
    most.fact_runs = std::max(most.fact_runs, m.fact_runs);
    most.reply_requests = std::max(most.reply_requests, m.reply_requests);
  };
  std::thread daemon_thread([&] { daemon.serve(); });
  Joiner joiner{daemon, agent, daemon_thread, agent_thread};

  const auto plan = small_lattice();
  std::vector<std::string> runs;
  {
    client::ClientOptions co;
    co.vendor = vendor;
    co.domain_id = d;
    co.keep_runs = kKeep;
    co.timeout = 20s;
    client::Client c(co);
    for (int i = 0; i < kRuns; ++i) {
      runs.push_back(c.submit(plan));
      const auto end = c.wait(runs.back(), {}, 30s);
      EXPECT_EQ(end.state, bus::PlanState::succeeded) << end.message;
    }
    // The client itself forgot the oldest runs.
    EXPECT_FALSE(c.status(runs.front(), 0ms).has_value());
    EXPECT_TRUE(c.status(runs.back(), 0ms).has_value());
  }

  // A late joiner: a fresh client (keeping many) sees the newest runs only, on parex/plan.
  {
    client::ClientOptions co;
    co.vendor = vendor;
    co.domain_id = d;
    co.timeout = 20s;
    client::Client late(co);
    const auto seen = late.runs(1500ms);
    EXPECT_LE(seen.size(), kKeep);
    EXPECT_GE(seen.size(), kKeep / 2);
    bool newest = false;
    for (const auto& p : seen) {
      newest = newest || p.run_id == runs.back();
      EXPECT_NE(p.run_id, runs.front());
    }
    EXPECT_TRUE(newest);
  }
  // The same from processes: parex-spy --once --json, and parex-ctl status of the first run.
  {
    test::ChildProcess spy(test::kBin + "/parex-spy", {"--dds", vendor_name, "--domain-id", std::to_string(d), "--once", "--json"});
    const auto view = nlohmann::json::parse(spy.read_all(30s));
    EXPECT_LE(view.at("runs").size(), kKeep) << view.dump();
    EXPECT_GE(view.at("runs").size(), 1u) << view.dump();
    std::string command = "exec " + test::kBin + "/parex-ctl --dds " + vendor_name + " --domain-id " + std::to_string(d) + " --timeout 2 status " +
                          runs.front() + " 2>&1";
    test::ChildProcess ctl("/bin/sh", {"-c", command});
    const std::string said = ctl.read_all(30s);
    EXPECT_EQ(ctl.wait_exit(10s).value_or(-1), 2) << said;
    EXPECT_NE(said.find("too old to be known"), std::string::npos) << said;
  }

  joiner.stop();

  EXPECT_GE(most.plan_runs, kKeep / 2);  // it does keep runs, up to the bound
  EXPECT_LE(most.plan_runs, kKeep);
  EXPECT_LE(most.fact_runs, kKeep);
  EXPECT_LE(most.reply_requests, kKeep);
  EXPECT_LE(most.replies, kKeep);
  EXPECT_LE(most.ended, kKeep);
  const auto am = agent.memory();
  EXPECT_LE(am.runs, kKeep);
  EXPECT_GE(am.runs, 1u);
  EXPECT_LE(am.status_runs, kKeep);
  EXPECT_LE(am.accepted, kKeep * 4);  // 4 steps a run
  EXPECT_LE(am.finished, kKeep * 4);
}

INSTANTIATE_TEST_SUITE_P(Vendors, KeepRuns, ::testing::Values("fastdds", "cyclonedds"));

// The knowledge base after a timed initial literal goes out when the literal happens: the door
// opens at plan time 2 while the only step rests from 0 to 6, and parex/facts says so at 2,
// before the run ends, not at the step's END.
TEST(Facts, ATimedLiteralIsPublishedWhenItHappens) {
  const int d = test::domain::id();
  const auto data = std::filesystem::path(PAREX_SOURCE_DIR) / "tests" / "data" / "til";
  auto watch_bus = bus::make_bus(bus::Vendor::cyclonedds, bus::BusOptions(d));
  test::Collector<bus::KnowledgeState> facts;
  auto reader = watch_bus->reader<bus::KnowledgeState>(facts.handlers());
  auto rester = test::agent({"--id", "r1", "--can", "rest *", "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.5",
                             "--durations", "fixed"});
  test::ChildProcess exec(test::kBin + "/parex-executor", {(data / "domain.pddl").string(), (data / "problem.pddl").string(), (data / "plan.plan").string(),
                                                           "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.5",
                                                           "--wait-agents", "1", "--agent-timeout", "30", "-q"});
  const std::string out = exec.read_all(60s);
  ASSERT_EQ(exec.wait_exit(10s).value_or(-1), 0) << out;
  std::this_thread::sleep_for(300ms);
  bool at_two = false;
  for (const auto& k : facts.samples()) {
    const bool open = std::find(k.facts.begin(), k.facts.end(), "(open d1)") != k.facts.end();
    const bool rested = std::find(k.facts.begin(), k.facts.end(), "(rested r1)") != k.facts.end();
    if (open && !rested) {
      at_two = true;
      EXPECT_NEAR(k.plan_time, 2.0, 0.5);
    }
  }
  EXPECT_TRUE(at_two) << "no knowledge base with the door open and the robot still resting was published";
  reader.reset();
}

// Cyclone DDS 0.10.2 frees the keys a process wrote only with its participant: the daemon (every
// 3 runs) and the agent (every 2) renew their buses between runs (Bus::renew). Every run still
// succeeds, the client never sees the daemon lost, and a late joiner (a client, parex-ctl) still
// finds the newest runs: the renewed writers wrote them again. The client on either vendor.
class Renewal : public ::testing::TestWithParam<std::string> {};

TEST_P(Renewal, ADaemonAndAnAgentThatRenewTheirBusesServeEveryRun) {
  const std::string client_vendor = GetParam();
  const int d = test::domain::id();
  bus::BusOptions renewable = keeping(d);
  renewable.renewable = true;

  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, renewable);
  agents::AgentOptions ao;
  ao.id = "a1";
  ao.capabilities = {bus::parse_capability("work * * *")};
  ao.time_scale = 0.001;
  ao.renew_every = 2;
  agents::SimulatedWork work;
  work.durations = "fixed";
  work.time_scale = 0.001;
  agents::Agent agent(*agent_bus, ao, agents::simulated_performers(work));
  std::thread agent_thread([&] { agent.run(); });

  auto daemon_bus = bus::make_bus(bus::Vendor::cyclonedds, renewable);
  daemon::DaemonOptions dopt;
  dopt.name = "renewer";
  dopt.wait_agents = 1;
  dopt.time_scale = 0.001;
  dopt.name_check = 200ms;
  dopt.renew_every = 3;
  daemon::Daemon daemon(*daemon_bus, dopt);
  std::vector<std::string> logged;
  std::mutex log_mutex;
  daemon.on_log = [&](const std::string& line) {
    std::lock_guard lock(log_mutex);
    logged.push_back(line);
  };
  std::thread daemon_thread([&] { daemon.serve(); });
  Joiner joiner{daemon, agent, daemon_thread, agent_thread};

  const auto plan = small_lattice();
  std::vector<std::string> runs;
  {
    client::ClientOptions co;
    co.vendor = bus::parse_vendor(client_vendor);
    co.domain_id = d;
    co.keep_runs = kKeep;
    co.timeout = 20s;
    client::Client c(co);
    for (int i = 0; i < kRuns; ++i) {
      try {
        runs.push_back(c.submit(plan));
        const auto end = c.wait(runs.back(), {}, 30s);
        EXPECT_EQ(end.state, bus::PlanState::succeeded) << "run " << i << ": " << end.message;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "run " << i << ": " << e.what();
      }
    }
  }
  ASSERT_EQ(runs.size(), static_cast<std::size_t>(kRuns));
  // After the last renewal (at most 3 runs ago) the newest runs are still on parex/plan.
  // The late joiner comes once the renewal after the last run is over: a Fast DDS client made
  // while the Cyclone DDS daemon renewed got none of its runs, in 3-4 tries of 20, for 60 s and
  // more (not solved; README, "Days of missions").
  {
    const std::string last = "bus renewed after " + std::to_string(kRuns) + " runs";
    const auto until = std::chrono::steady_clock::now() + 10s;
    for (;;) {
      {
        std::lock_guard lock(log_mutex);
        if (std::any_of(logged.begin(), logged.end(), [&](const std::string& l) { return l.find(last) != std::string::npos; })) break;
      }
      if (std::chrono::steady_clock::now() > until) {
        ADD_FAILURE() << "the daemon did not log '" << last << "' within 10 s";
        break;
      }
      std::this_thread::sleep_for(10ms);
    }
  }
  {
    client::ClientOptions co;
    co.vendor = bus::parse_vendor(client_vendor);
    co.domain_id = d;
    co.timeout = 20s;
    client::Client late(co);
    // Discovery across vendors can take seconds on a loaded machine: wait for the run itself.
    const auto newest = late.status(runs.back(), 15s);
    ASSERT_TRUE(newest.has_value()) << "a late joiner does not see the newest run";
    EXPECT_EQ(newest->state, bus::PlanState::succeeded);
    EXPECT_LE(late.runs(500ms).size(), kKeep);
  }
  {
    std::string command = "exec " + test::kBin + "/parex-ctl --dds " + client_vendor + " --domain-id " + std::to_string(d) + " --timeout 5 status " +
                          runs.back() + " 2>&1";
    test::ChildProcess ctl("/bin/sh", {"-c", command});
    const std::string said = ctl.read_all(30s);
    EXPECT_EQ(ctl.wait_exit(10s).value_or(-1), 0) << said;
    EXPECT_NE(said.find("SUCCEEDED"), std::string::npos) << said;
  }
  joiner.stop();
  EXPECT_GE(daemon.memory().renewals, kRuns / 3 - 1);
  EXPECT_GE(agent.memory().renewals, kRuns / 2 - 1);
  std::lock_guard lock(log_mutex);
  EXPECT_TRUE(std::any_of(logged.begin(), logged.end(), [](const std::string& l) { return l.find("bus renewed after") != std::string::npos; }));
}

INSTANTIATE_TEST_SUITE_P(ClientVendors, Renewal, ::testing::Values("cyclonedds", "fastdds"));

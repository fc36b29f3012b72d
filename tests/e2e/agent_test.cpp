// parex-agent against a scripted executor in this process. Its work queue: a step assigned while
// the agent is busy starts the moment the step before it ends, not at the agent's next idle wake.
// (A daemon's soak lost 200 ms in a fifth of its runs that way: the queued step waited for the
// agent's 200 ms sleep.) The idle wake is made a minute here, so a late start cannot pass. And a
// step started and cancelled is never run again.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "collector.hpp"
#include "domains.hpp"
#include "parex/agents/agent.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

using Clock = std::chrono::steady_clock;

struct Seen {
  bus::ActionStatus status;
  Clock::time_point at;
};

// An agent of simulated work of fixed durations, on a thread of its own until the test ends.
struct RunningAgent {
  RunningAgent(bus::Bus& bus, const agents::AgentOptions& o)
      : agent(bus, o, agents::simulated_performers(fixed(o.time_scale))), thread([this] { agent.run(); }) {}
  ~RunningAgent() {
    agent.stop();
    thread.join();
  }
  static agents::SimulatedWork fixed(double time_scale) {
    agents::SimulatedWork work;
    work.durations = "fixed";
    work.time_scale = time_scale;
    return work;
  }
  agents::Agent agent;
  std::thread thread;
};

// The assignment of step `step` of `run` (work tSTEP, 1 plan s) to `agent`, under call id
// PREFIX-STEP.
bus::Call assignment(const std::string& run, int step, const std::string& prefix, const std::string& agent) {
  bus::Call c;
  c.run_id = run;
  c.step_id = step;
  c.call_id = prefix + "-" + std::to_string(step);
  c.kind = bus::CallKind::assign;
  c.action = "work";
  c.args = {"t" + std::to_string(step)};
  c.expected_duration = 1.0;
  c.target_agent = agent;
  return c;
}

}  // namespace

TEST(AgentQueue, AStepQueuedBehindAnotherStartsWhenItEnds) {
  const int d = test::domain::id();
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  agents::AgentOptions ao;
  ao.id = "queue-agent";
  ao.capabilities = {bus::parse_capability("work *")};
  ao.time_scale = 0.3;
  ao.idle_wake = 60s;
  ao.progress_period = 60s;
  RunningAgent agent(*agent_bus, ao);

  // The scripted executor.
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto calls = exec_bus->writer<bus::Call>();
  std::mutex m;
  std::vector<Seen> seen;
  auto statuses = exec_bus->reader<bus::ActionStatus>({[&](const bus::ActionStatus& s) {
                                                          std::lock_guard l(m);
                                                          seen.push_back({s, Clock::now()});
                                                        },
                                                        {}});
  auto first = [&](int step, bus::ActionState state) -> std::optional<Clock::time_point> {
    std::lock_guard l(m);
    for (const auto& s : seen) {
      if (s.status.step_id == step && s.status.state == state) return s.at;
    }
    return std::nullopt;
  };
  const std::string run = "run-queue-0001-aaaa";
  // Assigned (again until the agent says so: a first call to a new reader may be lost). A step
  // that starts at once says RUNNING, one that queues ASSIGNED.
  auto acknowledged = [&](int step) { return first(step, bus::ActionState::assigned) || first(step, bus::ActionState::running); };
  auto assign = [&](int step) {
    const bus::Call c = assignment(run, step, "queue-call", ao.id);  // 1 plan s: 0.3 s
    const auto deadline = Clock::now() + 30s;
    while (!acknowledged(step) && Clock::now() < deadline) {
      calls->write(c);
      std::this_thread::sleep_for(50ms);
    }
    return acknowledged(step);
  };
  ASSERT_TRUE(assign(0));
  ASSERT_TRUE(assign(1));
  ASSERT_FALSE(first(1, bus::ActionState::running)) << "the precondition: step 1 queued behind step 0";

  const auto deadline = Clock::now() + 20s;
  while (!first(1, bus::ActionState::running) && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  const auto done0 = first(0, bus::ActionState::succeeded);
  const auto running1 = first(1, bus::ActionState::running);
  ASSERT_TRUE(done0) << "step 0 never ended";
  ASSERT_TRUE(running1) << "step 1 did not start within 20 s of being queued";
  // Started when step 0 ended: within the same wake (seconds of slack for a loaded machine;
  // without the fix it waits for the 60 s idle wake).
  EXPECT_LT(std::chrono::duration<double>(*running1 - *done0).count(), 5.0);
  EXPECT_GE(*running1, *done0 - 1s);
  statuses.reset();
}

// A step the agent started and the executor then cancelled is never run again by it: called for
// bids on it again (the executor took the agent for lost and re-auctions the step), it does not
// bid; assigned it again anyway, it says FAILED at once, under the new call, rather than leaving
// the assignment unanswered (the executor then waited 8 s and blamed "never acknowledged").
TEST(AgentNeverTwice, AStepStartedAndCancelledIsNotBidForAndIsRefusedAtOnce) {
  const int d = test::domain::id();
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  agents::AgentOptions ao;
  ao.id = "twice-agent";
  ao.capabilities = {bus::parse_capability("work *")};
  ao.time_scale = 1.0;
  RunningAgent agent(*agent_bus, ao);

  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto calls = exec_bus->writer<bus::Call>();
  std::mutex m;
  std::vector<bus::ActionStatus> seen;
  std::vector<bus::Bid> bids;
  auto statuses = exec_bus->reader<bus::ActionStatus>({[&](const bus::ActionStatus& s) {
                                                          std::lock_guard l(m);
                                                          seen.push_back(s);
                                                        },
                                                        {}});
  auto bid_reader = exec_bus->reader<bus::Bid>({[&](const bus::Bid& b) {
                                                  std::lock_guard l(m);
                                                  bids.push_back(b);
                                                },
                                                {}});
  auto reported = [&](const std::string& call_id, bus::ActionState state) -> std::optional<bus::ActionStatus> {
    std::lock_guard l(m);
    for (const auto& s : seen) {
      if (s.call_id == call_id && s.state == state) return s;
    }
    return std::nullopt;
  };
  auto bid_on = [&](const std::string& call_id) {
    std::lock_guard l(m);
    return std::any_of(bids.begin(), bids.end(), [&](const bus::Bid& b) { return b.call_id == call_id; });
  };
  const std::string run = "run-twice-0001-aaaa";
  auto call = [&](bus::CallKind kind, int step, const std::string& call_id) {
    bus::Call c;
    c.run_id = run;
    c.step_id = step;
    c.call_id = call_id;
    c.kind = kind;
    c.action = "work";
    c.args = {"t0"};
    c.expected_duration = 60.0;  // a minute: it runs throughout the test
    c.target_agent = kind == bus::CallKind::call_for_bids ? "" : ao.id;
    return c;
  };
  // Written again until answered (a first call to a new reader may be lost).
  auto until = [&](const std::function<bool()>& answered, const std::vector<bus::Call>& cs) {
    const auto deadline = Clock::now() + 20s;
    while (!answered() && Clock::now() < deadline) {
      for (const auto& c : cs) calls->write(c);
      std::this_thread::sleep_for(50ms);
    }
    return answered();
  };
  ASSERT_TRUE(until([&] { return reported("twice-1", bus::ActionState::running).has_value(); }, {call(bus::CallKind::assign, 0, "twice-1")}))
      << "step 0 never started";
  ASSERT_TRUE(until([&] { return reported("twice-1", bus::ActionState::cancelled).has_value(); }, {call(bus::CallKind::cancel, 0, "twice-1")}))
      << "the cancel was never reported";

  // The step's call for bids, then a ping, from one writer: once the ping's bid is here, a bid
  // on the step written before it would be too.
  ASSERT_TRUE(until([&] { return bid_on("twice-ping"); }, {call(bus::CallKind::call_for_bids, 0, "twice-2"), call(bus::CallKind::call_for_bids, -1, "twice-ping")}))
      << "the agent answered no ping";
  EXPECT_FALSE(bid_on("twice-2")) << "the agent bid on a step it had started and that was cancelled";

  ASSERT_TRUE(until([&] { return reported("twice-3", bus::ActionState::failed).has_value(); }, {call(bus::CallKind::assign, 0, "twice-3")}))
      << "the assignment of a step started and cancelled before was left unanswered";
  EXPECT_NE(reported("twice-3", bus::ActionState::failed)->message.find("not run twice"), std::string::npos);
  EXPECT_FALSE(reported("twice-3", bus::ActionState::running)) << "the step ran twice";
  statuses.reset();
  bid_reader.reset();
}

// An agent announces busy and idle (parex/agent) at most once per announce_every: eight short
// steps one after another are sixteen changes, and a fleet of a hundred agents announcing each
// one cost the executor a sample per agent at every turn of a layer. The changes within a period
// go out at its end, as the agent then is: the last announcement says idle.
TEST(AgentAnnouncements, ABurstOfChangesIsAnnouncedOncePerPeriodEndingWithTheNewestState) {
  const int d = test::domain::id();
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  agents::AgentOptions ao;
  ao.id = "quiet-agent";
  ao.capabilities = {bus::parse_capability("work *")};
  ao.time_scale = 0.01;  // a step of 1 plan s: 10 ms
  ao.announce_every = 400ms;
  RunningAgent agent(*agent_bus, ao);

  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto calls = exec_bus->writer<bus::Call>();
  std::mutex m;
  std::vector<bus::ActionStatus> seen;
  std::vector<std::pair<bus::AgentInfo, Clock::time_point>> infos;
  auto statuses = exec_bus->reader<bus::ActionStatus>({[&](const bus::ActionStatus& s) {
                                                          std::lock_guard l(m);
                                                          seen.push_back(s);
                                                        },
                                                        {}});
  auto info_reader = exec_bus->reader<bus::AgentInfo>({[&](const bus::AgentInfo& a) {
                                                         std::lock_guard l(m);
                                                         if (a.agent_id == ao.id) infos.emplace_back(a, Clock::now());
                                                       },
                                                       {}});
  auto ended = [&](int step) {
    std::lock_guard l(m);
    return std::any_of(seen.begin(), seen.end(), [&](const bus::ActionStatus& s) { return s.step_id == step && s.state == bus::ActionState::succeeded; });
  };
  const std::string run = "run-quiet-0001-aaaa";
  const auto from = Clock::now();
  for (int step = 0; step < 8; ++step) {
    const bus::Call c = assignment(run, step, "quiet", ao.id);
    // Written again until it ended (a first call to a new reader may be lost; a repeat of an
    // accepted step is not run again).
    const auto deadline = Clock::now() + 20s;
    while (!ended(step) && Clock::now() < deadline) {
      calls->write(c);
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(ended(step)) << "step " << step << " did not end";
  }
  const auto burst = Clock::now() - from;
  std::this_thread::sleep_for(1200ms);  // the last period's announcement, and no more after it
  std::lock_guard l(m);
  const auto announced = std::count_if(infos.begin(), infos.end(), [&](const auto& i) { return i.second >= from; });
  // One for the first change, one per period of the burst and the wait after, one at the end.
  const auto periods = std::chrono::duration<double>(burst + 1200ms) / ao.announce_every;
  EXPECT_LE(static_cast<double>(announced), periods + 2.0) << "the agent announced " << announced << " times over " << periods << " periods";
  ASSERT_FALSE(infos.empty());
  EXPECT_EQ(infos.back().first.state, bus::AgentState::idle) << "the newest state, idle, was not announced";
  statuses.reset();
  info_reader.reset();
}

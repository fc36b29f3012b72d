// The DDS dispatcher against a scripted agent in this process (another participant, other
// vendor): duplicated, stale and foreign status samples move no step; one done per step.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "collector.hpp"
#include "domains.hpp"
#include "parex/dispatch/dds_dispatcher.hpp"

using namespace parex;
using namespace std::chrono_literals;

TEST(DdsDispatcher, StrayDuplicateAndReplayedStatusSamplesCauseOneDoneEvent) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  const std::string run = "9c1d2e3f-aaaa-4bbb-8ccc-0123456789ab";
  dispatch::DispatchOptions o;
  o.run_id = run;
  o.time_scale = 1.0;
  o.bid_timeout = 3000ms;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);

  // The scripted agent: announces itself, answers pings and calls, and on assignment writes a
  // burst of good and bad status samples.
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  auto status = agent_bus->writer<bus::ActionStatus>();
  info->write({"scripted-agent-0001", {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  std::atomic<bool> assigned{false};
  std::string assigned_call;
  std::mutex m;
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                if (c.kind == bus::CallKind::call_for_bids) {
                                                  bids->write({c.run_id, c.step_id, c.call_id, "scripted-agent-0001", 1.0});
                                                } else if (c.kind == bus::CallKind::assign && !assigned.exchange(true)) {
                                                  std::lock_guard l(m);
                                                  assigned_call = c.call_id;
                                                }
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(1, 30s));
  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "home", "depot"}, 2.0});
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!assigned && std::chrono::steady_clock::now() < deadline) {
    // the dispatcher works inside wait(): drive it until the assignment went out
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ASSERT_TRUE(e.has_value());
    ASSERT_EQ(e->kind, bt::StepEvent::Kind::timer) << "no step event expected before the agent reports";
  }
  ASSERT_TRUE(assigned);
  std::string call;
  {
    std::lock_guard l(m);
    call = assigned_call;
  }
  auto st = [&](const std::string& call_id, const std::string& agent, bus::ActionState s) {
    bus::ActionStatus x;
    x.run_id = run;
    x.step_id = 0;
    x.call_id = call_id;
    x.state = s;
    x.agent_id = agent;
    status->write(x);
  };
  st("stale-call-id-0000", "scripted-agent-0001", bus::ActionState::succeeded);  // a stale call
  st(call, "impostor-agent-0001", bus::ActionState::succeeded);                    // not the winner
  st(call, "scripted-agent-0001", bus::ActionState::running);
  st(call, "scripted-agent-0001", bus::ActionState::succeeded);
  st(call, "scripted-agent-0001", bus::ActionState::succeeded);  // duplicated
  st(call, "scripted-agent-0001", bus::ActionState::running);    // replayed, backwards

  std::vector<bt::StepEvent> events;
  auto until = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < until) {
    dispatcher.wake_at(dispatcher.now() + 0.1);
    auto e = dispatcher.wait();
    if (!e) break;
    if (e->kind == bt::StepEvent::Kind::timer) continue;
    events.push_back(*e);
    // after the done, give duplicates a second to show up
    if (e->kind == bt::StepEvent::Kind::done) until = std::chrono::steady_clock::now() + 1s;
  }
  // Out-of-range and made-up samples: dropped, no event, no crash.
  st("stale-call-id-0000", "scripted-agent-0001", bus::ActionState::succeeded);
  bus::ActionStatus far;
  far.run_id = run;
  far.step_id = 2147483647;
  far.state = bus::ActionState::succeeded;
  far.agent_id = "scripted-agent-0001";
  status->write(far);
  far.step_id = -5;
  status->write(far);
  bids->write({run, 0, "never-made-call-0001", "scripted-agent-0001", 1.0});
  bids->write({run, 0, call, "scripted-agent-0001", std::numeric_limits<double>::quiet_NaN()});
  const auto quiet = std::chrono::steady_clock::now() + 1s;
  while (std::chrono::steady_clock::now() < quiet) {
    dispatcher.wake_at(dispatcher.now() + 0.1);
    auto e = dispatcher.wait();
    if (e && e->kind != bt::StepEvent::Kind::timer) events.push_back(*e);
  }
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, bt::StepEvent::Kind::started);
  EXPECT_EQ(events[1].kind, bt::StepEvent::Kind::done);
  EXPECT_EQ(events[1].agent, "scripted-agent-0001");
}

// A bidder slower than the bid timeout: its bid on a call comes only once the next call for
// the same step is out (the first window has closed). The late bid counts in the step's open
// window, and the step is assigned to it instead of failing after the last retry.
TEST(DdsDispatcher, ABidThatComesAfterItsWindowClosedCountsInTheStepsNextWindow) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  const std::string run = "7a1d2e3f-bbbb-4bbb-8ccc-0123456789ab";
  dispatch::DispatchOptions o;
  o.run_id = run;
  o.bid_timeout = 300ms;
  o.bid_retries = 3;
  o.bid_ahead = false;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  info->write({"slow-agent-0001", {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  std::mutex m;
  std::vector<std::string> calls;  // distinct calls for bids of step 0, in order
  std::string assigned_on;
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                std::lock_guard l(m);
                                                if (c.kind == bus::CallKind::call_for_bids && c.step_id < 0) {
                                                  bids->write({c.run_id, c.step_id, c.call_id, "slow-agent-0001", 0.0});  // pings at once
                                                } else if (c.kind == bus::CallKind::call_for_bids) {
                                                  if (!calls.empty() && calls.back() == c.call_id) return;  // a repeat of the same call
                                                  calls.push_back(c.call_id);
                                                  // answer the call before this one: it comes after its window closed
                                                  if (calls.size() >= 2) bids->write({c.run_id, c.step_id, calls[calls.size() - 2], "slow-agent-0001", 2.0});
                                                } else if (c.kind == bus::CallKind::assign && assigned_on.empty()) {
                                                  assigned_on = c.call_id;
                                                }
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(1, 30s));
  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "home", "depot"}, 2.0});
  std::vector<bt::StepEvent> events;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  for (;;) {
    {
      std::lock_guard l(m);
      if (!assigned_on.empty()) break;
    }
    if (std::chrono::steady_clock::now() > deadline) break;
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    if (e && e->kind != bt::StepEvent::Kind::timer) events.push_back(*e);
  }
  std::lock_guard l(m);
  for (const auto& e : events) EXPECT_NE(e.kind, bt::StepEvent::Kind::failed) << e.message;
  ASSERT_FALSE(assigned_on.empty()) << "the step was never assigned";
  ASSERT_GE(calls.size(), 2u);
  EXPECT_EQ(assigned_on, calls[1]) << "assigned under the window open when the late bid came";
}

// A dispatcher reused for run after run keeps the newest keep_runs runs' step states on
// parex/status: a late joiner sees those and nothing older.
TEST(DdsDispatcher, ALateJoinerSeesOnlyTheNewestRunsSteps) {
  const int d = test::domain::id();
  bus::BusOptions bo(d, "", 1000ms);
  bo.keep_runs = 2;
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, bo);
  dispatch::DispatchOptions o;
  o.run_id = "run-aaaaaaaa-0001";
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  dispatcher.begin(4);
  o.run_id = "run-bbbbbbbb-0002";
  dispatcher.reset(o);
  dispatcher.begin(4);
  o.run_id = "run-cccccccc-0003";
  dispatcher.reset(o);
  dispatcher.begin(3);  // the third run: the first one's steps leave the topic
  dispatcher.drain();   // its steps are announced PENDING (in a run: when the dispatcher is idle)
  auto late_bus = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
  test::Collector<bus::ActionStatus> seen;
  auto reader = late_bus->reader<bus::ActionStatus>(seen.handlers());
  ASSERT_TRUE(seen.wait_for(7, 20s));
  std::this_thread::sleep_for(500ms);  // anything older would have come with the same burst
  EXPECT_EQ(seen.count_if([](const bus::ActionStatus& s) { return s.run_id == "run-cccccccc-0003"; }), 3u);
  EXPECT_EQ(seen.count_if([](const bus::ActionStatus& s) { return s.run_id == "run-bbbbbbbb-0002"; }), 4u);
  EXPECT_EQ(seen.count_if([](const bus::ActionStatus& s) { return s.run_id == "run-aaaaaaaa-0001"; }), 0u);
  reader.reset();
}

// An agent the dispatcher gave up on for its silence, while the agent itself stayed up and idle
// (it announces itself only when its state changes), is ready again for the next run as soon
// as it answers a ping: a daemon must not stop hearing its fleet after one hiccup. (A soak of
// 3,000 runs ended that way: every later run "fewer than 4 agent(s) answered".)
TEST(DdsDispatcher, AnAgentLostToSilenceIsReadyAgainOnceItAnswersAPing) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DispatchOptions o;
  o.run_id = "run-revive-0001-aaaa";
  o.silence = 300ms;
  o.bid_timeout = 500ms;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);

  // The scripted agent: announces itself once; answers every ping, bids for a step once, and
  // once assigned says ASSIGNED and RUNNING, then nothing.
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  auto status = agent_bus->writer<bus::ActionStatus>();
  info->write({"quiet-agent", {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  std::atomic<bool> bid_once{false};
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                if (c.kind == bus::CallKind::call_for_bids && (c.step_id < 0 || !bid_once.exchange(true))) {
                                                  bids->write({c.run_id, c.step_id, c.call_id, "quiet-agent", 1.0});
                                                } else if (c.kind == bus::CallKind::assign && c.target_agent == "quiet-agent") {
                                                  bus::ActionStatus s;
                                                  s.run_id = c.run_id;
                                                  s.step_id = c.step_id;
                                                  s.call_id = c.call_id;
                                                  s.agent_id = "quiet-agent";
                                                  s.state = bus::ActionState::assigned;
                                                  status->write(s);
                                                  s.state = bus::ActionState::running;
                                                  status->write(s);
                                                }
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(1, 30s));
  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "home", "depot"}, 60.0});
  bool failed = false;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!failed && std::chrono::steady_clock::now() < deadline) {
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ASSERT_TRUE(e.has_value());
    failed = e->kind == bt::StepEvent::Kind::failed;  // lost to silence, then no bids
  }
  ASSERT_TRUE(failed) << "the silent agent was never given up on";
  bool lost = false;
  for (const auto& a : dispatcher.agents()) lost = lost || (a.id == "quiet-agent" && !a.alive);
  ASSERT_TRUE(lost) << "the precondition: the dispatcher counts the agent as lost";
  o.run_id = "run-revive-0002-bbbb";
  dispatcher.reset(o);
  EXPECT_TRUE(dispatcher.wait_for_agents(1, 10s)) << "the agent answers pings, yet it is not counted";
  reader.reset();
}

// An agent that bids and then never answers its assignment (the assignment lost on the way, or
// the agent gone deaf): the assignment is sent again under the same call, and after the
// retries the step fails naming it. The executor's own ASSIGNED sample, which its status reader
// gets back, must not pass for the agent's acknowledgement (it did: the resends never went out,
// and only the 30 s silence below would have ended the wait).
TEST(DdsDispatcher, AnAssignmentTheAgentNeverAcknowledgesIsSentAgainThenFails) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DispatchOptions o;
  o.run_id = "run-unacked-0001-aaaa";
  o.bid_timeout = 300ms;
  o.bid_retries = 2;
  o.bid_ahead = false;
  o.silence = 30000ms;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  info->write({"deaf-agent-0001", {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  std::mutex m;
  std::map<std::string, int> assigns;  // call id -> assignments received on it
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                if (c.kind == bus::CallKind::call_for_bids) {
                                                  bids->write({c.run_id, c.step_id, c.call_id, "deaf-agent-0001", 1.0});
                                                } else if (c.kind == bus::CallKind::assign && c.target_agent == "deaf-agent-0001") {
                                                  std::lock_guard l(m);
                                                  ++assigns[c.call_id];  // and never a status sample
                                                }
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(1, 30s));
  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "home", "depot"}, 2.0});
  std::optional<bt::StepEvent> failed;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!failed && std::chrono::steady_clock::now() < deadline) {
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ASSERT_TRUE(e.has_value());
    if (e->kind == bt::StepEvent::Kind::failed) failed = e;
  }
  ASSERT_TRUE(failed) << "the step never failed: the unacknowledged assignment was taken as acknowledged";
  EXPECT_NE(failed->message.find("never acknowledged"), std::string::npos) << failed->message;
  std::lock_guard l(m);
  ASSERT_EQ(assigns.size(), 1u) << "one auction, one call";
  EXPECT_GE(assigns.begin()->second, 2) << "the assignment was not sent again";
  reader.reset();
}

// A step won ahead is started by one call; when that call is lost the agent keeps holding the
// step (its reservation was acknowledged long before). The start is sent again until the agent
// says it came: this scripted agent ignores the first start, and the step runs on the second.
TEST(DdsDispatcher, ALostStartOfAReservedStepIsSentAgain) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DispatchOptions o;
  o.run_id = "run-loststart-0001-aaaa";
  o.bid_timeout = 300ms;
  o.bid_retries = 3;
  o.silence = 30000ms;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  const std::string me = "forgetful-agent-0001";
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  auto status = agent_bus->writer<bus::ActionStatus>();
  info->write({me, {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  std::mutex m;
  int starts = 0;
  auto report = [&](const bus::Call& c, bus::ActionState state, const std::string& message) {
    bus::ActionStatus s;
    s.run_id = c.run_id;
    s.step_id = c.step_id;
    s.call_id = c.call_id;
    s.state = state;
    s.agent_id = me;
    s.message = message;
    if (state == bus::ActionState::succeeded) s.work_time = 0.01;
    status->write(s);
  };
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                if (c.kind == bus::CallKind::call_for_bids) {
                                                  bids->write({c.run_id, c.step_id, c.call_id, me, 1.0});
                                                } else if (c.target_agent != me) {
                                                } else if (c.kind == bus::CallKind::reserve) {
                                                  report(c, bus::ActionState::assigned, bus::kReserved);
                                                } else if (c.kind == bus::CallKind::start) {
                                                  std::lock_guard l(m);
                                                  if (++starts == 1) return;  // lost
                                                  report(c, bus::ActionState::running, "");
                                                  report(c, bus::ActionState::succeeded, "");
                                                }
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(1, 30s));
  dispatcher.begin(1);
  const bt::StepCall call{0, "move", {"r", "home", "depot"}, 2.0};
  dispatcher.prepare(call);
  const auto held_by = std::chrono::steady_clock::now() + 20s;
  while (!dispatcher.reserved(0) && std::chrono::steady_clock::now() < held_by) {
    dispatcher.drain();
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(dispatcher.reserved(0)) << "the auction ahead did not end in a reservation";
  dispatcher.start(call);
  std::optional<bt::StepEvent> done;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!done && std::chrono::steady_clock::now() < deadline) {
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ASSERT_TRUE(e.has_value());
    ASSERT_NE(e->kind, bt::StepEvent::Kind::failed) << e->message;
    if (e->kind == bt::StepEvent::Kind::done) done = e;
  }
  ASSERT_TRUE(done) << "the step never ran: its lost start was not sent again";
  std::lock_guard l(m);
  EXPECT_GE(starts, 2);
  reader.reset();
}

// Won ahead, a step goes to an agent that runs one of the steps it waits for: that agent is free
// when the step is enabled. Here a1 and a2 offer the same for step 2, which waits for step 0
// (a2 runs it) and not for step 1 (a1 runs it): a2 gets it, though a1 comes first in id order.
TEST(DdsDispatcher, AStepWonAheadGoesToTheAgentThatRunsTheStepItWaitsFor) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DispatchOptions o;
  o.run_id = "run-after-0001-aaaa";
  o.bid_timeout = 300ms;
  o.bid_retries = 3;
  o.silence = 30000ms;
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  auto info = agent_bus->writer<bus::AgentInfo>();
  auto bids = agent_bus->writer<bus::Bid>();
  auto status = agent_bus->writer<bus::ActionStatus>();
  for (const std::string id : {"a1", "a2"}) info->write({id, {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  // Offers: step 0 to a2, step 1 to a1; for step 2 the same from both.
  auto offer = [](const std::string& agent, int step) {
    if (step == 0) return agent == "a2" ? 1.0 : 50.0;
    if (step == 1) return agent == "a1" ? 1.0 : 50.0;
    return 20.0;
  };
  std::mutex m;
  std::map<int, std::string> holder;  // step -> the agent it was assigned or reserved to
  auto reader = agent_bus->reader<bus::Call>({[&](const bus::Call& c) {
                                                if (c.kind == bus::CallKind::call_for_bids) {
                                                  for (const std::string id : {"a1", "a2"}) bids->write({c.run_id, c.step_id, c.call_id, id, c.step_id < 0 ? 0.0 : offer(id, c.step_id)});
                                                  return;
                                                }
                                                if (c.kind != bus::CallKind::assign && c.kind != bus::CallKind::reserve) return;
                                                bus::ActionStatus s;
                                                s.run_id = c.run_id;
                                                s.step_id = c.step_id;
                                                s.call_id = c.call_id;
                                                s.agent_id = c.target_agent;
                                                s.state = c.kind == bus::CallKind::reserve ? bus::ActionState::assigned : bus::ActionState::running;
                                                s.message = c.kind == bus::CallKind::reserve ? bus::kReserved : "";
                                                status->write(s);  // runs, and never ends within the test
                                                std::lock_guard l(m);
                                                holder.emplace(c.step_id, c.target_agent);
                                              },
                                              {}});
  ASSERT_TRUE(dispatcher.wait_for_agents(2, 30s));
  dispatcher.begin(3, true, {{}, {}, {0}});
  auto wait_for_holder = [&](int step) {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    for (;;) {
      {
        std::lock_guard l(m);
        if (holder.count(step)) return holder.at(step);
      }
      if (std::chrono::steady_clock::now() > deadline) return std::string("nobody");
      dispatcher.wake_at(dispatcher.now() + 0.05);
      auto e = dispatcher.wait();
      if (e && e->kind == bt::StepEvent::Kind::failed) return "failed: " + e->message;
    }
  };
  dispatcher.start({0, "move", {"r", "a", "b"}, 2.0});
  ASSERT_EQ(wait_for_holder(0), "a2");
  dispatcher.start({1, "move", {"r", "c", "d"}, 2.0});
  ASSERT_EQ(wait_for_holder(1), "a1");
  dispatcher.prepare({2, "move", {"r", "b", "e"}, 2.0});  // ahead: step 0 still runs
  EXPECT_EQ(wait_for_holder(2), "a2") << "won ahead by an agent that is busy with a step it does not wait for";
  reader.reset();
}

namespace {

// Agents on `bus`, each with its channel, that can do every move: they bid 1.0 (or `price`) at once (or, for
// a step in `slow_steps`, 300 ms late the first time each is asked) and run what they are
// assigned until the test ends. What each call reached and who holds each step is recorded.
struct ScriptedFleet {
  ScriptedFleet(bus::Bus& bus, const std::vector<std::string>& ids, std::set<int> slow_steps = {})
      : info(bus.writer<bus::AgentInfo>()), bids(bus.writer<bus::Bid>()), status(bus.writer<bus::ActionStatus>()), slow(std::move(slow_steps)) {
    for (const auto& id : ids) {
      readers.push_back(bus.call_reader_for({[this, id](const bus::Call& c) { on_call(id, c); }, {}}, {id}));
    }
    for (const auto& id : ids) info->write({id, {{"move", {"*", "*", "*"}}}, bus::AgentState::idle, "", -1});
  }
  ~ScriptedFleet() { readers.clear(); }

  void on_call(const std::string& id, const bus::Call& c) {
    if (!c.target_agent.empty() && c.target_agent != id) return;
    if (c.kind == bus::CallKind::call_for_bids) {
      bool late = false;
      if (c.step_id >= 0) {
        std::lock_guard l(m);
        saw[c.step_id].insert(id);
        late = slow.count(c.step_id) && slowed.insert({c.step_id, id}).second;
      }
      if (late) std::this_thread::sleep_for(300ms);
      const bus::Bid b{c.run_id, c.step_id, c.call_id, id, c.step_id < 0 ? 0.0 : price ? price(id, c.step_id) : 1.0};
      {
        std::lock_guard l(m);
        if (hold.count(c.step_id)) {
          held.push_back(b);  // written by release_bids()
          return;
        }
      }
      bids->write(b);
      return;
    }
    if (c.kind == bus::CallKind::cancel) {
      std::lock_guard l(m);
      cancelled.insert(c.step_id);
      return;
    }
    if (c.kind == bus::CallKind::reserve) {
      std::lock_guard l(m);
      reserver.emplace(c.step_id, id);  // not acknowledged: the dispatcher sends it again later
      return;
    }
    if (c.kind != bus::CallKind::assign) return;
    bus::ActionStatus s;
    s.run_id = c.run_id;
    s.step_id = c.step_id;
    s.call_id = c.call_id;
    s.agent_id = id;
    s.state = bus::ActionState::running;
    status->write(s);  // runs, and never ends within the test (unless finish())
    std::lock_guard l(m);
    holder.emplace(c.step_id, id);
    running[c.step_id] = s;
  }
  // The bids held back (steps in `hold`) are written, and later ones are not held.
  void release_bids() {
    std::vector<bus::Bid> out;
    {
      std::lock_guard l(m);
      hold.clear();
      out.swap(held);
    }
    for (const auto& b : out) bids->write(b);
  }
  // The agent running `step` reports it done.
  void finish(int step) {
    bus::ActionStatus s;
    {
      std::lock_guard l(m);
      s = running.at(step);
    }
    s.state = bus::ActionState::succeeded;
    status->write(s);
  }
  std::size_t holders() {
    std::lock_guard l(m);
    return holder.size();
  }

  std::function<double(const std::string& agent, int step)> price;  // an agent's bid (default 1.0); set before any call
  std::unique_ptr<bus::Writer<bus::AgentInfo>> info;
  std::unique_ptr<bus::Writer<bus::Bid>> bids;
  std::unique_ptr<bus::Writer<bus::ActionStatus>> status;
  const std::set<int> slow;
  std::mutex m;
  std::map<int, std::set<std::string>> saw;  // step -> the agents its calls for bids reached
  std::map<int, std::string> holder;
  std::set<std::pair<int, std::string>> slowed;
  std::set<int> cancelled;  // steps the dispatcher cancelled
  std::map<int, std::string> reserver;  // step -> the agent it was first reserved to
  std::set<int> hold;  // steps whose bids are held until release_bids()
  std::vector<bus::Bid> held;
  std::map<int, bus::ActionStatus> running;  // by step: the RUNNING sample written
  std::vector<std::unique_ptr<bus::Reader<bus::Call>>> readers;
};

// Ticks `dispatcher` until `fleet` holds `n` steps (false: 20 s passed, or a step failed).
bool wait_for_holders(dispatch::DdsDispatcher& dispatcher, ScriptedFleet& fleet, std::size_t n) {
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (fleet.holders() < n) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    if (e && e->kind == bt::StepEvent::Kind::failed) return false;
  }
  return true;
}

// Waits until the dispatcher knows the `n` agents and their channels are in step.
void wait_for_channels(dispatch::DdsDispatcher& dispatcher, int n) {
  ASSERT_TRUE(dispatcher.wait_for_agents(n, 30s));
  const auto ready_by = std::chrono::steady_clock::now() + 20s;
  while (dispatcher.ready_channels() < n && std::chrono::steady_clock::now() < ready_by) dispatcher.wait_for_agents(n, 1s);
  ASSERT_EQ(dispatcher.ready_channels(), n) << "the agents' channels never answered their pings";
}

dispatch::DispatchOptions few_bidders(const std::string& run_id) {
  dispatch::DispatchOptions o;
  o.run_id = run_id;
  o.bid_timeout = 3000ms;
  o.silence = 30000ms;
  o.max_bidders = 2;
  o.ask_all_up_to = 0;
  return o;
}

}  // namespace

// One agent can do the steps (a robot's own actions): once it has answered and its channel
// is in step, a step is assigned to it at once, with no call for bids (one bidder decides
// nothing).
TEST(DdsDispatcher, AStepOnlyOneAgentCanDoIsAssignedWithoutAnAuction) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DdsDispatcher dispatcher(*exec_bus, few_bidders("run-one-0001-aaaa"));
  ScriptedFleet fleet(*agent_bus, {"a1"});
  wait_for_channels(dispatcher, 1);
  if (HasFatalFailure()) return;

  dispatcher.begin(2);
  dispatcher.start({0, "move", {"r", "x", "y"}, 2.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1)) << "step 0 was not assigned";
  std::lock_guard l(fleet.m);
  EXPECT_EQ(fleet.holder.at(0), "a1");
  EXPECT_EQ(fleet.saw.count(0), 0u) << "step 0 was called for bids from its only capable agent";
}

// The only agent that can do a step never acknowledges its reservation (these scripted agents
// ignore reservations; a gone agent does the same): the reservation is sent again, then
// dropped, not failed, and the step is assigned when it starts.
TEST(DdsDispatcher, AReservationNeverAcknowledgedIsDroppedAndTheStepAssignedAtItsStart) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DispatchOptions o = few_bidders("run-one-0002-aaaa");
  o.bid_timeout = 200ms;  // four sends of the reservation: 0.8 s
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);
  ScriptedFleet fleet(*agent_bus, {"a1"});
  wait_for_channels(dispatcher, 1);
  if (HasFatalFailure()) return;

  dispatcher.begin(1);
  const bt::StepCall call{0, "move", {"r", "x", "y"}, 2.0};
  dispatcher.prepare(call);
  const auto given_up_by = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < given_up_by) {
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ASSERT_FALSE(e && e->kind == bt::StepEvent::Kind::failed) << "a step only prepared failed: " << e->message;
  }
  EXPECT_FALSE(dispatcher.reserved(0));
  dispatcher.start(call);
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1)) << "the step was not assigned at its start";
  std::lock_guard l(fleet.m);
  EXPECT_EQ(fleet.holder.at(0), "a1");
}

// Six agents can do every step and max_bidders is 2: each call for bids reaches two of them,
// on their channels, and the others never see it; six calls at once are asked of different
// pairs (the open calls count as load), and the six steps go to six different agents.
TEST(DdsDispatcher, AStepManyCanDoIsCalledForBidsFromTheFewLeastLoaded) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  dispatch::DdsDispatcher dispatcher(*exec_bus, few_bidders("run-few-0001-aaaa"));
  ScriptedFleet fleet(*agent_bus, {"a1", "a2", "a3", "a4", "a5", "a6"});
  wait_for_channels(dispatcher, 6);
  if (HasFatalFailure()) return;

  dispatcher.begin(6);
  for (int step = 0; step < 6; ++step) dispatcher.start({step, "move", {"r", "x" + std::to_string(step), "y"}, 2.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 6)) << "not every step was assigned";
  std::lock_guard l(fleet.m);
  std::set<std::string> holders;
  for (const auto& [step, agent] : fleet.holder) holders.insert(agent);
  EXPECT_EQ(holders.size(), 6u) << "two steps went to one agent while another was idle";
  for (int step = 0; step < 6; ++step) EXPECT_EQ(fleet.saw[step].size(), 2u) << "step " << step << "'s call reached " << fleet.saw[step].size() << " agents";
}

namespace {

// A dispatcher and a scripted fleet of `ids` on a domain of their own.
struct Rig {
  Rig(dispatch::DispatchOptions o, const std::vector<std::string>& ids, std::set<int> slow_steps = {})
      : domain(test::domain::id()),
        exec_bus(bus::make_bus(bus::Vendor::cyclonedds, {domain, "", 1000ms})),
        agent_bus(bus::make_bus(bus::Vendor::cyclonedds, {domain, "", 1000ms})),
        dispatcher(*exec_bus, std::move(o)),
        fleet(*agent_bus, ids, std::move(slow_steps)) {}
  int domain;
  std::unique_ptr<bus::Bus> exec_bus;
  std::unique_ptr<bus::Bus> agent_bus;
  dispatch::DdsDispatcher dispatcher;
  ScriptedFleet fleet;
};

// few_bidders, with no retry: a window that times out fails the step (a retry would ask every
// agent, and pass for the round a test is about).
dispatch::DispatchOptions no_retry(const std::string& run_id) {
  dispatch::DispatchOptions o = few_bidders(run_id);
  o.bid_retries = 0;
  return o;
}

// a1 runs step 0 (100 s) and a2 step 3 (`step3` s); step 2's bids are held from then on.
testing::AssertionResult a1_and_a2_busy(Rig& rig, double step3) {
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  if (!wait_for_holders(dispatcher, fleet, 1)) return testing::AssertionFailure() << "step 0 was not assigned";
  dispatcher.start({3, "move", {"r", "x3", "y"}, step3});
  if (!wait_for_holders(dispatcher, fleet, 2)) return testing::AssertionFailure() << "step 3 was not assigned";
  std::lock_guard l(fleet.m);
  if (fleet.holder[0] != "a1" || fleet.holder[3] != "a2") {
    return testing::AssertionFailure() << "steps 0 and 3 went to " << fleet.holder[0] << " and " << fleet.holder[3];
  }
  fleet.hold = {2};
  return testing::AssertionSuccess();
}

}  // namespace

// Three agents can do every step and max_bidders is 2. a1 runs step 0; steps 1 and 2 are
// called at once. Both are called of a2 and a3, which would be free: a1, busy, is not asked.
// Step 1 closes first and goes to a2 (step 2's bids come late); step 2 then goes to a3,
// without a second round.
TEST(DdsDispatcher, AStepIsCalledForBidsFromAgentsThatWouldBeFreeNotFromABusyOne) {
  Rig rig(few_bidders("run-wide-0001-aaaa"), {"a1", "a2", "a3"}, {2});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 3);
  if (HasFatalFailure()) return;

  dispatcher.begin(3);
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1));
  dispatcher.start({1, "move", {"r", "x1", "y"}, 100.0});
  dispatcher.start({2, "move", {"r", "x2", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 3)) << "not every step was assigned";
  std::lock_guard l(fleet.m);
  EXPECT_EQ(fleet.holder[0], "a1");
  EXPECT_EQ(fleet.holder[1], "a2");
  EXPECT_EQ(fleet.holder[2], "a3") << "step 2 went to an agent that was busy while a3 was idle";
  EXPECT_EQ(fleet.saw[1], (std::set<std::string>{"a2", "a3"}));
  EXPECT_EQ(fleet.saw[2], (std::set<std::string>{"a2", "a3"})) << "step 2 was called of a1, which was busy";
}

// Three agents, max_bidders 2: a1 runs step 0 (100 s) and a2 step 3 (300 s), so steps 1 and 2,
// called at once, are both called of a3 (the only one free) and of a1 (busy for less long than
// a2, even counting a duration for step 1's call). Step 1 goes to a3. Then a2 ends step 3, and
// only then do step 2's bids come: both its bidders are busy, and a2, which it did not ask, is
// free. Step 2 is called again, of a2, and goes to it.
TEST(DdsDispatcher, AStepWhoseFewBiddersWereAllTakenIsCalledOfAnAgentFreeSince) {
  Rig rig(no_retry("run-free-0001-aaaa"), {"a1", "a2", "a3"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 3);
  if (HasFatalFailure()) return;

  dispatcher.begin(4);
  ASSERT_TRUE(a1_and_a2_busy(rig, 300.0));
  dispatcher.start({1, "move", {"r", "x1", "y"}, 100.0});
  dispatcher.start({2, "move", {"r", "x2", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 3)) << "step 1 was not assigned";
  const auto asked_by = std::chrono::steady_clock::now() + 20s;
  for (;;) {
    {
      std::lock_guard l(fleet.m);
      if (fleet.saw[2].size() == 2 || std::chrono::steady_clock::now() > asked_by) break;
    }
    std::this_thread::sleep_for(5ms);
  }
  {
    std::lock_guard l(fleet.m);
    EXPECT_EQ(fleet.holder[1], "a3");
    ASSERT_EQ(fleet.saw[2], (std::set<std::string>{"a1", "a3"}));
  }
  fleet.finish(3);
  bool ended = false;
  const auto ended_by = std::chrono::steady_clock::now() + 20s;
  while (!ended && std::chrono::steady_clock::now() < ended_by) {
    dispatcher.wake_at(dispatcher.now() + 0.05);
    auto e = dispatcher.wait();
    ended = e && e->kind == bt::StepEvent::Kind::done && e->step == 3;
  }
  ASSERT_TRUE(ended) << "a2's end of step 3 never reached the dispatcher";
  fleet.release_bids();
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 4)) << "step 2 was not assigned";
  std::lock_guard l(fleet.m);
  EXPECT_EQ(fleet.holder[2], "a2") << "step 2 went to an agent that was busy while a2 was free";
  EXPECT_EQ(fleet.saw[2], (std::set<std::string>{"a1", "a2", "a3"})) << "step 2 was not called again of a2";
}

// Four agents, max_bidders 2: a1 runs step 0 (100 s) and a2 step 3 (30 s). Steps 1, 4 and 2
// are called at once, each of a3 and a4 (free), and step 2's bids are held until steps 1 and 4
// went to a3 and a4. Every bidder of step 2 is then busy for 100 s, and no agent is free. a2,
// which it did not ask, is busy too, but ends 70 s sooner: step 2 is called again, of a2, and
// goes to it. (Asking again only agents that would be free in time queued it 100 s behind.)
TEST(DdsDispatcher, AStepWhoseFewBiddersWereAllTakenIsCalledOfAnAgentThatStartsItSooner) {
  Rig rig(no_retry("run-soon-0001-aaaa"), {"a1", "a2", "a3", "a4"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 4);
  if (HasFatalFailure()) return;

  dispatcher.begin(5);
  ASSERT_TRUE(a1_and_a2_busy(rig, 30.0));
  dispatcher.start({1, "move", {"r", "x1", "y"}, 100.0});
  dispatcher.start({4, "move", {"r", "x4", "y"}, 100.0});
  dispatcher.start({2, "move", {"r", "x2", "y"}, 2.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 4)) << "steps 1 and 4 were not assigned";
  {
    std::lock_guard l(fleet.m);
    ASSERT_EQ(fleet.saw[2], (std::set<std::string>{"a3", "a4"}));
    EXPECT_EQ((std::set<std::string>{fleet.holder[1], fleet.holder[4]}), (std::set<std::string>{"a3", "a4"}));
  }
  fleet.release_bids();
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 5)) << "step 2 was not assigned";
  std::lock_guard l(fleet.m);
  EXPECT_EQ(fleet.holder[2], "a2") << "step 2 was queued 100 s behind another while a2 would start it 70 s sooner";
  EXPECT_EQ(fleet.saw[2].count("a2"), 1u) << "step 2 was not called again of a2";
}

// DDS reports an agent lost (its AgentInfo writer went away) and then, within the grace
// (loss_grace), sees it again: an agent renewing its bus (Bus::renew) between runs does that, and
// still runs the step it was given. The step is not cancelled nor called for bids again, and its
// end counts. (Without the grace the running step was cancelled, called for bids again, and
// given back to the same agent, which never runs a step twice: the run failed.)
TEST(DdsDispatcher, AnAgentLostAndSeenAgainWithinTheGraceKeepsItsStep) {
  dispatch::DispatchOptions o = few_bidders("run-back-0001-aaaa");
  o.loss_grace = 3000ms;  // a loaded machine's rediscovery fits in it
  Rig rig(o, {"a1", "a2"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 2);
  if (HasFatalFailure()) return;

  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1));
  std::string holder;
  {
    std::lock_guard l(fleet.m);
    holder = fleet.holder[0];
  }
  // The fleet's announcements go away (both agents reported lost), and come back.
  fleet.info.reset();
  auto pump = [&](std::chrono::milliseconds d, const std::function<bool(const bt::StepEvent&)>& stop) {
    const auto until = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < until) {
      dispatcher.wake_at(dispatcher.now() + 0.02);
      auto e = dispatcher.wait();
      if (e && stop(*e)) return true;
    }
    return false;
  };
  const auto failed = [](const bt::StepEvent& e) { return e.kind == bt::StepEvent::Kind::failed; };
  EXPECT_FALSE(pump(300ms, failed));
  fleet.info = rig.agent_bus->writer<bus::AgentInfo>();
  for (const auto& id : {"a1", "a2"}) fleet.info->write({id, {{"move", {"*", "*", "*"}}}, bus::AgentState::busy, "", -1});
  // Past the grace: the step stayed where it was.
  EXPECT_FALSE(pump(4000ms, failed)) << "the step failed";
  {
    std::lock_guard l(fleet.m);
    EXPECT_FALSE(fleet.cancelled.count(0)) << "the step of an agent seen again was cancelled";
  }
  // Its end, under the call it was given (called for bids again, the step would have a new one).
  fleet.finish(0);
  EXPECT_TRUE(pump(20000ms, [](const bt::StepEvent& e) { return e.kind == bt::StepEvent::Kind::done && e.step == 0; }))
      << "the end of the step by " << holder << " did not count";
}

// ... and one not seen again within the grace loses its step: it is called for bids again.
TEST(DdsDispatcher, AnAgentLostForLongerThanTheGraceLosesItsStep) {
  dispatch::DispatchOptions o = few_bidders("run-gone-0001-aaaa");
  o.loss_grace = 200ms;
  Rig rig(o, {"a1", "a2"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 2);
  if (HasFatalFailure()) return;

  dispatcher.begin(1);
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1));
  fleet.info.reset();
  const auto until = std::chrono::steady_clock::now() + 20s;
  bool cancelled = false;
  while (!cancelled && std::chrono::steady_clock::now() < until) {
    dispatcher.wake_at(dispatcher.now() + 0.02);
    dispatcher.wait();
    std::lock_guard l(fleet.m);
    cancelled = fleet.cancelled.count(0) > 0;
  }
  EXPECT_TRUE(cancelled) << "the step of an agent lost for good was never cancelled";
}

// While a step that starts now is being auctioned, an auction ahead (a step prepared, whose
// START waits only on work under way) waits for it: the bids that a start needs come first. (A
// plan's first layer of a hundred calls, with the second layer's hundred auctions ahead between
// them, took twice as long to start.) Once the step is awarded, the auction ahead goes out. (It
// waits for a call's first 5 re-send periods at most: one nobody answers holds nothing back.)
TEST(DdsDispatcher, AnAuctionAheadWaitsForTheAuctionsOfStepsThatStartNow) {
  dispatch::DispatchOptions o = few_bidders("run-ahead-0001-aaaa");
  o.first_resend = 400ms;  // auctions ahead wait for at most 5 of these: longer than the hold below
  Rig rig(o, {"a1", "a2"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 2);
  if (HasFatalFailure()) return;

  dispatcher.begin(2, true, {{}, {0}});
  {
    std::lock_guard l(fleet.m);
    fleet.hold = {0};
  }
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  dispatcher.prepare({1, "move", {"r", "x1", "y"}, 100.0});
  const auto held_until = std::chrono::steady_clock::now() + 500ms;
  while (std::chrono::steady_clock::now() < held_until) {
    dispatcher.wake_at(dispatcher.now() + 0.02);
    dispatcher.wait();
  }
  {
    std::lock_guard l(fleet.m);
    ASSERT_EQ(fleet.saw[0].size(), 2u) << "step 0 was not called for bids";
    EXPECT_TRUE(fleet.saw[1].empty()) << "step 1 was called for bids ahead while step 0, which starts now, waited for its bids";
  }
  fleet.release_bids();
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1)) << "step 0 was not assigned";
  const auto called_by = std::chrono::steady_clock::now() + 20s;
  bool called = false;
  while (!called && std::chrono::steady_clock::now() < called_by) {
    dispatcher.wake_at(dispatcher.now() + 0.02);
    dispatcher.wait();
    std::lock_guard l(fleet.m);
    called = !fleet.saw[1].empty();
  }
  EXPECT_TRUE(called) << "step 1's auction ahead never went out after step 0 was awarded";
}

// A reservation takes its agent's slot only from when the step's own predecessors end, and the
// agent is free before that. Three agents: a1 runs step 0 (100 s) and holds step 1 (after 0), so
// step 2 (after 0 too) is reserved to a2; a3 runs step 3 (50 s). Step 4, 1 s, can start now:
// a2, idle until step 2 can start in 100 s, fits it in that gap (cost 1), where a3 would take it
// only in 50 s. (Counted as busy from now until its reservation ends, a2 lost to a3.)
TEST(DdsDispatcher, AnAgentHoldingAReservationForLaterTakesAShortStepBefore) {
  dispatch::DispatchOptions o = few_bidders("run-gap-0001-aaaa");
  o.ask_all_up_to = 32;  // every agent bids
  o.bid_timeout = 10000ms;  // reservations are not acknowledged here: not sent again meanwhile
  Rig rig(o, {"a1", "a2", "a3"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 3);
  if (HasFatalFailure()) return;
  auto reserved_to = [&](int step) {
    const auto until = std::chrono::steady_clock::now() + 20s;
    for (;;) {
      {
        std::lock_guard l(fleet.m);
        if (auto r = fleet.reserver.find(step); r != fleet.reserver.end()) return r->second;
      }
      if (std::chrono::steady_clock::now() > until) return std::string("(none)");
      dispatcher.wake_at(dispatcher.now() + 0.02);
      dispatcher.wait();
    }
  };

  dispatcher.begin(5, true, {{}, {0}, {0}, {}, {}});
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1));
  dispatcher.prepare({1, "move", {"r", "x1", "y"}, 1.0});
  ASSERT_EQ(reserved_to(1), "a1") << "step 1 goes to the agent that runs its predecessor";
  dispatcher.prepare({2, "move", {"r", "x2", "y"}, 1.0});
  ASSERT_EQ(reserved_to(2), "a2");
  dispatcher.start({3, "move", {"r", "x3", "y"}, 50.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 2));
  {
    std::lock_guard l(fleet.m);
    ASSERT_EQ(fleet.holder[3], "a3") << "of two idle agents, step 3 goes to the one that holds nothing";
  }
  dispatcher.prepare({4, "move", {"r", "x4", "y"}, 1.0});
  EXPECT_EQ(reserved_to(4), "a2") << "a2 is free for 100 s before its reservation can start";
}

// The steps of a run are announced PENDING when the dispatcher has nothing else to handle, not
// all before the first call (1,000 samples took 10 ms ahead of a lattice's first layer). A step
// called for bids before its turn is never announced PENDING after: its states only move
// forward.
TEST(DdsDispatcher, StepsAreAnnouncedPendingWhenIdleAndNeverAfterTheirCall) {
  Rig rig(few_bidders("run-pend-0001-aaaa"), {"a1", "a2"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  wait_for_channels(dispatcher, 2);
  if (HasFatalFailure()) return;
  test::Collector<bus::ActionStatus> seen;
  auto reader = rig.agent_bus->reader<bus::ActionStatus>(seen.handlers());

  dispatcher.begin(200);
  dispatcher.start({0, "move", {"r", "x0", "y"}, 100.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 1));
  const auto pending = [&](int step) {
    return seen.count_if([&](const bus::ActionStatus& s) { return s.step_id == step && s.state == bus::ActionState::pending; });
  };
  const auto by = std::chrono::steady_clock::now() + 20s;
  while (pending(199) == 0 && std::chrono::steady_clock::now() < by) {
    dispatcher.wake_at(dispatcher.now() + 0.02);
    dispatcher.wait();
  }
  for (int step = 1; step < 200; ++step) EXPECT_EQ(pending(step), 1u) << "step " << step << " was not announced PENDING once";
  EXPECT_EQ(pending(0), 0u) << "step 0, called for bids before its turn came, was announced PENDING";
  EXPECT_GE(seen.count_if([](const bus::ActionStatus& s) { return s.step_id == 0 && s.state == bus::ActionState::bidding; }), 1u);
  reader.reset();
}

// An agent that announces another parex release is named in one warning with both releases,
// however often it announces itself; an agent of this release is not.
TEST(DdsDispatcher, AnAgentOfAnotherParexReleaseIsNamedWithBothReleasesOnce) {
  const int d = test::domain::id();
  auto exec_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto agent_bus = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
  std::ostringstream log;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
  spdlog::default_logger()->sinks().push_back(sink);
  dispatch::DispatchOptions o;
  o.run_id = "5a1b2c3d-0000-4000-8000-00000000a1b2";
  dispatch::DdsDispatcher dispatcher(*exec_bus, o);

  auto info = agent_bus->writer<bus::AgentInfo>();
  bus::AgentInfo older{"older-release-agent", {{"move", {"*"}}}, bus::AgentState::idle, "", -1};
  older.parex_version = "0.0.9";
  const bus::AgentInfo current{"this-release-agent", {{"move", {"*"}}}, bus::AgentState::idle, "", -1};
  auto seen = [&] {
    std::map<std::string, std::string> versions;
    for (const auto& a : dispatcher.agents()) versions[a.id] = a.parex_version;
    return versions;
  };
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (seen().size() < 2 && std::chrono::steady_clock::now() < deadline) {
    info->write(older);  // written again until seen: a sample just after a match can be lost
    info->write(current);
    std::this_thread::sleep_for(50ms);
    dispatcher.drain();
  }
  older.state = bus::AgentState::busy;  // announced again: no second warning
  info->write(older);
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(30ms);
    dispatcher.drain();
  }
  auto& sinks = spdlog::default_logger()->sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());

  const auto versions = seen();
  ASSERT_EQ(versions.size(), 2u);
  EXPECT_EQ(versions.at("older-release-agent"), "0.0.9");
  EXPECT_EQ(versions.at("this-release-agent"), bus::kParexVersion);
  const std::string text = log.str();
  const std::string warning = std::string("agent older-release-agent runs parex 0.0.9, this program parex ") + bus::kParexVersion;
  std::size_t count = 0;
  for (auto at = text.find(warning); at != std::string::npos; at = text.find(warning, at + 1)) ++count;
  EXPECT_EQ(count, 1u) << text;
  EXPECT_EQ(text.find("this-release-agent runs parex"), std::string::npos) << text;
}

// Two steps called at once, both bid on by a1 and a2, their windows closing together: step 0 is
// a little cheaper on a1 (5 against 6), step 1 far cheaper there (5 against 100). One at a time
// in plan order, a1 would take step 0 and, its bid not counting that award, step 1 too, with a2
// idle; awarded together, step 0 goes to a2 and step 1 to a1.
TEST(DdsDispatcher, StepsWhoseWindowsCloseTogetherAreAwardedAsOneAssignment) {
  for (const bool together : {true, false}) {
    SCOPED_TRACE(together ? "batch award" : "one at a time");
    dispatch::DispatchOptions o = few_bidders(together ? "run-batch-0001-aaaa" : "run-batch-0002-aaaa");
    o.batch_award = together;
    Rig rig(o, {"a1", "a2"});
    auto& dispatcher = rig.dispatcher;
    auto& fleet = rig.fleet;
    fleet.price = [](const std::string& agent, int step) { return agent == "a1" ? 5.0 : step == 0 ? 6.0 : 100.0; };
    wait_for_channels(dispatcher, 2);
    if (HasFatalFailure()) return;

    dispatcher.begin(2);
    fleet.hold = {0, 1};
    dispatcher.start({0, "move", {"r", "x0", "y"}, 1.0});
    dispatcher.start({1, "move", {"r", "x1", "y"}, 1.0});
    // Both calls reach both agents; then every bid is written while the dispatcher does not
    // look, so that one drain() reads them all and closes both windows in one batch.
    const auto asked_by = std::chrono::steady_clock::now() + 10s;
    for (;;) {
      {
        std::lock_guard l(fleet.m);
        if (fleet.held.size() >= 4) break;
      }
      ASSERT_LT(std::chrono::steady_clock::now(), asked_by) << "the calls did not reach both agents";
      std::this_thread::sleep_for(10ms);
    }
    fleet.release_bids();
    std::this_thread::sleep_for(500ms);
    dispatcher.drain();
    ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 2)) << "not both steps were assigned";
    std::lock_guard l(fleet.m);
    if (together) {
      EXPECT_EQ(fleet.holder[0], "a2");
      EXPECT_EQ(fleet.holder[1], "a1");
    } else {
      EXPECT_EQ(fleet.holder[0], "a1");
      EXPECT_EQ(fleet.holder[1], "a1") << "one at a time, a1's bid for step 1 wins although a1 was just given step 0";
    }
  }
}

// Agents of this release read batches: the calls a burst of steps makes go to each agent's
// channel as one CallBatch, not one message per call. Six steps started at once, each called of
// two of three agents on their channels: each agent gets its calls for bids in one batch (four
// on average); every step is still assigned.
TEST(DdsDispatcher, TheCallsOfABurstGoToEachAgentAsOneBatch) {
  Rig rig(few_bidders("run-burst-0001-aaaa"), {"a1", "a2", "a3"});
  auto& dispatcher = rig.dispatcher;
  auto& fleet = rig.fleet;
  std::mutex m;
  std::vector<bus::CallBatch> batches;
  auto observer = rig.agent_bus->call_reader_for({}, {"*"}, [&](const bus::CallBatch& b) {
    std::lock_guard l(m);
    batches.push_back(b);
  });
  wait_for_channels(dispatcher, 3);
  if (HasFatalFailure()) return;

  dispatcher.begin(6);
  for (int step = 0; step < 6; ++step) dispatcher.start({step, "move", {"r", "x" + std::to_string(step), "y"}, 2.0});
  ASSERT_TRUE(wait_for_holders(dispatcher, fleet, 6)) << "not every step was assigned";
  std::lock_guard l(m);
  std::size_t most = 0;
  for (const auto& b : batches) {
    std::size_t for_bids = 0;
    for (const auto& c : b.calls) {
      EXPECT_EQ(c.target_agent, b.target_agent) << "a call in " << b.target_agent << "'s batch names another agent";
      for_bids += c.kind == bus::CallKind::call_for_bids && c.step_id >= 0;
    }
    most = std::max(most, for_bids);
  }
  EXPECT_GE(most, 3u) << "no agent got three or more of its calls for bids in one batch (" << batches.size() << " batches seen)";
}

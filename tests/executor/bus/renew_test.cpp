// Bus::renew(): a Cyclone DDS bus deletes its participant (freeing the domain's key map, which
// Cyclone DDS 0.10.2 never shrinks) and makes it again with every reader and writer in place.
// What peers must see: the transient-local history again, every sample written during the
// renewal, and the renewed process's readers meeting their writers again.
#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

#include "collector.hpp"
#include "domains.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

class Renew : public ::testing::TestWithParam<bus::Vendor> {};

int domain_for(bus::Vendor peer) { return test::domain::id(peer == bus::Vendor::fastdds ? 1 : 0); }

bus::ActionStatus status(int step, bus::ActionState state = bus::ActionState::succeeded) {
  return {"11111111-0000-4000-8000-000000000001", step, "c" + std::to_string(step), state, "r1", 1.0, 0.0, 0.0, 0.0, "", ""};
}

std::set<int> steps_of(const std::vector<bus::ActionStatus>& samples) {
  std::set<int> out;
  for (const auto& s : samples) out.insert(s.step_id);
  return out;
}

template <class R>
bool wait_matched(const R& r, int n, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (r.matched_writers() < n) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

}  // namespace

TEST(RenewFast, FastDdsNeedsNoRenewalAndSaysSo) {
  bus::BusOptions o(test::domain::id(1));
  o.renewable = true;
  auto b = bus::make_bus(bus::Vendor::fastdds, o);
  EXPECT_FALSE(b->renew());
  EXPECT_EQ(b->renewals(), 0);
}

TEST_P(Renew, AWriterOfStatusKeepsItsHistoryAndLosesNoSampleWrittenMeanwhile) {
  const bus::Vendor peer = GetParam();
  bus::BusOptions o(domain_for(peer));
  o.renewable = true;
  auto renewed = bus::make_bus(bus::Vendor::cyclonedds, o);
  auto other = bus::make_bus(peer, bus::BusOptions(domain_for(peer)));

  auto writer = renewed->writer<bus::ActionStatus>();
  test::Collector<bus::ActionStatus> early;
  auto early_reader = other->reader<bus::ActionStatus>(early.handlers());
  ASSERT_TRUE(wait_matched(*early_reader, 1, 10s));

  // Steps 0..99 before, 100..599 from another thread while the bus renews twice.
  for (int i = 0; i < 100; ++i) writer->write(status(i));
  std::atomic<bool> done{false};
  std::thread more([&] {
    for (int i = 100; i < 600; ++i) {
      writer->write(status(i));
      if (i % 50 == 0) std::this_thread::sleep_for(2ms);
    }
    done = true;
  });
  EXPECT_TRUE(renewed->renew());
  EXPECT_TRUE(renewed->renew());
  more.join();
  EXPECT_EQ(renewed->renewals(), 2);

  // The reader that was there all along ends with every step (some more than once).
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (steps_of(early.samples()).size() < 600 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(20ms);
  EXPECT_EQ(steps_of(early.samples()).size(), 600u) << "a sample written during a renewal was lost";

  // A reader that joins after the renewals gets the whole history: the last sample of each step.
  test::Collector<bus::ActionStatus> late;
  auto late_reader = other->reader<bus::ActionStatus>(late.handlers());
  ASSERT_TRUE(late.wait_for(600, 20s)) << "the late joiner got " << late.samples().size() << " of 600";
  EXPECT_EQ(steps_of(late.samples()).size(), 600u);

  // Written after: both readers get it.
  writer->write(status(1000, bus::ActionState::running));
  auto has_1000 = [](const bus::ActionStatus& s) { return s.step_id == 1000; };
  const auto until2 = std::chrono::steady_clock::now() + 10s;
  while ((early.count_if(has_1000) == 0 || late.count_if(has_1000) == 0) && std::chrono::steady_clock::now() < until2) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(late.count_if(has_1000), 1u);
  EXPECT_GE(early.count_if(has_1000), 1u);
}

TEST_P(Renew, ItsReadersMeetTheirWritersAgainAndGetTheirHistory) {
  const bus::Vendor peer = GetParam();
  bus::BusOptions o(domain_for(peer));
  o.renewable = true;
  auto renewed = bus::make_bus(bus::Vendor::cyclonedds, o);
  auto other = bus::make_bus(peer, bus::BusOptions(domain_for(peer)));

  auto info = other->writer<bus::AgentInfo>();
  auto bids = other->writer<bus::Bid>();
  bus::AgentInfo a;
  a.agent_id = "r7";
  a.capabilities = {{"move", {}}};
  info->write(a);

  test::Collector<bus::AgentInfo> agents;
  test::Collector<bus::Bid> got_bids;
  auto agent_reader = renewed->reader<bus::AgentInfo>(agents.handlers());
  auto bid_reader = renewed->reader<bus::Bid>(got_bids.handlers());
  ASSERT_TRUE(agents.wait_for(1, 10s));
  ASSERT_TRUE(renewed->renew());
  // The history again, on the new participant; then a volatile sample once matched.
  ASSERT_TRUE(agents.wait_for(2, 10s)) << "the renewed reader did not get the agent's announcement again";
  EXPECT_EQ(agents.samples().back().agent_id, "r7");
  ASSERT_TRUE(wait_matched(*bid_reader, 1, 10s));
  // A volatile sample written right after a match may be lost (docs/dds.md, interoperability 8): write until one comes.
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (got_bids.samples().empty() && std::chrono::steady_clock::now() < until) {
    bids->write({"11111111-0000-4000-8000-000000000001", 3, "call-3", "r7", 2.5});
    got_bids.wait_for(1, 100ms);
  }
  ASSERT_FALSE(got_bids.samples().empty()) << "the renewed bid reader never got a bid";
  EXPECT_EQ(got_bids.samples().front().cost, 2.5);
  // Nothing was reported lost: the peer's writers never went.
  EXPECT_TRUE(agents.lost().empty());
}

INSTANTIATE_TEST_SUITE_P(Peers, Renew, ::testing::Values(bus::Vendor::cyclonedds, bus::Vendor::fastdds),
                         [](const auto& info) { return std::string("cyclonedds_with_") + bus::to_string(info.param); });

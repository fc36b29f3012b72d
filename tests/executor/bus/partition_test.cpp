// Partitions separate fleets on one domain: a reader sees only its own partition's writers.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "collector.hpp"
#include "domains.hpp"

using namespace parex;
using namespace std::chrono_literals;

TEST(BusPartitions, FleetsInDifferentPartitionsNeverMeet) {
  const int domain = test::domain::id();
  auto fleet_a = bus::make_bus(bus::Vendor::cyclonedds, {domain, "fleet-a", 1000ms});
  auto fleet_b = bus::make_bus(bus::Vendor::fastdds, {domain, "fleet-b", 1000ms});
  auto writer_a = bus::make_bus(bus::Vendor::fastdds, {domain, "fleet-a", 1000ms});
  test::Collector<bus::PlanStatus> in_a;
  test::Collector<bus::PlanStatus> in_b;
  auto reader_a = fleet_a->reader<bus::PlanStatus>(in_a.handlers());
  auto reader_b = fleet_b->reader<bus::PlanStatus>(in_b.handlers());
  auto w = writer_a->writer<bus::PlanStatus>();
  bus::PlanStatus plan;
  plan.run_id = "0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9";
  w->write(plan);
  ASSERT_TRUE(in_a.wait_for(1, 20s));
  EXPECT_FALSE(in_b.wait_for(1, 1500ms)) << "a reader in another partition received the sample";
}

namespace {

struct ChannelCombo {
  bus::Vendor writer;
  bus::Vendor reader;
  std::string partition;  // the fleet's
  int domain;
};

class AgentChannel : public ::testing::TestWithParam<ChannelCombo> {};

bus::Call call(const std::string& id, const std::string& target = "") {
  bus::Call c;
  c.run_id = "0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9";
  c.step_id = 1;
  c.call_id = id;
  c.kind = target.empty() ? bus::CallKind::call_for_bids : bus::CallKind::assign;
  c.action = "move";
  c.target_agent = target;
  return c;
}

std::size_t with_prefix(test::Collector<bus::Call>& c, const std::string& prefix) {
  return c.count_if([&](const bus::Call& s) { return s.call_id.rfind(prefix, 0) == 0; });
}

}  // namespace

TEST(AgentChannelNames, AreThePartitionUnderTheFleetsAndNeverAPattern) {
  EXPECT_EQ(bus::agent_channel("", "robot1"), "parex-to/robot1");
  EXPECT_EQ(bus::agent_channel("kitchen", "robot1"), "kitchen/parex-to/robot1");
  EXPECT_EQ(bus::agent_channel("", "*"), "parex-to/*");  // an observer's: every agent's
  EXPECT_EQ(bus::agent_channel("", "r*"), "");
  EXPECT_EQ(bus::agent_channel("", "r?"), "");
  EXPECT_EQ(bus::agent_channel("", "r[1]"), "");
  EXPECT_EQ(bus::agent_channel("", ""), "");
}

// Calls written to one agent's channel reach that agent's reader and an observer's ("*"), never
// another agent's or a reader of the fleet's calls only; the fleet's calls still reach them all.
TEST_P(AgentChannel, ACallToOneAgentReachesOnlyThatAgent) {
  const ChannelCombo combo = GetParam();
  auto exec_bus = bus::make_bus(combo.writer, {combo.domain, combo.partition, 1000ms});
  auto agent_bus = bus::make_bus(combo.reader, {combo.domain, combo.partition, 1000ms});
  test::Collector<bus::Call> at_a1, at_a2, at_observer, at_fleet_only;
  auto r1 = agent_bus->call_reader_for(at_a1.handlers(), {"a1"});
  auto r2 = agent_bus->call_reader_for(at_a2.handlers(), {"a2"});
  auto observer = agent_bus->call_reader_for(at_observer.handlers(), {"*"});
  auto fleet_only = agent_bus->reader<bus::Call>(at_fleet_only.handlers());
  auto fleet = exec_bus->writer<bus::Call>();
  auto to_a1 = exec_bus->call_writer_to("a1");
  ASSERT_TRUE(to_a1);
  EXPECT_FALSE(exec_bus->call_writer_to("a*")) << "an id with a wildcard must not make a channel";
  // Matched: a1's channel has a1's reader and the observer; the fleet's writer all four.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((to_a1->matched_readers() < 2 || fleet->matched_readers() < 4) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(to_a1->matched_readers(), 2) << "a1's channel should match a1's reader and the observer only";
  ASSERT_EQ(fleet->matched_readers(), 4);
  // In step (a sample just after a match can be lost, docs/dds.md, interoperability 8): write until each arrived.
  while ((with_prefix(at_a1, "sync-a1") == 0 || with_prefix(at_a2, "sync-all") == 0 || with_prefix(at_fleet_only, "sync-all") == 0 ||
          with_prefix(at_observer, "sync-a1") == 0) &&
         std::chrono::steady_clock::now() < deadline) {
    to_a1->write(call("sync-a1", "a1"));
    fleet->write(call("sync-all"));
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_GT(with_prefix(at_a1, "sync-a1"), 0U) << "a1's channel never reached a1";
  ASSERT_GT(with_prefix(at_observer, "sync-a1"), 0U) << "a1's channel never reached the observer";
  ASSERT_GT(with_prefix(at_a2, "sync-all"), 0U) << "the fleet's calls never reached a2's channel reader";
  for (int i = 0; i < 5; ++i) to_a1->write(call("to-a1-" + std::to_string(i), "a1"));
  fleet->write(call("after"));
  ASSERT_TRUE(to_a1->wait_for_acks(10s));
  ASSERT_TRUE(fleet->wait_for_acks(10s));
  EXPECT_EQ(with_prefix(at_a1, "to-a1-"), 5U);
  EXPECT_EQ(with_prefix(at_observer, "to-a1-"), 5U);
  EXPECT_EQ(with_prefix(at_a2, "after"), 1U);
  EXPECT_EQ(with_prefix(at_fleet_only, "after"), 1U);
  EXPECT_EQ(with_prefix(at_a1, "after"), 1U) << "an agent's channel reader must take the fleet's calls too";
  EXPECT_EQ(with_prefix(at_a2, "sync-a1") + with_prefix(at_a2, "to-a1-"), 0U) << "a2 received calls written to a1's channel";
  EXPECT_EQ(with_prefix(at_fleet_only, "sync-a1") + with_prefix(at_fleet_only, "to-a1-"), 0U)
      << "a reader of the fleet's calls received calls written to a1's channel";
}

// A batch of calls written to one agent's channel (parex/calls) reaches that agent's reader
// whole and in order (on_batch), an observer's one call at a time, never another agent's; the
// agent's bids on them come back as one BidBatch, intact.
TEST_P(AgentChannel, ABatchOfCallsReachesOnlyThatAgentAndItsBidsComeBackAsOne) {
  const ChannelCombo combo = GetParam();
  auto exec_bus = bus::make_bus(combo.writer, {combo.domain, combo.partition, 1000ms});
  auto agent_bus = bus::make_bus(combo.reader, {combo.domain, combo.partition, 1000ms});
  test::Collector<bus::CallBatch> at_a1;
  test::Collector<bus::Call> at_a2, at_observer, at_a1_single;
  auto r1 = agent_bus->call_reader_for(at_a1_single.handlers(), {"a1"}, at_a1.handlers().on_sample);
  auto r2 = agent_bus->call_reader_for(at_a2.handlers(), {"a2"});
  auto observer = agent_bus->call_reader_for(at_observer.handlers(), {"*"});
  auto to_a1 = exec_bus->batch_writer_to("a1");
  ASSERT_TRUE(to_a1);
  EXPECT_FALSE(exec_bus->batch_writer_to("a*"));
  test::Collector<bus::BidBatch> bids;
  auto bid_reader = exec_bus->reader<bus::BidBatch>(bids.handlers());
  auto bid_writer = agent_bus->writer<bus::BidBatch>();
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((to_a1->matched_readers() < 2 || bid_writer->matched_readers() < 1) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(to_a1->matched_readers(), 2) << "a1's batch channel should match a1's reader and the observer only";
  bus::CallBatch sync{"0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9", "a1", {call("sync-a1", "a1")}};
  while ((at_a1.count_if([](const bus::CallBatch&) { return true; }) == 0 || with_prefix(at_observer, "sync-a1") == 0) &&
         std::chrono::steady_clock::now() < deadline) {
    to_a1->write(sync);
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_GT(with_prefix(at_observer, "sync-a1"), 0U) << "a1's batch channel never reached the observer";
  bus::CallBatch batch{"0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9", "a1", {}};
  for (int i = 0; i < 5; ++i) {
    bus::Call c = call("batched-" + std::to_string(i), i % 2 ? "a1" : "");
    c.step_id = i;
    c.args = {"r" + std::to_string(i), "a", "b"};
    batch.calls.push_back(c);
  }
  to_a1->write(batch);
  ASSERT_TRUE(to_a1->wait_for_acks(10s));
  ASSERT_TRUE(at_a1.wait_for(2, 10s));
  const auto got = at_a1.samples();
  EXPECT_EQ(std::count(got.begin(), got.end(), batch), 1) << "the batch did not arrive once and intact";
  EXPECT_EQ(with_prefix(at_a1_single, "batched-"), 0U) << "with on_batch, batched calls must not also come one by one";
  EXPECT_EQ(with_prefix(at_observer, "batched-"), 5U);
  std::vector<std::string> order;
  for (const auto& c : at_observer.samples())
    if (c.call_id.rfind("batched-", 0) == 0) order.push_back(c.call_id);
  EXPECT_EQ(order, (std::vector<std::string>{"batched-0", "batched-1", "batched-2", "batched-3", "batched-4"}));
  EXPECT_EQ(with_prefix(at_a2, "batched-") + with_prefix(at_a2, "sync-a1"), 0U) << "a2 received a batch written to a1's channel";

  bus::BidBatch answer{"0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9", "a1", {{0, "batched-0", 1.5}, {3, "batched-3", 7.25}}};
  while (bids.count_if([&](const bus::BidBatch& b) { return b == answer; }) == 0 && std::chrono::steady_clock::now() < deadline) {
    bid_writer->write(answer);
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_GT(bids.count_if([&](const bus::BidBatch& b) { return b == answer; }), 0U) << "the bid batch never arrived intact";
  bus::CallBatch too_big{"r", "a1", std::vector<bus::Call>(bus::kBatchMax + 1, call("x", "a1"))};
  EXPECT_THROW(to_a1->write(too_big), bus::BusError);
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, AgentChannel,
    ::testing::Values(ChannelCombo{bus::Vendor::fastdds, bus::Vendor::fastdds, "", test::domain::id(0)},
                      ChannelCombo{bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, "", test::domain::id(1)},
                      ChannelCombo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, "", test::domain::id(2)},
                      ChannelCombo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, "", test::domain::id(3)},
                      ChannelCombo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, "kitchen", test::domain::id(4)},
                      ChannelCombo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, "kitchen", test::domain::id(5)}),
    [](const auto& info) {
      return std::string(bus::to_string(info.param.writer)) + "_to_" + bus::to_string(info.param.reader) +
             (info.param.partition.empty() ? "" : "_in_a_partition");
    });

// Liveliness: SIGKILL of a process that owns an agent-info writer is noticed by a reader
// (same or other vendor) within the lease plus a bounded margin. Starts one bus_probe
// process per case and kills it.
#include <gtest/gtest.h>

#include "child_process.hpp"
#include "collector.hpp"
#include "domains.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

struct Combo {
  bus::Vendor writer;
  bus::Vendor reader;
  int domain;
};

class Liveliness : public ::testing::TestWithParam<Combo> {};

constexpr auto kLease = 500ms;
// What the vendors promise: the loss within the lease after the last assertion, and Fast DDS at
// the latest at the participant's lease (docs/dds.md, interoperability 10; the bus sets it to at
// least 2 s). Both check leases on timer threads of their own, which a loaded machine delays:
// Fast DDS to Fast DDS, beside other tests, took 3.5, 6.5 and once 11 s (sanitized pass); alone
// it comes after about 500 ms. So these tests run alone (RUN_SERIAL), and the margin is ten
// participant leases: what fails here is a loss that is never reported, or one slower than any
// lease explains. A run does not wait on this: the dispatcher's own silence check (2 s on the
// executor's clock) gives up an agent that stops reporting.
constexpr auto kMargin = 20000ms;

}  // namespace

TEST_P(Liveliness, KilledAgentWriterIsReportedLostWithinLeasePlusMargin) {
  const Combo combo = GetParam();
  auto reader_bus = bus::make_bus(combo.reader, {combo.domain, "", kLease});
  test::Collector<bus::AgentInfo> agents;
  auto reader = reader_bus->reader<bus::AgentInfo>(agents.handlers());
  const std::string id = "agent-liveliness-" + std::to_string(combo.domain);
  test::ChildProcess holder(PAREX_BUS_PROBE, {"hold-agent", bus::to_string(combo.writer),
                                                 std::to_string(combo.domain),
                                                 std::to_string(kLease.count()), id});
  ASSERT_TRUE(holder.wait_for_line("ready", 60s));
  ASSERT_TRUE(agents.wait_for(1, 10s));
  EXPECT_EQ(agents.samples().front().agent_id, id);
  EXPECT_TRUE(agents.lost().empty()) << "lost before it was killed";

  const auto killed_at = std::chrono::steady_clock::now();
  holder.kill_hard();
  ASSERT_TRUE(agents.wait_for_lost(1, kLease + kMargin)) << "loss not reported within lease + margin";
  const auto detected = std::chrono::steady_clock::now() - killed_at;
  EXPECT_EQ(agents.lost().front().agent_id, id);
  std::cout << "detected loss after "
            << std::chrono::duration_cast<std::chrono::milliseconds>(detected).count() << " ms\n";
}

TEST(LivelinessAlive, AWriterThatKeepsRunningIsNotReportedLost) {
  const int domain = test::domain::id(4);
  auto reader_bus = bus::make_bus(bus::Vendor::cyclonedds, {domain, "", kLease});
  test::Collector<bus::AgentInfo> agents;
  auto reader = reader_bus->reader<bus::AgentInfo>(agents.handlers());
  test::ChildProcess holder(PAREX_BUS_PROBE, {"hold-agent", "fastdds", std::to_string(domain),
                                                 std::to_string(kLease.count()), "agent-keeps-running"});
  ASSERT_TRUE(holder.wait_for_line("ready", 60s));
  ASSERT_TRUE(agents.wait_for(1, 10s));
  EXPECT_FALSE(agents.wait_for_lost(1, kLease * 4)) << "an alive writer was reported lost";
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, Liveliness,
    ::testing::Values(Combo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::id(0)},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, test::domain::id(1)},
                      Combo{bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::id(2)},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::id(3)}),
    [](const auto& info) {
      return std::string(bus::to_string(info.param.writer)) + "_to_" + bus::to_string(info.param.reader);
    });

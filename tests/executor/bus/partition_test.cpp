// Partitions separate fleets on one domain: a reader sees only its own partition's writers.
#include <gtest/gtest.h>

#include <thread>

#include "collector.hpp"
#include "domains.hpp"

using namespace parex;
using namespace std::chrono_literals;

TEST(BusPartitions, FleetsInDifferentPartitionsNeverMeet) {
  const int domain = test::domain::kPartitions;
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

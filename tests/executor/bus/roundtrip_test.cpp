// Each backend round-trips every message type with all fields, in one process (two participants).
#include <gtest/gtest.h>

#include <thread>

#include "domains.hpp"
#include "expect_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;
using test::AllTopicsCollector;

namespace {

template <class T>
void write_all(bus::Writer<T>& w, const std::vector<T>& samples) {
  for (const auto& s : samples) w.write(s);
  EXPECT_TRUE(w.wait_for_acks(10s)) << bus::Topic<T>::spec.name;
}

void round_trip(bus::Vendor writer_vendor, bus::Vendor reader_vendor, int domain) {
  auto reader_bus = bus::make_bus(reader_vendor, {domain, "", 1000ms, {}});
  auto writer_bus = bus::make_bus(writer_vendor, {domain, "", 1000ms, {}});
  AllTopicsCollector c(*reader_bus);
  auto calls = writer_bus->writer<bus::Call>();
  auto bids = writer_bus->writer<bus::Bid>();
  auto statuses = writer_bus->writer<bus::ActionStatus>();
  auto agents = writer_bus->writer<bus::AgentInfo>();
  auto plans = writer_bus->writer<bus::PlanStatus>();
  ASSERT_TRUE(c.wait_matched(20s)) << "readers did not match the writers within 20 s";
  // Volatile samples reach a reader only once it has synchronised with the writer.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!test::wait_for_sentinels(c, 50ms) && std::chrono::steady_clock::now() < deadline) {
    calls->write(test::sentinel(bus::Tag<bus::Call>{}));
    bids->write(test::sentinel(bus::Tag<bus::Bid>{}));
    statuses->write(test::sentinel(bus::Tag<bus::ActionStatus>{}));
    agents->write(test::sentinel(bus::Tag<bus::AgentInfo>{}));
    plans->write(test::sentinel(bus::Tag<bus::PlanStatus>{}));
  }
  ASSERT_TRUE(test::wait_for_sentinels(c, 0ms)) << "readers did not synchronise within 20 s";
  write_all(*calls, test::sample_calls());
  write_all(*bids, test::sample_bids());
  write_all(*statuses, test::sample_statuses());
  write_all(*agents, test::sample_agents());
  write_all(*plans, test::sample_plans());
  test::wait_and_expect_all_topics(c, 15s);
}

}  // namespace

TEST(BusRoundTrip, FastDdsCarriesEveryFieldOfEveryTopic) {
  round_trip(bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::id());
}

TEST(BusRoundTrip, CycloneDdsCarriesEveryFieldOfEveryTopic) {
  round_trip(bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::id());
}

TEST(BusRoundTrip, BothVendorsInOneProcessInteroperate) {
  round_trip(bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::id());
}

// Transient-local: a reader that joins late gets the latest sample of every key, nothing older.
#include <gtest/gtest.h>

#include <map>
#include <thread>

#include "collector.hpp"
#include "domains.hpp"
#include "wire_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

struct Combo {
  bus::Vendor writer;
  bus::Vendor reader;
  int domain;
};

class LateJoiner : public ::testing::TestWithParam<Combo> {};

std::string run_id(int i) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%08x-0000-4000-8000-%012d", i, i);
  return buf;
}

}  // namespace

TEST_P(LateJoiner, GetsTheLatestSampleOfEachOf200KeysAndNothingOlder) {
  const Combo combo = GetParam();
  constexpr int kKeys = 200;
  auto writer_bus = bus::make_bus(combo.writer, {combo.domain, "", 1000ms});
  auto writer = writer_bus->writer<bus::ActionStatus>();
  const bus::ActionState versions[] = {bus::ActionState::bidding, bus::ActionState::running,
                                       bus::ActionState::succeeded};
  for (auto state : versions) {
    for (int k = 0; k < kKeys; ++k) {
      writer->write({run_id(k % 7), k, "call-" + std::to_string(k), state, "robot1", 0.0, 0.0, 0.0, 0.0,
                     std::string("v") + bus::to_string(state)});
    }
  }

  auto reader_bus = bus::make_bus(combo.reader, {combo.domain, "", 1000ms});
  test::Collector<bus::ActionStatus> got;
  auto reader = reader_bus->reader<bus::ActionStatus>(got.handlers());
  ASSERT_TRUE(got.wait_for(kKeys, 20s)) << "received only " << got.samples().size() << " of " << kKeys;
  std::this_thread::sleep_for(500ms);  // anything older would arrive with the history; give it time

  const auto samples = got.samples();
  EXPECT_EQ(samples.size(), static_cast<std::size_t>(kKeys));
  std::map<int, int> per_key;
  for (const auto& s : samples) {
    ++per_key[s.step_id];
    EXPECT_EQ(s.state, bus::ActionState::succeeded) << "step " << s.step_id << " got an older sample";
    EXPECT_EQ(s.run_id, run_id(s.step_id % 7));
  }
  EXPECT_EQ(per_key.size(), static_cast<std::size_t>(kKeys));
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, LateJoiner,
    ::testing::Values(Combo{bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::kLateJoinerBase + 0},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::kLateJoinerBase + 1},
                      Combo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::kLateJoinerBase + 2},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, test::domain::kLateJoinerBase + 3}),
    [](const auto& info) {
      return std::string(bus::to_string(info.param.writer)) + "_to_" + bus::to_string(info.param.reader);
    });

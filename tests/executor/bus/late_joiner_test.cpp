// Transient-local: a reader that joins late gets the latest sample of every key, nothing older.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <thread>
#include <vector>

#include "collector.hpp"
#include "domains.hpp"
#include "parex/bus/recent.hpp"
#include "wire_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

struct Combo {
  bus::Vendor writer;
  bus::Vendor reader;
  int domain;
};

// The four vendor pairs, each on a domain of this process's block.
std::vector<Combo> vendor_pairs() {
  return {Combo{bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::id(0)},
          Combo{bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::id(1)},
          Combo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::id(2)},
          Combo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, test::domain::id(3)}};
}

std::string pair_name(const ::testing::TestParamInfo<Combo>& info) {
  return std::string(bus::to_string(info.param.writer)) + "_to_" + bus::to_string(info.param.reader);
}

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
                     std::string("v") + bus::to_string(state), ""});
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

INSTANTIATE_TEST_SUITE_P(Vendors, LateJoiner, ::testing::ValuesIn(vendor_pairs()), pair_name);

// Volatile topics stay volatile for their readers: a parex/call reader that joins after 200 calls
// (another reader took them) gets none of them, only what is written once it is matched. (The
// Fast DDS backend's writers keep their history on every topic; this is what must not change.)
class VolatileLateJoiner : public ::testing::TestWithParam<Combo> {};

TEST_P(VolatileLateJoiner, ACallReaderThatJoinsLateGetsNoCallWrittenBeforeIt) {
  const Combo combo = GetParam();
  auto writer_bus = bus::make_bus(combo.writer, {combo.domain, "", 1000ms});
  auto reader_bus = bus::make_bus(combo.reader, {combo.domain, "", 1000ms});
  auto writer = writer_bus->writer<bus::Call>();
  test::Collector<bus::Call> early;
  auto early_reader = reader_bus->reader<bus::Call>(early.handlers());
  auto call = [](const std::string& id) {
    bus::Call c;
    c.run_id = run_id(1);
    c.call_id = id;
    c.kind = bus::CallKind::call_for_bids;
    c.action = "move";
    return c;
  };
  // In step with the early reader first (a sample just after a match can be lost, docs/dds.md, interoperability 8).
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (early.samples().empty() && std::chrono::steady_clock::now() < deadline) {
    writer->write(call("sync"));
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_FALSE(early.samples().empty()) << "the early reader never matched the writer";
  for (int i = 0; i < 200; ++i) writer->write(call("old-" + std::to_string(i)));
  ASSERT_TRUE(writer->wait_for_acks(10s));

  test::Collector<bus::Call> late;
  auto late_reader = reader_bus->call_reader_for(late.handlers(), {"a1"});
  while (late.samples().empty() && std::chrono::steady_clock::now() < deadline) {
    writer->write(call("new"));
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_FALSE(late.samples().empty()) << "the late reader never matched the writer";
  std::this_thread::sleep_for(500ms);  // anything older would come with the history; give it time
  for (const auto& c : late.samples()) EXPECT_EQ(c.call_id, "new") << "a late reader got a call written before it joined";
}

INSTANTIATE_TEST_SUITE_P(Vendors, VolatileLateJoiner, ::testing::ValuesIn(vendor_pairs()), pair_name);

// A rotating writer (bounded by runs) and a long run beside many short ones: the long run's
// steps written generations ago stay for a late joiner while the run goes on, and the short
// runs beyond the bound are gone. Without the copy of a spanning run into the new generation,
// its early steps left with the generation that held them.
TEST(RotatingWriter, ALongRunKeepsItsEarlyStepsWhileShortRunsComeAndGo) {
  const int d = test::domain::id();
  auto writer_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  bus::RotatingWriter<bus::ActionStatus> w(*writer_bus, 4, [](const bus::ActionStatus& s) { return s.run_id; });
  auto status = [](const std::string& run, int step, bus::ActionState state) {
    bus::ActionStatus s;
    s.run_id = run;
    s.step_id = step;
    s.call_id = run.substr(0, 8) + "-" + std::to_string(step);
    s.state = state;
    s.agent_id = "a1";
    return s;
  };
  const std::string long_run = run_id(1000);
  int step = 0;
  for (int i = 0; i < 12; ++i) {  // 12 short runs through a writer keeping 4: several rotations
    w.write(status(long_run, step++, bus::ActionState::succeeded));  // the long run goes on
    w.write(status(run_id(i), 0, bus::ActionState::succeeded));
  }
  w.write(status(long_run, step++, bus::ActionState::running));
  ASSERT_GE(w.rotations(), 4);

  test::Collector<bus::ActionStatus> late;
  auto reader_bus = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  auto reader = reader_bus->reader<bus::ActionStatus>(late.handlers());
  std::set<int> long_steps;
  std::set<std::string> short_runs;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (static_cast<int>(long_steps.size()) < step && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
    for (const auto& s : late.samples()) {
      if (s.run_id == long_run) long_steps.insert(s.step_id);
    }
  }
  std::this_thread::sleep_for(300ms);  // the rest of the history
  for (const auto& s : late.samples()) {
    if (s.run_id != long_run) short_runs.insert(s.run_id);
  }
  EXPECT_EQ(static_cast<int>(long_steps.size()), step) << "the long run's early steps left with an old generation";
  EXPECT_LE(short_runs.size(), 4u);
  EXPECT_FALSE(short_runs.count(run_id(0))) << "the first short run is beyond the bound";
  EXPECT_TRUE(short_runs.count(run_id(11))) << "the newest short run";
}

// A reader that skips its own participant's samples (the dispatcher's status reader) gets every
// other participant's, and its participant's samples still reach every other reader, a late
// joiner included.
class SkipOwn : public ::testing::TestWithParam<Combo> {};

TEST_P(SkipOwn, AReaderGetsNoSampleOfItsOwnParticipantAndEveryOtherGetsThem) {
  const Combo combo = GetParam();
  auto own_bus = bus::make_bus(combo.writer, {combo.domain, "", 1000ms});
  test::Collector<bus::ActionStatus> own;
  auto h = own.handlers();
  h.skip_own = true;
  auto own_reader = own_bus->reader<bus::ActionStatus>(h);
  // The dispatcher's status reader is a rotating one: it must pass skip_own on to the readers it makes.
  test::Collector<bus::ActionStatus> rotating;
  auto hr = rotating.handlers();
  hr.skip_own = true;
  bus::RotatingReader<bus::ActionStatus> rotating_reader(*own_bus, 4, [](const bus::ActionStatus& s) { return s.run_id; }, hr);
  test::Collector<bus::ActionStatus> all_here;  // a reader of the same participant that does not skip
  auto all_here_reader = own_bus->reader<bus::ActionStatus>(all_here.handlers());
  auto own_writer = own_bus->writer<bus::ActionStatus>();

  auto other_bus = bus::make_bus(combo.reader, {combo.domain, "", 1000ms});
  auto other_writer = other_bus->writer<bus::ActionStatus>();
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  // (Cyclone DDS does not match a reader that ignores local writers with its own participant's.)
  while ((other_writer->matched_readers() < 2 || own_writer->matched_readers() < 1) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  for (int k = 0; k < 10; ++k) {
    own_writer->write({run_id(1), k, "own", bus::ActionState::pending, "", 0.0, 0.0, 0.0, 0.0, "", ""});
    other_writer->write({run_id(2), k, "other", bus::ActionState::running, "robot1", 0.0, 0.0, 0.0, 0.0, "", ""});
  }
  ASSERT_TRUE(own.wait_for(10, 20s)) << "the other participant's samples: " << own.samples().size() << " of 10";
  ASSERT_TRUE(all_here.wait_for(20, 20s)) << "a reader that does not skip: " << all_here.samples().size() << " of 20";
  test::Collector<bus::ActionStatus> late;
  auto late_reader = other_bus->reader<bus::ActionStatus>(late.handlers());
  ASSERT_TRUE(late.wait_for(20, 20s)) << "a late joiner elsewhere: " << late.samples().size() << " of 20";
  std::this_thread::sleep_for(300ms);  // an own sample would have come by now
  ASSERT_TRUE(rotating.wait_for(10, 20s)) << "a rotating reader: " << rotating.samples().size() << " of 10";
  for (const auto& s : own.samples()) EXPECT_EQ(s.call_id, "other") << "step " << s.step_id << " came back to its own participant";
  for (const auto& s : rotating.samples()) EXPECT_EQ(s.call_id, "other") << "step " << s.step_id << " came back to a rotating reader";
  EXPECT_EQ(own.samples().size(), 10u);
  EXPECT_EQ(rotating.samples().size(), 10u);
  EXPECT_EQ(late.count_if([](const bus::ActionStatus& s) { return s.call_id == "own"; }), 10u);
}

INSTANTIATE_TEST_SUITE_P(Vendors, SkipOwn, ::testing::ValuesIn(vendor_pairs()), pair_name);

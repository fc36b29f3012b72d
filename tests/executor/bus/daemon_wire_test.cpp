// The daemon's topics (request, reply, control, daemon, facts) carry every field intact on
// each vendor and across vendors, in one process (two participants): megabyte plan texts,
// bound-length ids, UTF-8, long sequences. And the bounds are checked before writing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "collector.hpp"
#include "domains.hpp"
#include "wire_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

using test::bound_id;
using test::kRunId;
using test::kUtf8;

const std::string kSentinelId = "sentinel";

std::vector<bus::PlanRequest> requests() {
  std::string plan;
  while (plan.size() < 1024 * 1024) plan += "0.000: (move robot1 kitchen table_a)  [2.000]\n";
  return {
      {"req-1", "daemon-a", "parex-ctl", "configs/sciroc/domain.pddl", "(define (domain sciroc))", "problem-1.pddl", "(define (problem p))",
       "plan-1.plan", plan, "bt", "compact", 0.05, 1700000000.5, true},
      {bound_id('q'), bound_id('d'), bound_id('c'), kUtf8, kUtf8, "", "", "", "", bound_id('m'), bound_id('b'), 0.0, 0.0, false},
  };
}

std::vector<bus::RequestReply> replies() {
  return {
      {"req-1", "daemon-a", true, kRunId, ""},
      {bound_id('q'), bound_id('d'), false, "", "plan.plan:4:8: error: unknown action 'ask_ordr'\n  2.001: (ask_ordr r t)\n         ^ " + kUtf8},
  };
}

std::vector<bus::RunControl> controls() {
  return {{"ctl-1", "daemon-a", kRunId, bus::ControlCommand::cancel, ""},
          {bound_id('q'), bound_id('d'), bound_id('r'), bus::ControlCommand::cancel, ""},
          {"ctl-2", "daemon-a", kRunId, bus::ControlCommand::goal, "(and (paid table_a) (paid table_d)) " + kUtf8}};
}

std::vector<bus::DaemonInfo> daemons() {
  std::vector<std::string> many;
  for (int i = 0; i < 100; ++i) many.push_back(bound_id(static_cast<char>('a' + i % 26)));
  return {{"daemon-a", "host-1", 4242, 1, {kRunId}, {}, 3, 1700000000.0},
          {bound_id('n'), bound_id('h'), 2147483647, 64, many, many, 0, 0.0}};
}

std::vector<bus::KnowledgeState> knowledge() {
  bus::KnowledgeState big{bound_id('k'), 100000, 1e6, {}, {}};
  for (int i = 0; i < 5000; ++i) big.facts.push_back("(at robot" + std::to_string(i) + " kitchen)");
  for (int i = 0; i < 1000; ++i) big.fluents.push_back({"(fuel robot" + std::to_string(i) + ")", i * 0.5 - 100});
  return {{kRunId, 0, 0.0, {}, {}}, {"run-" + kUtf8, 2, 4.001, {"(" + kUtf8 + ")"}, {{"(f)", -1e300}}}, big};
}

template <class T>
T sentinel() {
  T s;
  if constexpr (std::is_same_v<T, bus::DaemonInfo>) {
    s.name = kSentinelId;
  } else if constexpr (std::is_same_v<T, bus::KnowledgeState>) {
    s.run_id = kSentinelId;
  } else {
    s.request_id = kSentinelId;
  }
  return s;
}

template <class T>
bool is_sentinel(const T& s) {
  return s == sentinel<T>();
}

// Writes a sentinel until the reader has one (it is in sync), then the samples; each must
// arrive once, equal.
template <class T>
void round_trip_topic(bus::Bus& writer_bus, bus::Bus& reader_bus, const std::vector<T>& samples) {
  test::Collector<T> got;
  auto reader = reader_bus.reader<T>(got.handlers());
  auto writer = writer_bus.writer<T>();
  const char* topic = bus::Topic<T>::spec.name;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (got.count_if([](const T& s) { return is_sentinel(s); }) == 0) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << topic << ": the reader did not synchronise within 20 s";
    writer->write(sentinel<T>());
    std::this_thread::sleep_for(50ms);
  }
  for (const auto& s : samples) writer->write(s);
  EXPECT_TRUE(writer->wait_for_acks(20s)) << topic;
  const auto until = std::chrono::steady_clock::now() + 20s;
  auto real = [&] { return got.count_if([](const T& s) { return !is_sentinel(s); }); };
  while (real() < samples.size() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  std::vector<T> received = got.samples();
  std::erase_if(received, [](const T& s) { return is_sentinel(s); });
  EXPECT_EQ(received.size(), samples.size()) << topic;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(std::count(received.begin(), received.end(), samples[i]), 1) << topic << " sample " << i << " missing or altered";
  }
  reader.reset();
}

void round_trip(bus::Vendor writer_vendor, bus::Vendor reader_vendor, int domain) {
  auto reader_bus = bus::make_bus(reader_vendor, {domain, "", 1000ms, {}});
  auto writer_bus = bus::make_bus(writer_vendor, {domain, "", 1000ms, {}});
  round_trip_topic(*writer_bus, *reader_bus, requests());
  round_trip_topic(*writer_bus, *reader_bus, replies());
  round_trip_topic(*writer_bus, *reader_bus, controls());
  round_trip_topic(*writer_bus, *reader_bus, daemons());
  round_trip_topic(*writer_bus, *reader_bus, knowledge());
}

}  // namespace

TEST(DaemonWire, FastDdsCarriesEveryFieldOfTheDaemonTopics) {
  round_trip(bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::id());
}
TEST(DaemonWire, CycloneDdsCarriesEveryFieldOfTheDaemonTopics) {
  round_trip(bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::id(1));
}
TEST(DaemonWire, FastDdsToCycloneDdsCarriesEveryFieldOfTheDaemonTopics) {
  round_trip(bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::id(2));
}
TEST(DaemonWire, CycloneDdsToFastDdsCarriesEveryFieldOfTheDaemonTopics) {
  round_trip(bus::Vendor::cyclonedds, bus::Vendor::fastdds, test::domain::id(3));
}

TEST(DaemonWire, OversizeTextsAndIdsAreRefusedBeforeWriting) {
  bus::PlanRequest r;
  r.plan = std::string(bus::kTextMax + 1, 'x');
  EXPECT_THROW(bus::validate(r), bus::BusError);
  r.plan = std::string(bus::kTextMax, 'x');
  EXPECT_NO_THROW(bus::validate(r));
  r.request_id = bound_id('q') + "q";
  EXPECT_THROW(bus::validate(r), bus::BusError);
  bus::DaemonInfo d;
  d.running = {bound_id('r') + "r"};
  EXPECT_THROW(bus::validate(d), bus::BusError);
  bus::KnowledgeState k;
  k.run_id = bound_id('k') + "k";
  EXPECT_THROW(bus::validate(k), bus::BusError);
}

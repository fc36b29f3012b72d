// Cross-vendor, separate processes: a writer process of one vendor (bus_probe) and this
// process reading with the other, for all five topics. The probe is killed by the test.
#include <gtest/gtest.h>

#include "child_process.hpp"
#include "domains.hpp"
#include "expect_samples.hpp"

using namespace parex;
using namespace std::chrono_literals;

namespace {

struct Combo {
  bus::Vendor writer;
  bus::Vendor reader;
  int domain;
};

class CrossProcess : public ::testing::TestWithParam<Combo> {};

}  // namespace

TEST_P(CrossProcess, EveryTopicArrivesIntactFromAWriterProcess) {
  const Combo combo = GetParam();
  auto reader_bus = bus::make_bus(combo.reader, {combo.domain, "", 1000ms});
  test::AllTopicsCollector c(*reader_bus);
  test::ChildProcess writer(PAREX_BUS_PROBE,
                               {"write-all", bus::to_string(combo.writer), std::to_string(combo.domain)});
  ASSERT_TRUE(writer.wait_for_line("matched", 60s)) << "the writer process did not match our readers";
  ASSERT_TRUE(c.wait_matched(20s)) << "our readers did not match the writer process";
  ASSERT_TRUE(test::wait_for_sentinels(c, 20s)) << "our readers did not synchronise with the writer process";
  writer.write_line("go");
  ASSERT_TRUE(writer.wait_for_line("written", 30s)) << "the writer process did not get its samples acknowledged";
  test::wait_and_expect_all_topics(c, 15s);
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, CrossProcess,
    ::testing::Values(Combo{bus::Vendor::fastdds, bus::Vendor::cyclonedds, test::domain::id(0)},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::fastdds, test::domain::id(1)},
                      Combo{bus::Vendor::fastdds, bus::Vendor::fastdds, test::domain::id(2)},
                      Combo{bus::Vendor::cyclonedds, bus::Vendor::cyclonedds, test::domain::id(3)}),
    [](const auto& info) {
      return std::string(bus::to_string(info.param.writer)) + "_to_" + bus::to_string(info.param.reader);
    });

// The bus refuses what the wire cannot carry, with a message naming the field, before writing.
#include <gtest/gtest.h>

#include "domains.hpp"
#include "parex/bus/bus.hpp"

using namespace parex;
using namespace std::chrono_literals;

TEST(BusValidation, UnknownVendorNamesTheAcceptedOnes) {
  try {
    bus::parse_vendor("opendds");
    FAIL() << "accepted an unknown vendor";
  } catch (const bus::BusError& e) {
    EXPECT_NE(std::string(e.what()).find("fastdds or cyclonedds"), std::string::npos);
  }
}

TEST(BusValidation, DomainIdOutOfRangeIsRefused) {
  EXPECT_THROW(bus::make_bus(bus::Vendor::cyclonedds, {233, "", 1000ms}), bus::BusError);
  EXPECT_THROW(bus::make_bus(bus::Vendor::fastdds, {-1, "", 1000ms}), bus::BusError);
}

TEST(BusValidation, OversizeKeyIsRefusedOnBothVendors) {
  for (auto vendor : {bus::Vendor::fastdds, bus::Vendor::cyclonedds}) {
    auto b = bus::make_bus(vendor, {test::domain::id(), "", 1000ms, {}});
    auto w = b->writer<bus::ActionStatus>();
    bus::ActionStatus s;
    s.run_id = std::string(300, 'k');  // over 255 would crash Fast DDS readers (docs/dds.md, interoperability 6)
    try {
      w->write(s);
      FAIL() << "wrote an oversize key on " << bus::to_string(vendor);
    } catch (const bus::BusError& e) {
      EXPECT_NE(std::string(e.what()).find("status.run_id"), std::string::npos) << e.what();
    }
  }
}

TEST(BusValidation, ActionStatesOnlyMoveForward) {
  using S = bus::ActionState;
  EXPECT_TRUE(bus::is_forward(S::pending, S::running));
  EXPECT_TRUE(bus::is_forward(S::running, S::succeeded));
  EXPECT_FALSE(bus::is_forward(S::running, S::assigned));
  EXPECT_FALSE(bus::is_forward(S::succeeded, S::failed));
  EXPECT_FALSE(bus::is_forward(S::cancelled, S::running));
}

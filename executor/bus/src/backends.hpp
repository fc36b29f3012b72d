// Private: the factories of the two backends, each compiled in its own folder.
#pragma once

#include <memory>

#include "parex/bus/bus.hpp"

namespace parex::bus {

std::unique_ptr<Bus> make_fastdds_bus(const BusOptions& options);
std::unique_ptr<Bus> make_cyclonedds_bus(const BusOptions& options);

}  // namespace parex::bus

// parex-bench dispatch: call for bids published -> RUNNING seen by the executor, through the
// real dispatcher and a real parex-agent process, per vendor pair.
#pragma once

#include <string>

#include "parex/bus/bus.hpp"

namespace parex::bench {

struct DispatchLatency {
  double p50_ms = 0;
  double p99_ms = 0;
  int samples = 0;
};

DispatchLatency measure_dispatch(bus::Vendor executor, bus::Vendor agent, int domain, int samples, const std::string& bin_dir);

}  // namespace parex::bench

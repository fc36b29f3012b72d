// parex-bench daemon: a plan request's way from Client::submit() to the run's first call for
// bids on the wire, through a serving executor, per vendor pair.
#pragma once

#include <string>

#include "parex/bus/bus.hpp"

namespace parex::bench {

struct DaemonLatency {
  double dispatch_p50 = 0, dispatch_p99 = 0;  // submit() called -> first call for bids seen, ms
  double accept_p50 = 0;                      // submit() called -> it returned (the reply), ms
  double inside_p50 = 0;                      // the daemon's own: request received -> first dispatch, ms
  int samples = 0;
  // The same small request submitted just after a large one (`behind_steps` steps) reached the
  // daemon: submit() -> reply, and the large one's own submit() -> reply (its check), ms.
  int behind_steps = 0;
  double behind_accept_p50 = -1, large_accept_p50 = -1;
};

DaemonLatency measure_daemon(bus::Vendor client_vendor, bus::Vendor daemon_vendor, int domain, int samples, const std::string& plan_dir,
                             int robots, int behind_steps);

}  // namespace parex::bench

// parex-bench fleet --floor: what a lattice costs on this host with nothing of parex's dispatch in
// the way. A driver written apart from the executor (no planning graph, no behaviour tree, no
// bidding) releases step (k, j) when (k-1, j) and (k-1, j+1 mod width) have reported done, with
// one START to agent j's channel; N echo processes ("floor agents") wait the step's fixed
// duration and report SUCCEEDED. One message each way per step is the least any dispatcher
// needs, so the floor's makespan over the critical path is the limit this host, vendor and
// fleet size allow, and parex's rows are read against it.
#pragma once

#include <string>
#include <vector>

#include "parex/bus/bus.hpp"

namespace parex::bench {

struct FloorResult {
  bool ok = false;
  std::string failure;
  double makespan = 0.0;  // plan seconds, first START written -> last SUCCEEDED seen
  double hop_p50_ms = 0.0, hop_p99_ms = 0.0;  // START written -> SUCCEEDED seen, minus the step's duration
  double discovery_s = 0.0;
};

// Runs a width x depth lattice of one-plan-second steps at `time_scale` wall seconds per plan
// second, with `width` floor agents started from `self_exe` (parex-bench), `per_process` of them
// in one process (one DDS participant), as parex-bench fleet --agents-per-process runs parex's.
FloorResult run_floor(bus::Vendor vendor, int width, int depth, double time_scale, int domain_id, int lease_ms,
                      const std::string& self_exe, int per_process = 1);

// Floor agents (parex-bench fleet-floor-agent): answer their channels' STARTs until SIGTERM.
int run_floor_agent(bus::Vendor vendor, int domain_id, int lease_ms, const std::vector<std::string>& ids, double time_scale);

}  // namespace parex::bench

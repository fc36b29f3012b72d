// parex-bench soak: days of missions in minutes. A daemon (parex-executor --serve) and agents
// as processes, N runs of one short generated plan submitted one after another through the
// client library in this process (no process start per run); every K runs the resident memory
// of the daemon, of each agent and of this client, and the runs per second since the last row.
#pragma once

#include <string>
#include <vector>

namespace parex::bench {

struct SoakOptions {
  int runs = 10000;
  std::vector<std::string> vendors{"fastdds", "cyclonedds"};
  int agents = 4;         // agent processes, each able to do every step
  int width = 3, depth = 5;  // the plan: a lattice of width x depth one-second steps
  double time_scale = 0.001;  // wall seconds per plan second
  int every = 1000;       // a row every this many runs
  int keep_runs = 0;      // --keep-runs of the daemon, the agents and the client; 0: their default
  int domain_id = 94;  // below 101 (ephemeral ports) and clear of the test suite's domains
  std::string out_dir = ".";
  std::string bin_dir;    // where parex-executor and parex-agent are
  std::string daemon_log; // the daemon's log lines (one per run: first dispatch, makespan) go here
  std::string trace_dir;  // the daemon writes each run's trace here (--trace-dir)
};

// Prints the table, writes soak.csv and soak.svg (RSS against runs) into out_dir; 0, or 1 when
// a run did not succeed.
int run_soak(const SoakOptions& options);

}  // namespace parex::bench

// parex-bench policy: the dispatch policy alone over simulated fleets in virtual time
// (FleetSimulator): generated lattices, N agents, the makespan over the plan's critical path and
// over the fleet's work bound, the messages per step, and the executor's CPU per step for the
// decisions alone (no DDS). Beside `parex-bench fleet`, it tells the policy's share of an
// overhead from the wire's.
#pragma once

#include <string>
#include <vector>

namespace parex::bench {

struct PolicyOptions {
  std::vector<int> agents{100, 1000};
  std::vector<int> widths{};  // lattice columns per row; empty: as many as agents
  int steps = 10000;
  std::vector<std::string> kinds{"interchangeable", "robot-bound"};
  double latency = 0.0;  // plan seconds per message, either way
  bool bid_ahead = true;
  bool batch_award = true;
  int max_bidders = 8;
  std::string out_dir = "bench-results";
};

int run_policy(const PolicyOptions& options);

}  // namespace parex::bench

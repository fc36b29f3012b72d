// parex-bench fleet: dispatch at fleet scale. Generated lattices (interchangeable or robot-bound
// steps), N agent processes with fixed durations, the executor in this process; per row the
// makespan over the plan's critical path (known before the run), the dispatch overhead of each
// step (START to the agent's done report, minus the agent's own working time), the executor's
// CPU per step, the memory of the executor and of the agents, and discovery time.
#pragma once

#include <string>
#include <vector>

namespace parex::bench {

struct FleetOptions {
  std::vector<int> agents{10, 20};
  std::vector<int> steps{1000};
  std::vector<std::string> kinds{"interchangeable", "robot-bound"};
  std::vector<std::string> vendors{"fastdds", "cyclonedds"};
  std::vector<double> time_scales{0.1};
  int domain_id = 96;  // below 101 (ephemeral ports) and clear of the test suite's domains; the fleet profile also uses 97's ports
  int lease_ms = 1000;  // liveliness lease of the executor and the agents
  int width = 0;  // lattice columns (0: as many as agents); the floor drives one echo agent per column
  int agents_per_process = 1;  // >1: parex-agent --id repeated, agents sharing a participant
  std::string out_dir = ".";
  std::string bin_dir;  // where parex-agent is
  bool bid_ahead = true;
  bool direct_calls = true;  // calls to one agent on its channel (DispatchOptions::direct_calls)
  int max_bidders = 8;       // DispatchOptions::max_bidders (0: every capable agent)
  int ask_all_up_to = 8;     // DispatchOptions::ask_all_up_to
  bool batch_award = true;   // DispatchOptions::batch_award
  bool batch_calls = true;   // DispatchOptions::batch_calls
  std::string trace_dir;     // a trace per row there (VENDOR-KIND-AGENTS-STEPS.jsonl), when set
  bool floor = false;        // also a "floor" row per lattice: the host's limit (floor.hpp)
  std::string self_exe;      // parex-bench, for the floor agents
};

// Prints the table, writes fleet.csv and fleet.svg into out_dir; 0, or 1 when a run failed.
int run_fleet(const FleetOptions& options);

}  // namespace parex::bench

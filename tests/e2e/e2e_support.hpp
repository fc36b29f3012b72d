// Shared by the multi-process tests: where the programs and fixtures are, starting the SciRoc
// fleet as agent processes, and a bounded wait for an event in a run's trace.
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "parex/bt/trace.hpp"

namespace parex::test {

inline const std::string kBin = PAREX_BIN_DIR;
inline const std::filesystem::path kSciRoc = std::filesystem::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";
inline const std::filesystem::path kBidding = std::filesystem::path(PAREX_SOURCE_DIR) / "tests" / "data" / "bidding";

inline std::unique_ptr<ChildProcess> agent(const std::vector<std::string>& args) {
  return std::make_unique<ChildProcess>(kBin + "/parex-agent", args);
}

// robot1-3 and the diners of configs/sciroc/fleet.yaml, one process each.
inline std::vector<std::unique_ptr<ChildProcess>> sciroc_agents(const std::string& vendor, int domain, double scale,
                                                                std::vector<std::string> extra = {}) {
  std::vector<std::unique_ptr<ChildProcess>> out;
  for (const char* id : {"robot1", "robot2", "robot3", "diners"}) {
    std::vector<std::string> args{"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--dds", vendor,
                                  "--domain-id", std::to_string(domain), "--time-scale", std::to_string(scale)};
    args.insert(args.end(), extra.begin(), extra.end());
    out.push_back(agent(args));
  }
  return out;
}

// Waits, bounded, until the trace (flushed per event) shows `event`.
inline bool wait_for_trace_event(const std::filesystem::path& trace, const std::string& event, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!std::filesystem::exists(trace)) continue;
    for (const auto& r : bt::read_trace(trace.string())) {
      if (r.event == event) return true;
    }
  }
  return false;
}

}  // namespace parex::test

// Shared by the multi-process tests: where the programs and fixtures are, starting the SciRoc
// fleet as agent processes, a bounded wait for an event in a run's trace, and its re-validation.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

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

// A free TCP port on 127.0.0.1 (bound and released here); with `and_next`, port + 1 is free too
// (Groot2 takes two). 0 when none was found.
// A SciRoc run's trace replayed against the plan's conditions at its actual times
// (`parex-plan check-trace`, bounded): success, or the checker's output.
inline ::testing::AssertionResult sciroc_trace_revalidates(const std::filesystem::path& trace, int robots = 3) {
  ChildProcess check(kBin + "/parex-plan", {"check-trace", (kSciRoc / "domain.pddl").string(),
                                            (kSciRoc / ("problem-" + std::to_string(robots) + ".pddl")).string(), trace.string()});
  const std::string out = check.read_all(std::chrono::seconds(30));
  if (check.wait_exit(std::chrono::seconds(10)).value_or(-1) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << out;
}

inline int free_tcp_port(bool and_next = false) {
  auto bind_port = [](int port) {  // the port bound (0: any), or -1
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    socklen_t len = sizeof a;
    const bool ok = ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0;
    ::close(s);
    return ok ? ntohs(a.sin_port) : -1;
  };
  for (int attempt = 0; attempt < 50; ++attempt) {
    const int port = bind_port(0);
    if (port <= 0 || port >= 65535) continue;
    if (!and_next || bind_port(port + 1) > 0) return port;
  }
  return 0;
}

}  // namespace parex::test

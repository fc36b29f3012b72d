// Waiting, bounded, until a run's trace (flushed per event) shows an event.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "parex/bt/trace.hpp"

namespace parex::test {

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

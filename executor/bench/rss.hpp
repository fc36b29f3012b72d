// Resident memory of a process, for the benchmarks that report it (fleet, soak).
#pragma once

#include <sys/types.h>

#include <fstream>
#include <string>

namespace parex::bench {

// VmRSS of `pid` (0: this process) in MB; 0 when it cannot be read.
inline double rss_mb(pid_t pid) {
  std::ifstream in("/proc/" + (pid == 0 ? std::string("self") : std::to_string(pid)) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

}  // namespace parex::bench

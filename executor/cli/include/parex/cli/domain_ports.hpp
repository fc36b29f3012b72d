// A DDS domain id whose ports lie among this host's ephemeral ports (Linux hands those to any
// socket bound to port 0): said once at start, since two domains can then discover each other.
#pragma once

#include <fmt/core.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace parex::cli {

// Cyclone DDS binds the socket it sends from to an ephemeral port, and reads it. When the kernel
// picks a port that a participant of another domain announces to (RTPS: 7400 + 250 D and the 249
// after it), that participant's announcements reach it, and Fast DDS and Cyclone DDS then
// discover each other across the two domains (measured; DDSI tells domains apart by port only).

// The warning for `domain_id` given the host's ephemeral range [low, high]; empty when clear.
inline std::string ephemeral_ports_warning(int domain_id, int low, int high) {
  const int first = 7400 + 250 * domain_id, last = first + 249;
  if (last < low || first > high) return {};
  return fmt::format(
      "DDS domain {} uses ports {}-{}, among this host's ephemeral ports ({}-{}): a socket the kernel binds there can join this "
      "domain to another one; ids up to {} avoid it",
      domain_id, first, last, low, high, (low - 7650) / 250);
}

inline void warn_if_ephemeral_ports(const char* program, int domain_id) {
  int low = 32768, high = 60999;  // Linux's default, if /proc does not say
  std::ifstream range("/proc/sys/net/ipv4/ip_local_port_range");
  range >> low >> high;
  if (const auto w = ephemeral_ports_warning(domain_id, low, high); !w.empty()) fmt::print(stderr, "{}: warning: {}\n", program, w);
}

}  // namespace parex::cli

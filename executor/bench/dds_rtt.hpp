// parex-bench dds-rtt: ping-pong of a status sample between two processes, per vendor pair.
#pragma once

#include <memory>
#include <string>

#include "parex/bus/bus.hpp"

namespace parex::bench {

struct RttOptions {
  int domain_id = 82;
  int round_trips = 1000;
  int warmup = 100;
  std::string self_exe;  // this program, started again as the echo process
  std::string security;  // DDS Security credentials DIR/NAME for both sides (parex-keys; role executor); empty: plain
};

struct RttResult {
  bus::Vendor ping;
  bus::Vendor echo;
  double median_us = 0;
  double p99_us = 0;
  int samples = 0;
};

// One pair, kept up: this process pings with `ping`, a child process echoes with `echo`. Made
// once both sides answer (bounded: 30 s); each round_trip_us() is one timed ping-pong.
class Pinger {
 public:
  Pinger(bus::Vendor ping, bus::Vendor echo, const RttOptions& options);
  ~Pinger();
  Pinger(const Pinger&) = delete;
  Pinger& operator=(const Pinger&) = delete;
  double round_trip_us();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Runs one pair: options.warmup untimed round trips, then options.round_trips timed.
RttResult measure_rtt(bus::Vendor ping, bus::Vendor echo, const RttOptions& options);

// The child's side: echoes every ping until stdin closes. Returns an exit code.
int run_echo(bus::Vendor vendor, int domain_id, const std::string& security = "");

}  // namespace parex::bench

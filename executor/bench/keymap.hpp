// parex-bench keymap: what a writer of per-run keyed samples costs a process over many runs, with
// nothing else of parex in it. One participant writes `steps` parex/status samples (two states
// each) per run through a RotatingWriter that keeps `keep` runs, as the daemon and the agents do,
// and prints its RSS. On Cyclone DDS 0.10.2 (Debian 12) each key ever written stays in the
// domain's key map once the writer generation that held it is deleted (eclipse-cyclonedds#1487,
// fixed upstream after 0.10.2); `--renew-every K` calls Bus::renew() every K runs: the
// participant, and with it the domain, is deleted and made again, which frees them, and the
// writer keeps its runs.
#pragma once

#include "parex/bus/bus.hpp"

namespace parex::bench {

struct KeymapOptions {
  bus::Vendor vendor = bus::Vendor::cyclonedds;
  int runs = 5000;
  int steps = 15;
  int keep = 100;
  int renew_every = 0;  // 0: never
  int print_every = 1000;
  int domain_id = 92;  // below 101 (ephemeral ports) and clear of the test suite's domains (tests/support/domains.hpp)
};

int run_keymap(const KeymapOptions& options);

}  // namespace parex::bench

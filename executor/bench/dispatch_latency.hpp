// parex-bench dispatch: start() -> RUNNING seen by the executor, through the real dispatcher
// and a real parex-agent process, per vendor pair: auctioned at start (call for bids, bids,
// assignment, RUNNING), and won ahead (the step prepared and reserved first; start() is then
// one message and RUNNING the answer: one round trip). With a Pinger, a raw status
// ping-pong is timed just before every dispatch, each after 1 ms of quiet: the reference sees
// the same moments of this host, and the same idle processes.
#pragma once

#include <string>

#include "dds_rtt.hpp"
#include "parex/bus/bus.hpp"

namespace parex::bench {

struct DispatchLatency {
  double p50_ms = 0;  // auctioned when started
  double p99_ms = 0;
  double ahead_p50_ms = 0;  // won ahead of its start
  double ahead_p99_ms = 0;
  int samples = 0;
  double rtt_p50_ms = 0;  // the pinger's round trips, interleaved with the dispatches (0 without one)
  double rtt_p99_ms = 0;
};

// `action_seconds`: how long each dispatched action lasts. At 0 its end (SUCCEEDED, the
// agent's announcements) runs on the CPUs beside the start being timed, which no robot's
// action does.
// `security`: a fleet's credentials folder (parex-keys init), empty for a plain domain; the
// executor side uses DIR/bench-executor and the agent DIR/bench-agent (see ensure_credentials).
// `performer`: how the agent runs the action: sim (parex-agent's simulator), exec (parex-agent
// --exec, `sleep` as a program of its own per step: a fork/exec in each start) or python (an
// agent of the Python module, python3 -m parex, whose performer is a Python object: the GIL and
// a Python call in each start and poll).
DispatchLatency measure_dispatch(bus::Vendor executor, bus::Vendor agent, int domain, int samples, const std::string& bin_dir,
                                 const std::string& security = {}, Pinger* rtt = nullptr, double action_seconds = 0.0,
                                 const std::string& performer = "sim");

// Makes DIR/bench-executor (role executor) and DIR/bench-agent (role agent) with parex-keys
// when they are missing; throws when DIR is not a fleet's folder.
void ensure_credentials(const std::string& dir, const std::string& bin_dir);

}  // namespace parex::bench

// The executor as a daemon (parex-executor --serve): announces itself on parex/daemon, takes
// plan requests from parex/request, checks them as `parex-plan check` does, answers on
// parex/reply, and runs accepted plans as plan runs — queued, one at a time unless requests
// allow running beside others (up to max_runs). Cancels come on parex/control. Feedback is
// parex/plan, parex/status and parex/facts. DDS callbacks only enqueue; the queue and the
// slots are owned by the thread in serve(); each running plan has a thread of its own; request
// checks (parse, ground, replay: seconds for a plan of 10,000 steps) run on checker threads,
// so a large request never delays the answers to the small ones behind it. Runs queue in the
// order their requests were accepted.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "parex/bus/bus.hpp"
#include "parex/dispatch/dds_dispatcher.hpp"
#include "parex/dispatch/replanning.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"

namespace parex::daemon {

struct DaemonOptions {
  std::string name;                     // what clients address; unique per partition
  int max_runs = 1;                     // runs at once, when their requests allow it
  std::size_t max_text = bus::kTextMax; // bytes of each of domain, problem and plan
  int check_threads = 2;                // requests checked at once, off the serving thread
  // A request without a plan is planned by the embedded planner on a checker thread, for at
  // most this long (a SIGTERM waits for the plans under way).
  std::chrono::milliseconds plan_timeout{std::chrono::seconds(60)};
  double time_scale = 1.0;              // for requests that give none
  std::string trace_dir;                // each run's trace as DIR/RUN_ID.jsonl; empty: none
  int wait_agents = 0;                  // before each run, wait until this many agents answer
  std::chrono::milliseconds agent_timeout{10000};
  dispatch::DispatchOptions dispatch;   // bid timeout, retries, agent-loss policy (run_id unused)
  double overrun = 0.0;
  // A run whose step fails is planned again from the state it left (each replan a new run id,
  // named on parex/plan by the run it continues); disabled when its planner is empty.
  dispatch::ReplanPolicy replan;
  // Monitors (Groot2): a run (or a replan's run) starts in slot `slot` with this plan's graph,
  // and its steps' records after each event. Called on the run's thread.
  std::function<void(int slot, const graph::PlanGraph&, double time_scale)> on_run_start;
  std::function<void(int slot, const std::vector<bt::StepRecord>&, double now)> on_steps;
  // Before serving: how long to listen for a daemon of the same name. One that is still
  // announced but dead (killed on this host, or its liveliness lost) is waited for, up to
  // namesake_wait; one still alive after that makes serve() refuse.
  std::chrono::milliseconds name_check{1500};
  std::chrono::milliseconds namesake_wait{10000};
  // Once this many runs have ended since the last time, and no run is queued, running or being
  // checked, the daemon renews its bus (Bus::renew: Cyclone DDS 0.10.2 frees the keys a process
  // wrote only with its participant). Clients waiting on it see it gone for a moment; the runs
  // it keeps are written again. Needs a renewable bus; 0: never.
  int renew_every = 1000;
};

// The daemon cannot serve (its name is taken in this partition).
class DaemonError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A request as the daemon checked it: the loaded plan and its graph, or the error.
struct CheckedRequest {
  std::string error;  // empty when acceptable; otherwise what a user acts on (file:line:col)
  std::unique_ptr<pddl::LoadedPlan> loaded;
  std::unique_ptr<graph::PlanGraph> graph;  // refers to *loaded
  std::string planned;  // set when the request had no plan and the daemon made one: what it made
};

// Checks a request as the daemon does before accepting it: sizes, mode and builder, then the
// texts parsed, grounded and replayed as `parex-plan check` does. A request without a plan is
// planned first by the embedded planner (within `plan_timeout`).
CheckedRequest check_request(const bus::PlanRequest& request, std::size_t max_text,
                             std::chrono::milliseconds plan_timeout = std::chrono::seconds(60));

// What the daemon reports when a run ends.
struct RunReport {
  std::string run_id;             // the first run of the request
  std::vector<std::string> replans;  // the runs that continued it after a failure, in order
  std::string request_id;
  bus::PlanState state = bus::PlanState::failed;
  std::string message;
  double makespan = 0.0;          // plan seconds
  double ratio = 0.0;             // makespan over the critical-path bound (succeeded runs)
  double first_dispatch_ms = -1;  // request received -> first step handed to the dispatcher
};

// What the daemon holds for its ended runs (tests assert these stay at the bus's keep_runs).
struct DaemonMemory {
  std::size_t replies = 0;        // remembered replies (repeats get the same answer)
  std::size_t ended = 0;          // remembered final states (cancel of an ended run)
  std::size_t plan_runs = 0;      // runs on parex/plan
  std::size_t fact_runs = 0;      // runs on parex/facts
  std::size_t reply_requests = 0; // requests on parex/reply
  int renewals = 0;               // times the bus was renewed (Bus::renew)
};

class Daemon {
 public:
  Daemon(bus::Bus& bus, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Serves until stop(); then cancels running steps, answers queued requests as cancelled,
  // and returns once every run has ended. Throws DaemonError, before serving, when a daemon of
  // the same name answers within name_check and is still alive after namesake_wait.
  void serve();
  void stop();  // thread-safe
  // On serve()'s thread (on_run_end, on_log) or after serve() returned.
  DaemonMemory memory() const;

  // One line per event worth a log (accepted, rejected, run ended): called on serve()'s thread.
  std::function<void(const std::string&)> on_log;
  // Called on serve()'s thread when a run has ended.
  std::function<void(const RunReport&)> on_run_end;
  // Set before serve(): called once the daemon listens.
  std::function<void()> on_ready;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parex::daemon

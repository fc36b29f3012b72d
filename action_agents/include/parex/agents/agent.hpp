// The agent library: one process per robot (or environment role). It announces what it can
// do on parex/agent (with a liveliness lease), bids for the calls it matches (cost = time left
// on its current work + the expected duration), runs what it is assigned through a Performer,
// and reports on parex/status. A step is run at most once per plan run, whatever the wire
// duplicates, delays or replays.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "parex/bus/bus.hpp"
#include "parex/bus/recent.hpp"

namespace parex::agents {

struct Outcome {
  bool succeeded = true;
  std::string message;
  // Plan seconds the work took, when the performer knows it better than the agent's clock
  // (a simulated robot: its modelled time, so that the agent's own wake-up delay counts as
  // overhead, not as work). Otherwise the agent measures start() to this outcome.
  std::optional<double> work_time;
};

// What a user writes per action: start the work, say how it goes, stop it on request.
// All calls come from the agent's one thread, in this order: estimate() when a call for bids or
// an assignment comes (the performer is made for that step), start() once the step may begin,
// then poll() until it returns an Outcome, or cancel() and then stopped() until it is true. The
// agent starts a step at most once per run, whatever the wire repeats; cancel() comes only after
// start(). An exception thrown by start() or poll() fails the step with its text.
class Performer {
 public:
  virtual ~Performer() = default;
  // Expected duration of this call in plan seconds: the agent bids it plus the work ahead of it.
  virtual double estimate(const bus::Call& call) const { return call.expected_duration; }
  virtual void start(const bus::Call& call) = 0;
  // nullopt while running; `progress` in [0, 1].
  virtual std::optional<Outcome> poll(double& progress) = 0;
  virtual void cancel() = 0;
  // After cancel(): whether the work has stopped (a process group gone, say). The agent reports
  // the step CANCELLED only then, and asks again at its poll period meanwhile.
  virtual bool stopped() { return true; }
  // What the step is doing, for its RUNNING reports (shown by parex-spy and parex-ctl); empty: nothing.
  virtual std::string message() const { return {}; }
  // When poll() may next have news (the agent sleeps until then, or until a call arrives);
  // nullopt: poll at the agent's poll period.
  virtual std::optional<std::chrono::steady_clock::time_point> next_change() const { return std::nullopt; }
};

using PerformerFactory = std::function<std::unique_ptr<Performer>(const bus::Call&)>;

struct AgentOptions {
  std::string id;
  std::vector<bus::Capability> capabilities;
  double time_scale = 1.0;  // wall seconds per plan second
  int concurrency = 1;
  int crash_after = 0;      // abort the process during its N-th action (tests); 0 = never
  std::chrono::milliseconds poll_period{10};
  std::chrono::milliseconds progress_period{500};  // RUNNING samples with progress, while working (a new message: sooner)
  std::chrono::milliseconds idle_wake{200};        // the longest sleep with nothing due (a stop is looked at)
  // Busy and idle (parex/agent) are announced at most this often: a change within the period
  // goes out at its end, as the agent then is. A fleet of a hundred agents announcing each step's
  // start and end cost the executor a sample per agent at every turn of a layer (README). 0: at
  // every change.
  std::chrono::milliseconds announce_every{250};
  // A reservation (a step won ahead of its start) not renewed by the executor for this long is
  // given back (reported CANCELLED): an executor that died must not leave work held forever.
  std::chrono::milliseconds hold_timeout{30000};
  // With nothing to do, once it worked in this many runs since the last time, the agent renews
  // its bus (Bus::renew: Cyclone DDS 0.10.2 frees the keys a process wrote only with its
  // participant). The executor sees it lost and back within a moment. Only for a bus that
  // serves this agent alone, and is renewable; 0: never.
  int renew_every = 0;
};

// What an agent holds for the runs it worked in (tests assert these stay at keep_runs).
struct AgentMemory {
  std::size_t runs = 0;        // runs remembered
  std::size_t accepted = 0;    // steps accepted in them (never run twice)
  std::size_t finished = 0;    // their outcomes (a repeated assignment gets the same report)
  std::size_t status_runs = 0; // runs on its parex/status writer
  int renewals = 0;            // times its bus was renewed
};

class Agent {
 public:
  Agent(bus::Bus& bus, AgentOptions options, PerformerFactory factory);
  ~Agent();
  // Runs until stop() (from a signal handler thread or another thread).
  void run();
  void stop();
  int completed() const { return completed_; }
  const std::string& id() const { return options_.id; }
  AgentMemory memory() const;  // after run() returned

 private:
  struct Work {
    bus::Call call;
    std::unique_ptr<Performer> performer;
    std::chrono::steady_clock::time_point started;
    double estimate = 0.0;
    bool running = false;
    bool held = false;  // reserved: not to be started before the executor's start call
    bool cancelling = false;  // cancelled while running: reported CANCELLED once the performer stopped
    std::optional<std::string> failure;  // start() threw: the step fails with this
    std::chrono::steady_clock::time_point held_until;
    std::chrono::steady_clock::time_point last_report;
    std::string last_message;  // in the last RUNNING report
  };

  void on_call(const bus::Call& c);
  void bid(const bus::Call& c);
  // A step of ours that was running when the executor cancelled it (kept in accepted_: never
  // run twice), asked of us again.
  bool started_and_cancelled(const bus::Call& c) const;
  void accept(const bus::Call& c);  // assign, reserve, or start of a step not reserved here
  void release(const bus::Call& c);  // start: a reserved step may begin
  void begin(Work& w);
  void start_queued();  // starts queued work while there is capacity
  void poll_work();
  // Busy or idle, and on what, now or (announce_every) at the end of the period.
  void announce();
  void announce_now();
  std::chrono::steady_clock::time_point announced_{};  // the last announcement
  bool announce_due_ = false;                          // a change not announced yet
  void report(const Work& w, bus::ActionState state, double progress, const std::string& message = "", double work_time = 0.0);
  bool can(const bus::Call& c) const;
  double backlog() const;  // plan seconds of work still ahead of a new assignment (held work aside)

  bus::Bus& bus_;
  AgentOptions options_;
  PerformerFactory factory_;
  std::unique_ptr<bus::Writer<bus::AgentInfo>> info_;
  std::unique_ptr<bus::Writer<bus::Bid>> bids_;
  std::unique_ptr<bus::Writer<bus::BidBatch>> bid_batches_;
  // Bids on the calls that came in batches, written together once those calls are handled
  // (flush_bids): one BidBatch per run.
  std::vector<bus::Bid> batched_bids_;
  void flush_bids();
  std::unique_ptr<bus::RotatingWriter<bus::ActionStatus>> status_;
  std::mutex mutex_;
  std::condition_variable cv_;
  struct Incoming {
    bus::Call call;
    bool batched = false;  // came in a CallBatch: its bid goes in a BidBatch
  };
  std::deque<Incoming> inbox_;
  bool answering_batch_ = false;  // on_call is handling a batched call
  bool stop_ = false;
  // After what its callback touches: members go in reverse order, the reader first (also when
  // the constructor throws after making it).
  std::unique_ptr<bus::Reader<bus::Call>> calls_;  // the fleet's, and our channel's (batched or not)

  std::deque<Work> work_;  // running first, then queued
  std::set<std::pair<std::string, int>> accepted_;  // (run, step): never twice
  std::map<std::pair<std::string, int>, Outcome> finished_;  // what became of them
  std::deque<std::string> runs_;  // the runs of accepted_ and finished_, oldest first (keep_runs)
  void remember_run(const std::string& run_id);
  void renew_when_idle();
  int runs_since_renewal_ = 0;
  int started_ = 0;
  int completed_ = 0;
};

// A simulated robot: takes the drawn duration (N(3/4 t, 1/8 t) or t), scaled to wall time;
// fails with probability `fail_prob`, and always on the steps `fail_on` matches.
struct SimulatedWork {
  std::string durations = "paper";  // paper | fixed
  std::uint64_t seed = 1;
  double fail_prob = 0.0;
  std::vector<bus::Capability> fail_on;  // steps that always fail ('move r depot home'): a broken road, a locked door
  double time_scale = 1.0;
  // Optional: the expected duration of a call (a map's move time); the call's own otherwise.
  std::function<std::optional<double>(const bus::Call&)> estimate;
};
PerformerFactory simulated_performers(SimulatedWork work);

}  // namespace parex::agents

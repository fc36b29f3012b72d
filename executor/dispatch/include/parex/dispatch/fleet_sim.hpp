// A fleet in virtual time for the dispatch policy: the runtime's Dispatcher and EventLoop, the
// decisions the DDS dispatcher makes (policy.hpp: whom to ask, what to award, one step at a time
// or a batch together, reservations won ahead), and simulated agents that bid as parex-agent
// does (what they were given and have not finished, then the step's planned duration), hold
// reservations, run a step per slot and report. Every message takes `latency` plan seconds.
// What only the wire has (re-sends, acknowledgements, silences, losses, channels) is not
// simulated: agents always answer. A thousand agents and ten thousand steps run in seconds.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "parex/bt/dispatcher.hpp"
#include "parex/bt/runtime.hpp"
#include "parex/bus/messages.hpp"
#include "parex/dispatch/dispatch_options.hpp"
#include "parex/dispatch/policy.hpp"

namespace parex::dispatch {

struct SimAgentSpec {
  std::string id;
  std::vector<bus::Capability> capabilities;
  int concurrency = 1;
  double slowness = 1.0;  // a step takes its planned duration times this
};

struct FleetSimOptions {
  DispatchOptions dispatch;  // max_bidders, ask_all_up_to, bid_ahead, assign_sole_agent, batch_award
  double latency = 0.0;      // plan seconds each message takes, either way
};

// What went over the simulated wire.
struct FleetSimCounts {
  std::uint64_t calls = 0;   // calls for bids, one per agent asked
  std::uint64_t bids = 0;
  std::uint64_t awards = 0;  // assignments and reservations
  std::uint64_t rounds = 0;  // auctions that asked others after the first bidders were taken
};

class FleetSimulator final : public bt::Dispatcher, public bt::EventLoop {
 public:
  FleetSimulator(const std::vector<SimAgentSpec>& agents, FleetSimOptions options);
  // Its policy reads this simulator's agents and clock: not copied, not moved.
  FleetSimulator(const FleetSimulator&) = delete;
  FleetSimulator& operator=(const FleetSimulator&) = delete;

  // As DdsDispatcher::begin: the run's step count and, per step, the steps whose END its START waits for.
  void begin(int steps, std::vector<std::vector<int>> after);

  void start(const bt::StepCall& call) override;
  void cancel(int step) override;
  void prepare(const bt::StepCall& call) override;
  double now() const override { return now_; }
  void wake_at(double t) override;
  std::optional<bt::StepEvent> wait() override;

  const FleetSimCounts& counts() const { return counts_; }
  int started_count(int step) const;  // how many times an agent began the step
  // The agent that ran the step (empty: none).
  std::string agent_of(int step) const;

 private:
  struct Window : Auction {
    int id = 0;
  };
  struct Message {
    enum class Kind { call, assign, start, cancel, finish, bid, running, done, timer };
    Kind kind = Kind::timer;
    std::string agent;
    int step = -1;
    int window = 0;
    double cost = 0.0;
    bool reserve = false;
    std::uint64_t work = 0;  // finish: which piece of the agent's work ends
    bt::StepCall call;  // call, assign
  };
  struct Scheduled {
    double time;
    std::uint64_t seq;
    Message message;
    bool operator>(const Scheduled& o) const { return time != o.time ? time > o.time : seq > o.seq; }
  };
  struct Work {
    bt::StepCall call;
    bool held = false;
    bool running = false;
    double started = 0.0;
    std::uint64_t id = 0;  // its finish names it: a step given again is other work
  };
  struct Agent {
    SimAgentSpec spec;
    std::vector<Work> work;  // in the order it came
  };
  struct Given {
    std::string agent;
    bool reserved = false;
    bool finished = false;
  };

  void send(double delay, Message m);
  void handle(const Message& m);
  // The agent's side, as parex-agent's: its bid, and the next steps it starts.
  double backlog(const Agent& a) const;
  void run_next(Agent& a);
  // The executor's side, as DdsDispatcher's.
  int call_for_bids(const bt::StepCall& call, bool reserve, const std::vector<std::string>& among = {}, int round = 0);
  void award_closed();
  void award(const Window& w, const std::string* agent = nullptr);
  bool auctions_at_start() const;
  void release_prepared();
  void forget_prepared(int step);
  void fail(int step, const std::string& why);

  FleetSimOptions options_;
  std::map<std::string, AgentView> views_;  // what the policy reads
  std::map<std::string, Agent> agents_;
  Policy policy_;
  double now_ = 0.0;
  std::uint64_t seq_ = 0;
  std::priority_queue<Scheduled, std::vector<Scheduled>, std::greater<>> queue_;
  std::set<double> timers_;
  std::map<int, Window> windows_;  // by id
  std::vector<Window> closed_;
  std::vector<bt::StepCall> prepared_;
  std::map<int, Given> given_;  // by step
  std::map<int, int> starts_;   // by step
  std::deque<bt::StepEvent> ready_;
  int next_window_ = 0;
  std::uint64_t next_work_ = 0;
  FleetSimCounts counts_;
};

struct FleetRun {
  bt::RunResult result;
  double makespan = 0.0;       // the last step's end, plan seconds
  double critical_path = 0.0;  // the plan's, at planned durations
  FleetSimCounts counts;
  int steps_started_twice = 0;
};

// The plan run by the runtime (compact behaviour tree by default) over a simulated fleet.
FleetRun simulate_fleet(const pddl::Task& task, const pddl::GroundPlan& plan, const graph::PlanGraph& g,
                        const std::vector<SimAgentSpec>& agents, const FleetSimOptions& options, const bt::RunOptions& run = {});

}  // namespace parex::dispatch

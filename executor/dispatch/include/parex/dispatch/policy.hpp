// The dispatch policy: whom a step is called of, what each bidder would cost as the executor
// counts it, what is awarded (one step at a time, or a batch together), and the work each agent
// has from this executor. Plain values in and out, times in plan seconds on a clock its owner
// gives (the DDS dispatcher's wall clock, or a simulator's virtual one). Nothing here writes or
// reads a message: the DDS dispatcher carries its decisions, and FleetSimulator
// (fleet_sim.hpp) runs them over a thousand simulated agents in virtual time.
#pragma once

#include <functional>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "parex/bt/dispatcher.hpp"
#include "parex/dispatch/dispatch_options.hpp"
#include "parex/graph/plan_graph.hpp"

namespace parex::dispatch {

// A bid: plan seconds from now until the step would end on the bidder, as the bidder counts it.
struct Offer {
  double cost = 0.0;
};

// One auction of a step, as the policy sees it (the DDS dispatcher's bid window adds the wire's
// call id, deadlines and re-sends).
struct Auction {
  bt::StepCall call;
  std::set<std::string> expected;  // the agents whose bids close it
  std::map<std::string, Offer> bids;
  bool reserve = false;            // an auction ahead of the step's start
  bool start_requested = false;    // ... and the step was started before it was awarded
  bool starts_now() const { return !reserve || start_requested; }  // its winner starts at once
  bool chosen = false;             // expected are the few asked (max_bidders): nobody is added
  std::vector<std::string> asked;  // ... those few, as counted in the policy (empty unless chosen)
  int round = 0;                   // how many times before this auction others were asked for the step
};

// What to do with an auction that closed.
struct Decision {
  enum class Kind {
    wait,        // nobody bid on an auction ahead: the step is auctioned at its start
    nobody,      // nobody bid on a step that starts now: call again, or fail the step
    ask_others,  // the few asked were all taken meanwhile: ask `others` too (their bids and these count)
    award,       // to `agent`, at `cost` (plan seconds from now to the step's end, as counted here)
  };
  Kind kind = Kind::wait;
  std::string agent;
  double cost = 0.0;
  std::vector<std::string> others;
};

// Per step, the steps whose END has an edge to its START in the planning graph: those it waits
// for (Policy::begin's `after`).
std::vector<std::vector<int>> ends_before_starts(const graph::PlanGraph& g);

class Policy {
 public:
  // Whether calls to the agent reach it on a path of its own (the DDS dispatcher's channel in step).
  using Ready = std::function<bool(const std::string& agent)>;

  // `agents`, `options`: kept by the owner and read here as they change; `now`: plan seconds.
  Policy(const std::map<std::string, AgentView>& agents, const DispatchOptions& options, std::function<double()> now, Ready ready);

  // A run of `steps` steps; `after[s]`: the steps whose END must come before step s STARTs.
  void begin(int steps, std::vector<std::vector<int>> after);
  void reset();  // forgets the run: its work, auctions and estimates

  // The live agents (not offline) with a capability that matches the call.
  std::vector<std::string> capable(const bt::StepCall& call) const;
  // The agents of `capable` to ask for `call` (DispatchOptions::max_bidders): all of them when
  // they are no more than ask_all_up_to, or when fewer than max_bidders are ready (unless
  // `again`: a later round of a step's auction, among agents not asked yet). Otherwise those
  // that would be free when the step can start come first (`ahead`: when its predecessors end),
  // and of them those asked in no other open auction; as many of those are asked, from two up to
  // max_bidders, so that a burst of calls spreads over the fleet.
  std::vector<std::string> choose_bidders(const bt::StepCall& call, std::vector<std::string> capable, bool ahead, bool again = false) const;
  // An auction that asks a few (chosen) opens or ends: its `asked` count in choose_bidders.
  void count_asked(const Auction& a);
  void uncount_asked(const Auction& a);
  // The step is called for bids (it starts about now, for enabled_in, until it is awarded).
  void called(const bt::StepCall& call);
  bool was_called(int step) const;
  // How long a call for bids took to bring its first bid, plan seconds.
  void heard_after(double plan_seconds);

  // What to do with a closed auction: the bidder whose step would end soonest as counted here
  // (its bid, or later when this executor gave it work the bid may not know of and, won ahead,
  // when the step's predecessors end). Being free before the step can start is worth no more
  // than being free then; ties go to an agent that runs a step this one waits for, then to the
  // one free latest (it leaves those free sooner to other steps), then the least loaded, then
  // the first in natural id order. `agent`: only that bidder (a batch's assignment chose it).
  Decision decide(const Auction& a, const std::string* agent = nullptr) const;
  // The auctions that closed together (in plan order): the rounds of a minimum-cost assignment
  // over (step, bidder) where it is cheaper than one step at a time (batch_round); `award(i,
  // agent)` awards batch[i] to the agent (and records it: the next round counts it). Those left
  // in `batch` are for decide(), one at a time.
  template <class A, class Award>
  void award_together(std::vector<A>& batch, Award award);
  // One round: each agent at most one step of the batch, as a minimum-cost assignment, used only
  // when its total is lower than that of giving the steps one at a time in plan order, each to
  // its cheapest bidder not taken yet; a step keeps its agent only if no agent taken in the round
  // would, after its own step there, still be sooner for it. (index in batch, agent); empty: none.
  std::vector<std::pair<std::size_t, std::string>> batch_round(const std::vector<const Auction*>& batch) const;

  // The work this executor gave each agent, as it moves.
  void assigned(const bt::StepCall& call, const std::string& agent, bool reserved);
  void released(int step);  // a reservation's start was sent
  void running(int step);   // its agent reported it running (now)
  void finished(int step);  // ended, cancelled or given up: no longer its agent's work
  void forget(int step);    // ... and auctioned again
  // The steps given to the agent and not finished (null: none).
  const std::set<int>* work_of(const std::string& agent) const;

  // When a step enabled in `enabled` plan seconds and lasting `duration` could start on the agent
  // without delaying what it was given: after what it runs or has queued, and before, between or
  // after the reservations it holds, each of which starts no sooner than its own predecessors
  // end (enabled_in). `before`: when the agent's work just before that start ends (of two that
  // can start the step in time, the one free later fits it more tightly). A step that starts
  // now (not `ahead`) on an agent with several slots counts only what runs there.
  struct Slot {
    double start = 0.0;
    double before = 0.0;
  };
  Slot slot_for(const std::string& agent, bool ahead, double enabled, double duration) const;
  // Plan seconds until the last of the step's predecessors should end: running ones by their
  // duration left, reservations after their own predecessors (`depth` levels), steps still being
  // auctioned by their whole duration.
  double enabled_in(int step, int depth = 1) const;

 private:
  struct Work {
    bt::StepCall call;
    std::string agent;
    bool reserved = false;
    bool finished = false;
    bool running = false;
    double since = 0.0;  // running: when it was reported so
  };
  // What each agent has of this executor's: read for every agent asked on every call (a
  // thousand agents, a thousand calls a layer), so one lookup for all of it.
  struct Load {
    std::set<int> steps;  // given and not finished
    int slots = 1;        // its concurrency when it was last given a step
    int asked = 0;        // open auctions that ask a few, it among them
  };
  const Load* load_of(const std::string& agent) const;
  void drop_if_idle(std::unordered_map<std::string, Load>::iterator it);
  Slot slot_in(const Load* load, bool ahead, double enabled, double duration) const;
  double left_of(const Work& w) const;  // plan seconds of its expected duration still to go
  double enabled_for(const Auction& a) const { return a.starts_now() ? 0.0 : enabled_in(a.call.step); }
  // What the bidder with this load (load_of) costs for `a`: its offer, or later when it is free later.
  double offer_cost(const Auction& a, double enabled, const Load* load, const Offer& offer, Slot* slot = nullptr) const;
  // The capable agents that `a` did not ask, ready, that could start its step sooner than
  // `start` by more than two rounds of bidding take.
  std::vector<std::string> sooner_and_not_asked(const Auction& a, bool ahead, double enabled, double start) const;
  bool runs_one_before(const Load* load, int step) const;
  std::pair<int, int> count(const Load* load) const;  // running or queued, reserved
  double known_backlog(const Load& load, bool with_reserved) const;

  const std::map<std::string, AgentView>& agents_;
  const DispatchOptions& options_;
  std::function<double()> now_;
  Ready ready_;
  std::vector<std::vector<int>> after_;
  std::vector<double> called_duration_;       // per step, of its last call for bids (-1: never called)
  std::map<int, Work> work_;                  // by step (finished ones stay until forgotten)
  std::unordered_map<std::string, Load> loads_;  // only agents with steps or asked
  double bid_round_ = 0.0;                    // a moving average of heard_after
};

template <class A, class Award>
void Policy::award_together(std::vector<A>& batch, Award award) {
  for (;;) {
    std::vector<const Auction*> view;
    view.reserve(batch.size());
    for (const auto& a : batch) view.push_back(&a);
    const auto round = batch_round(view);
    if (round.empty()) return;
    std::vector<char> gone(batch.size(), 0);
    for (const auto& [i, agent] : round) {
      award(batch[i], agent);
      gone[i] = 1;
    }
    std::vector<A> left;
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (!gone[i]) left.push_back(std::move(batch[i]));
    batch.swap(left);
  }
}

}  // namespace parex::dispatch

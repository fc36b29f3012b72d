// The DDS dispatcher: the runtime's Dispatcher and EventLoop over the bus. A step is run by
// a call for bids on parex/call, the cheapest bid (ties by agent id) wins the assignment, and
// the winner reports on parex/status. Agents are known from parex/agent (liveliness), so a bid
// window closes when every live capable agent has answered, or at the bid timeout. DDS
// callbacks only enqueue; everything else happens on the runtime's thread, inside wait().
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "parex/bt/dispatcher.hpp"
#include "parex/bus/bus.hpp"
#include "parex/bus/recent.hpp"
#include "parex/dispatch/auction_state.hpp"
#include "parex/dispatch/dispatch_options.hpp"

namespace parex::dispatch {

class DdsDispatcher final : public bt::Dispatcher, public bt::EventLoop {
 public:
  DdsDispatcher(bus::Bus& bus, DispatchOptions options);
  ~DdsDispatcher() override;

  // Before a run: calls every agent until `count` have answered (so calls reach them, and
  // their bids reach us), within `timeout`. False on timeout.
  bool wait_for_agents(int count, std::chrono::milliseconds timeout);
  // Before a run when nobody said how many agents to wait for: listens on parex/agent until no
  // new agent has appeared for `quiet` (at most `limit`), then handshakes (pings) the agents
  // seen until each has answered, within `limit` in all — so that the run's first calls do not
  // go to agents whose readers are not matched yet (docs/dds.md, interoperability 8). Returns the agents that
  // answered.
  int settle_discovery(std::chrono::milliseconds quiet, std::chrono::milliseconds limit);
  // Starts the plan clock and (unless resuming) announces the run's steps as PENDING: when the
  // dispatcher has nothing else to handle, a few at a time (announce_pending), so the first
  // steps' calls do not wait behind a sample for every step of a long plan. A step called for
  // bids before its turn is not announced PENDING after (states only move forward).
  // `after[s]`: the steps whose END must come before step s STARTs (the planning graph's). Won
  // ahead, a step cannot start before they end, so an offer to be free sooner counts as one to
  // be free then; and of equal offers the award goes first to an agent that runs one of them,
  // which is free when the step is enabled (an agent busy with other work may not be).
  // `texts[s]`: step s's ground action, "(move r a b)", carried in its status samples (a reader
  // that saw no call for it can name it); empty: not said.
  void begin(int steps, bool announce = true, std::vector<std::vector<int>> after = {}, std::vector<std::string> texts = {});
  // Readies the dispatcher for another run (a daemon keeps one per slot, so its endpoints
  // stay matched with the agents'): forgets the last run's calls, keeps the agents it knows.
  // `adopt`: (step of the last run, step of the next) that the next run takes over from the last
  // one (a replan adopting the steps under way): their agents go on with them under the last
  // run's call, and their reports move the next run's step. A step whose agent already reported
  // it done is reported done again at the next run's start.
  void reset(DispatchOptions options, const std::vector<std::pair<int, int>>& adopt = {});
  // Handles what arrived (agents coming and going, bids: closed auctions are awarded) and
  // announces the steps not announced yet, without blocking; between runs, or to let an auction
  // ahead conclude outside a run.
  void drain();
  // The step is held by its agent, won ahead of its start (the agent acknowledged).
  bool reserved(int step) const;
  // The step can be handed over to the next run (reset's `adopt`): an agent has it and goes on
  // with it, or reported it done. Not a step still being auctioned, nor one whose agent failed
  // it or was lost.
  bool can_hand_over(int step) const;
  const std::string& run_id() const { return options_.run_id; }
  // The agents seen so far, by id (a copy: keep it in a variable before iterating).
  std::vector<AgentView> agents() const;
  // Agents whose channel answered a ping: calls to them (and calls for bids few are asked) go there.
  int ready_channels() const;
  std::function<void(const DispatchNote&)> on_note;
  // Called by wait() when it is about to block with nothing to handle: for work that nothing
  // waits on (publications of progress), kept out of a burst's way.
  std::function<void()> on_idle;
  // Resuming a run: what agents reported on the status topic (transient-local) for each step
  // of this run, the most advanced sample per step, after listening for `listen`.
  std::map<int, bus::ActionStatus> agent_reports(std::chrono::milliseconds listen);
  // Takes over a step an agent is running (or has queued) for this run: its reports count.
  void adopt(const bt::StepCall& call, const std::string& call_id, const std::string& agent);
  // Thread-safe: makes wait() return an abort event (a signal handler thread calls this).
  // With `hand_over`, the event is a handover instead (a new goal: the run ends, the steps
  // under way go on for the next run to adopt).
  void interrupt(const std::string& why, bool hand_over = false);

  void start(const bt::StepCall& call) override;
  void cancel(int step) override;
  void prepare(const bt::StepCall& call) override;
  void flush() override { flush_calls(); }
  // Gives back every reservation not started (a run that ended early leaves some).
  void cancel_reservations();
  double now() const override;
  void wake_at(double t) override;
  std::optional<bt::StepEvent> wait() override;

 private:
  struct AgentSeen {
    bus::AgentInfo info;
  };
  struct AgentLost {
    std::string id;
  };
  using Item = std::variant<bus::Bid, bus::ActionStatus, AgentSeen, AgentLost>;
  // Steps taken over from earlier runs: (their run id, their step id there) -> this run's step.
  std::map<std::pair<std::string, int>, int> taken_over_;

  using BidWindow = detail::BidWindow;
  using Assignment = detail::Assignment;
  using Direct = detail::Direct;

  void enqueue(Item item);
  void process(const Item& item);
  // Waits for DDS events until `until` (or an interruption), then handles those that came;
  // false, with nothing handled, when interrupted.
  bool process_until(std::chrono::steady_clock::time_point until);
  void on_bid(const bus::Bid& bid);
  void on_status(const bus::ActionStatus& status);
  // `among`, when not empty: the agents to choose the bidders from, not every capable one, in
  // the `round`-th window award() opens for the step.
  // Returns the new window's call id.
  std::string call_for_bids(const bt::StepCall& call, int attempt, bool reserve = false, const std::vector<std::string>& among = {}, int round = 0);
  // A window is closed when every expected agent bid or its time is up; the windows closed by
  // one batch of events are then awarded together (award_closed), each award counting the
  // ones before it, so simultaneous calls spread over the idle agents.
  void close_window(const std::string& call_id);
  // Steps that start now are being auctioned (open first calls of the last 5 first_resend, or closed
  // windows not awarded yet): auctions ahead wait in prepared_ until those are awarded
  // (release_prepared, from wait() and drain()).
  bool auctions_at_start() const;
  void release_prepared();
  void forget_prepared(int step);
  std::vector<bt::StepCall> prepared_;
  // The steps from announce_next_ to announce_end_ are not announced PENDING yet.
  int announce_next_ = 0;
  int announce_end_ = 0;
  void announce_pending(int most);
  void award_closed();
  // `agent`: the bidder to award (the batch's assignment chose it); else the cheapest.
  void award(const BidWindow& w, const std::string* agent = nullptr);
  void finish(int step, Assignment& a);       // an assignment ended: no longer the agent's load
  void record(Assignment a);                  // a new assignment (of a step not assigned, or whose last one finished)
  void forget(std::map<int, Assignment>::iterator it);  // a finished assignment is dropped (the step is auctioned again)
  // What the executor waits on and when it must look again: the deadlines of open windows and
  // of live assignments (unacknowledged: resend; acknowledged: silence).
  bool outstanding() const;
  std::chrono::steady_clock::time_point next_deadline(std::chrono::steady_clock::time_point limit) const;
  std::string describe_outstanding() const;  // for the log when nothing has moved for long
  void check_deadlines();
  static constexpr std::chrono::milliseconds kScanEvery{1};
  std::chrono::steady_clock::time_point next_scan_{};  // check_deadlines' next walk of the deadlines
  // No deadline comes before this: the last walk's next_deadline(), lowered by each deadline set
  // since (due_by). wait() sleeps until then, not walking every assignment after each event.
  std::chrono::steady_clock::time_point soonest_{};
  void due_by(std::chrono::steady_clock::time_point t) { soonest_ = std::min(soonest_, t); }
  // The call addressed to an assignment's agent: assign (again) or cancel.
  bus::Call assignment_call(int step, const Assignment& a, bus::CallKind kind = bus::CallKind::assign) const;
  // Writes that call on the assignment's channel (the agent's, or the fleet's).
  void send(int step, const Assignment& a, bus::CallKind kind);
  // The agent's channel can be used: it answered a ping there, and no reader came or went since.
  bool direct_ready(const std::string& agent);
  // The way a new assignment of `step` to the agent goes: that of the agent's unfinished
  // assignment of the same step (awarded twice), else its channel when ready.
  bool route_for(int step, const std::string& agent);
  // Opens a channel to an agent just seen (batched when it reads batches: `version`), and pings
  // the channels not answered yet.
  void open_direct(const std::string& agent, const std::string& version);
  // A call on the agent's channel: written, or queued in its batch.
  void write_direct(Direct& d, const bus::Call& c);
  // Writes the queued batches (before the dispatcher blocks, and when a run ends).
  void flush_calls();
  bool batches_due_ = false;
  void ping_directs(std::chrono::steady_clock::time_point t);
  // The agent running `step` is gone (lost liveliness or silent): rebid or fail, by policy.
  void lose(int step, const std::string& why);
  // The agents reported lost whose grace (loss_grace) is over, with steps: those are lost.
  void lose_agents_lost();
  std::map<std::string, std::chrono::steady_clock::time_point> lost_since_;  // agent -> its grace's end
  void write_status(int step, bus::ActionState state, const std::string& call_id, const std::string& agent,
                    const std::string& message = "");
  std::string new_call_id();
  void emit(bt::StepEvent e);

  bus::Bus& bus_;
  DispatchOptions options_;
  std::unique_ptr<bus::Writer<bus::Call>> calls_;
  std::map<std::string, Direct> direct_;  // by agent id
  std::string direct_ping_;               // the call id prefix of this dispatcher's channel pings
  int renewals_ = 0;                      // the bus's renewals when the channels were last asked
  // The newest runs' step states (the bus's keep_runs), for late joiners and a resume.
  std::unique_ptr<bus::RotatingWriter<bus::ActionStatus>> status_;
  std::mutex inbox_mutex_;
  std::condition_variable inbox_cv_;
  std::deque<Item> inbox_;
  std::optional<std::string> interrupted_;
  bool hand_over_ = false;  // the interruption is a handover
  // After the inbox their callbacks fill: destroyed first, also if the constructor throws.
  std::unique_ptr<bus::Reader<bus::Bid>> bid_reader_;
  std::unique_ptr<bus::Reader<bus::BidBatch>> bid_batch_reader_;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> status_reader_;
  std::unique_ptr<bus::Reader<bus::AgentInfo>> agent_reader_;

  std::chrono::steady_clock::time_point t0_;
  std::map<std::string, AgentView> agents_;
  // Whom to ask and what to award, from agents_ and the work given them (records kept in step
  // with assigned_ by record, finish, forget, start and on_status).
  Policy policy_;
  std::map<std::string, BidWindow> windows_;  // by call id
  std::map<std::string, BidWindow>::iterator erase_window(std::map<std::string, BidWindow>::iterator it);
  std::vector<BidWindow> closed_;             // closed in this batch of events, to award together
  std::map<int, std::set<std::string>> late_bidders_;  // by step: agents whose bids came after the window closed
  std::vector<std::string> texts_;  // per step, its ground action (begin)
  std::map<int, std::string> ended_;  // step -> the call whose end we wrote again (on_status)
  std::map<int, Assignment> assigned_;        // by step (finished ones stay: a step is not auctioned twice)
  std::set<int> live_;                        // the steps of assigned_ not finished: what the loops per event walk
  std::set<double> timers_;                   // plan times
  std::deque<bt::StepEvent> ready_;
  std::uint64_t call_counter_ = 0;
  std::string ping_call_;
  std::map<int, bus::ActionStatus> reports_;  // by step: agents' samples for this run
};

}  // namespace parex::dispatch

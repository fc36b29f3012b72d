// Calls for bids: a step's bid window (its bidders as the policy chooses them), re-sent calls,
// bids as they come, and the auctions ahead that wait while steps that start now are auctioned.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

namespace {

// Auctions ahead wait for the auctions of steps that start now opened within this many first
// re-send periods (20 ms by default: 100 ms; a plan's first layer is called within tens of ms).
constexpr int kHoldAheadResends = 5;

}  // namespace

void DdsDispatcher::start(const bt::StepCall& call) {
  forget_prepared(call.step);  // not auctioned ahead yet: it is now, at its start
  for (auto& [id, w] : windows_) {
    if (w.call.step == call.step && w.reserve) {
      w.start_requested = true;  // the auction ahead is still open: its winner is assigned outright
      return;
    }
  }
  for (auto& w : closed_) {
    if (w.call.step == call.step && w.reserve) {
      w.start_requested = true;  // closed, not yet awarded: likewise
      return;
    }
  }
  if (auto it = assigned_.find(call.step); it != assigned_.end() && it->second.reserved && !it->second.finished) {
    Assignment& a = it->second;
    a.reserved = false;
    policy_.released(call.step);
    // The start is a volatile sample too: it counts as heard of at the agent's next ASSIGNED
    // (not a reservation's) or RUNNING, and is sent again until then.
    a.started = true;
    a.acknowledged = false;
    a.resends = 0;
    a.ack_deadline = Clock::now() + options_.bid_timeout;
    due_by(a.ack_deadline);
    send(call.step, a, bus::CallKind::start);
    if (on_note) on_note({"release", call.step, a.agent, a.cost, now()});
    return;
  }
  call_for_bids(call, 0);
}

void DdsDispatcher::prepare(const bt::StepCall& call) {
  if (!options_.bid_ahead || assigned_.count(call.step)) return;
  for (const auto& [id, w] : windows_) {
    if (w.call.step == call.step) return;
  }
  // Steps that start now are being auctioned (the first layer of a plan, say: a hundred calls
  // at once): their bids come first, and the auctions ahead after them (release_prepared).
  if (auctions_at_start()) {
    if (std::none_of(prepared_.begin(), prepared_.end(), [&](const bt::StepCall& c) { return c.step == call.step; })) prepared_.push_back(call);
    return;
  }
  call_for_bids(call, 0, true);
}

bool DdsDispatcher::auctions_at_start() const {
  // Only first calls, in their first round of re-sends: one that nobody answers (retries for
  // seconds) must not hold every auction ahead back meanwhile.
  const auto young_after = Clock::now() + options_.bid_timeout - kHoldAheadResends * options_.first_resend;
  const auto young = [&](const BidWindow& w) { return w.starts_now() && w.attempt == 0 && w.deadline > young_after; };
  return std::any_of(windows_.begin(), windows_.end(), [&](const auto& w) { return young(w.second); }) ||
         std::any_of(closed_.begin(), closed_.end(), [](const BidWindow& w) { return w.starts_now(); });
}

void DdsDispatcher::release_prepared() {
  if (prepared_.empty() || auctions_at_start()) return;
  std::vector<bt::StepCall> calls;
  calls.swap(prepared_);
  for (const auto& c : calls) prepare(c);
}

void DdsDispatcher::forget_prepared(int step) {
  prepared_.erase(std::remove_if(prepared_.begin(), prepared_.end(), [&](const bt::StepCall& c) { return c.step == step; }), prepared_.end());
}

std::map<std::string, DdsDispatcher::BidWindow>::iterator DdsDispatcher::erase_window(std::map<std::string, BidWindow>::iterator it) {
  policy_.uncount_asked(it->second);
  return windows_.erase(it);
}

std::string DdsDispatcher::call_for_bids(const bt::StepCall& call, int attempt, bool reserve, const std::vector<std::string>& among, int round) {
  BidWindow w;
  w.call = call;
  w.call_id = new_call_id();
  w.attempt = attempt;
  w.reserve = reserve;
  w.round = round;
  w.opened = Clock::now();
  w.deadline = w.opened + options_.bid_timeout;
  policy_.called(call);
  const std::vector<std::string> capable = policy_.capable(call);
  // One live agent can do it (a robot's own action), it has answered us and its channel is in
  // step: an auction would decide nothing, and it cost two messages and two status samples on
  // every step. It is assigned (or reserved) at once, as if the agent had bid the planned
  // duration. One that is gone never acknowledges: an assignment is sent again, then fails the
  // step, as any other; a reservation is sent again, then dropped (check_deadlines), and the
  // step is called for bids at its start.
  if (options_.assign_sole_agent && attempt == 0 && among.empty() && capable.size() == 1 && agents_.at(capable.front()).answered &&
      direct_ready(capable.front())) {
    w.bids[capable.front()] = Offer{call.expected_duration};
    w.expected.insert(capable.front());
    award(w);
    return w.call_id;
  }
  const std::vector<std::string> asked =
      attempt > 0 ? capable : (among.empty() ? policy_.choose_bidders(call, capable, reserve) : policy_.choose_bidders(call, among, reserve, true));
  w.chosen = asked.size() < capable.size();
  w.expected.insert(asked.begin(), asked.end());
  if (w.chosen) {
    w.asked = asked;
    policy_.count_asked(w);
  }
  bus::Call c;
  c.run_id = options_.run_id;
  c.step_id = call.step;
  c.call_id = w.call_id;
  c.kind = bus::CallKind::call_for_bids;
  c.action = call.action;
  c.args = call.args;
  c.expected_duration = call.expected_duration;
  write_status(call.step, bus::ActionState::bidding, w.call_id, "");
  w.message = c;
  w.resend_every = options_.first_resend;
  w.next_resend = Clock::now() + w.resend_every;
  due_by(std::min(w.next_resend, w.deadline));
  if (attempt == 0 && among.empty() && on_note) on_note({"call", call.step, "", 0.0, now()});
  // Only some of the fleet can answer (a robot's own action): the call goes to each of them on
  // its channel, and the others never see it. Every live agent can: once, to the fleet.
  int live = 0;
  for (const auto& [id, a] : agents_) live += a.alive && a.state != bus::AgentState::offline;
  w.direct = w.chosen || (!w.expected.empty() && static_cast<int>(w.expected.size()) < live &&
                          std::all_of(w.expected.begin(), w.expected.end(), [&](const std::string& a) { return direct_ready(a); }));
  const auto& [id, window] = *windows_.emplace(w.call_id, std::move(w)).first;
  if (!window.direct) {
    calls_->write(c);
    return id;
  }
  for (const auto& a : window.expected) {
    c.target_agent = a;
    write_direct(direct_.at(a), c);
  }
  return id;
}

void DdsDispatcher::on_bid(const bus::Bid& bid) {
  if (bid.run_id != options_.run_id) return;
  if (bid.step_id < 0) {
    if (bid.call_id == direct_ping_ + bid.agent_id) {
      if (auto d = direct_.find(bid.agent_id); d != direct_.end() && !d->second.ready) {
        d->second.ready = true;
        d->second.matched = d->second.pinged_matched;
        spdlog::debug("calls to {} now go on its channel ({} reader(s) there)", bid.agent_id, d->second.matched);
      }
      return;
    }
    if (bid.call_id == ping_call_) {
      auto& a = agents_[bid.agent_id];
      a.id = bid.agent_id;
      a.answered_ping = true;
      a.answered = true;
      // An agent given up on for its silence answers: it is there again. (It announces itself
      // only when its state changes, so an idle one would otherwise stay lost for good.)
      if (!a.capabilities.empty()) a.alive = true;
      lost_since_.erase(a.id);
    }
    return;
  }
  auto it = windows_.find(bid.call_id);
  const bool ours = bid.call_id.rfind(options_.run_id.substr(0, 8) + "-", 0) == 0;
  if (it == windows_.end() && ours) {
    // A bid on an earlier call for a step still being auctioned (its window closed before the
    // bid came: a lagging agent or wire) counts in the step's open window: the agent is there,
    // and it can. Otherwise a bidder slower than --bid-timeout would miss every retry.
    it = std::find_if(windows_.begin(), windows_.end(), [&](const auto& w) { return w.second.call.step == bid.step_id; });
  }
  if (it == windows_.end() || it->second.call.step != bid.step_id) {
    // late (the step's auctions are over) is normal; a call we never made is not
    if (!ours) spdlog::warn("dropped a bid from {} for call '{}' (step {}), which this run never made", bid.agent_id, bid.call_id, bid.step_id);
    if (ours && !bid.agent_id.empty() && bid.step_id >= 0) late_bidders_[bid.step_id].insert(bid.agent_id);  // named if the step fails
    return;
  }
  if (!std::isfinite(bid.cost) || bid.cost < 0) {
    spdlog::warn("dropped a bid from {} with cost {} for step {}", bid.agent_id, bid.cost, bid.step_id);
    return;
  }
  if (auto ag = agents_.find(bid.agent_id); ag != agents_.end() && !ag->second.alive) {
    ag->second.alive = true;  // an agent we had given up on is back: it answers
  }
  lost_since_.erase(bid.agent_id);  // reported lost, it answers: it keeps its steps
  if (!it->second.heard && bid.call_id == it->first && it->second.attempt == 0) {
    it->second.heard = true;  // the first bid on this very call (not one redirected from an earlier call)
    const double took = std::chrono::duration<double>(Clock::now() - it->second.opened).count() / options_.time_scale;
    policy_.heard_after(took);
  }
  it->second.bids[bid.agent_id] = Offer{bid.cost};  // a repeat refreshes it
  if (auto ag = agents_.find(bid.agent_id); ag != agents_.end()) ag->second.answered = true;
  if (on_note) on_note({"bid", bid.step_id, bid.agent_id, bid.cost, now()});
  // Agents discovered since the call went out count too, and so does the bidder, whose
  // announcement may not have reached us yet (it answers: it is there, and it can).
  if (!it->second.chosen) {
    for (const auto& id : policy_.capable(it->second.call)) it->second.expected.insert(id);
  }
  it->second.expected.insert(bid.agent_id);
  bool all = !it->second.expected.empty();
  for (const auto& id : it->second.expected) all = all && it->second.bids.count(id);
  if (all) {
    const std::string id = it->first;  // close_window erases the entry
    close_window(id);
  }
}

void DdsDispatcher::close_window(const std::string& call_id) {
  auto it = windows_.find(call_id);
  if (it == windows_.end()) return;
  policy_.uncount_asked(it->second);
  closed_.push_back(std::move(it->second));
  windows_.erase(it);
}

}  // namespace parex::dispatch

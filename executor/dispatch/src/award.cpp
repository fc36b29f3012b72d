// The award of closed bid windows: the lowest cost as this dispatcher sees each bidder (its
// bid, or when it would be free), ties broken, and further rounds of agents that were not asked.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

namespace {

// award() asks others for a step whose bidders were all taken at most this many times over.
constexpr int kMostRounds = 4;

}  // namespace

void DdsDispatcher::award_closed() {
  if (closed_.empty()) return;
  std::vector<BidWindow> batch;
  batch.swap(closed_);
  // One decision for the batch, in plan order: each award counts the ones before it.
  std::sort(batch.begin(), batch.end(), [](const BidWindow& a, const BidWindow& b) { return a.call.step < b.call.step; });
  for (const auto& w : batch) award(w);
}

void DdsDispatcher::award(const BidWindow& w) {
  if (w.bids.empty() && !w.starts_now()) return;  // nobody yet: start() auctions it then
  if (w.bids.empty()) {
    if (w.attempt < options_.bid_retries) {
      call_for_bids(w.call, w.attempt + 1);
      return;
    }
    std::string seen;
    for (const auto& [id, a] : agents_) {
      std::string caps;
      for (const auto& c : a.capabilities) caps += (caps.empty() ? "" : ", ") + bus::to_string(c);
      seen += (seen.empty() ? "" : "; ") + id + (a.alive ? "" : " (lost)") + " can [" + caps + "]";
    }
    std::string late;
    if (auto l = late_bidders_.find(w.call.step); l != late_bidders_.end()) {
      for (const auto& id : l->second) late += (late.empty() ? "" : ", ") + id;
      late = "; bids from " + late + " came after their windows had closed (a longer --bid-timeout would have waited for them)";
    }
    write_status(w.call.step, bus::ActionState::failed, w.call_id, "", "no bids");
    emit({bt::StepEvent::Kind::failed, w.call.step, now(), "", 0,
          "no agent bid for " + describe(w.call) + " after " + std::to_string(w.attempt + 1) + " calls for bids" + late +
              "; agents seen: " + (seen.empty() ? "none" : seen)});
    return;
  }
  late_bidders_.erase(w.call.step);
  // The lowest cost wins: the bid, or when it is later, when the agent is free (what this
  // dispatcher gave it that its bid may not know of) and — won ahead — when the step's
  // predecessors end, plus the step's duration. Being free before the step can start is worth
  // no more than being free then; ties go to an agent that runs a step this one waits for, then
  // to the one free latest (it leaves those free sooner to other steps), then the least loaded,
  // then the first in natural id order.
  const std::string* best = nullptr;
  double best_cost = 0.0;
  double best_start = 0.0;
  double best_free = 0.0;
  bool best_before = false;
  std::pair<int, int> best_load{0, 0};
  const bool ahead = !w.starts_now();
  const double enabled = ahead ? enabled_in(w.call.step) : 0.0;
  for (const auto& [id, offer] : w.bids) {
    const Slot slot = slot_for(id, ahead, enabled, w.call.expected_duration);
    const double free = slot.before;
    const double cost = std::max(offer.cost, slot.start + w.call.expected_duration);
    const bool before = runs_one_before(id, w.call.step);
    const auto l = load(id);
    const bool tie = best && cost <= best_cost + kSame && cost >= best_cost - kSame;
    const bool same_free = free <= best_free + kSame && free >= best_free - kSame;
    const bool better = !best || cost < best_cost - kSame ||
                        (tie && (before > best_before ||
                                 (before == best_before &&
                                  ((!same_free && free > best_free) ||
                                   (same_free && (l < best_load || (l == best_load && natural_less(id, *best))))))));
    if (better) {
      best = &id;
      best_cost = cost;
      best_start = slot.start;
      best_free = free;
      best_before = before;
      best_load = l;
    }
  }
  // The few asked (max_bidders) were all taken meanwhile, by the awards of calls that closed
  // before this one: the best would start only after work it already has, while capable agents
  // that were not asked would start it sooner, by more than the rounds of bidding this costs. A
  // few of those are asked, in a new window. (The rounds end once no agent not asked would be
  // sooner, and after kMostRounds.)
  if (w.chosen && best_start > enabled + kSame && w.round < kMostRounds) {
    if (const auto sooner = sooner_and_not_asked(w, ahead, enabled, best_start); !sooner.empty()) {
      // The bids of this window count in the next too (taken again by then, or not): the step
      // goes to the best of all those asked, and a round never asks an agent twice.
      const std::string next = call_for_bids(w.call, w.attempt, ahead, sooner, w.round + 1);
      if (auto n = windows_.find(next); n != windows_.end()) n->second.bids.insert(w.bids.begin(), w.bids.end());
      return;
    }
  }
  Assignment a;
  a.call = w.call;
  a.call_id = w.call_id;
  a.agent = *best;
  a.cost = best_cost;
  a.assigned_at = Clock::now();
  a.ack_deadline = a.assigned_at + options_.bid_timeout;
  a.reserved = ahead;
  a.next_refresh = a.assigned_at + options_.hold_refresh;
  a.direct = route_for(w.call.step, a.agent);
  write_status(w.call.step, bus::ActionState::assigned, w.call_id, a.agent, bus::kAwarded);
  send(w.call.step, a, a.reserved ? bus::CallKind::reserve : bus::CallKind::assign);
  if (on_note) on_note({"assign", w.call.step, a.agent, a.cost, now()});
  record(std::move(a));
}

}  // namespace parex::dispatch

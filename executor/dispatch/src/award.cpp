// The award of closed bid windows, as the policy decides it (policy.hpp): awarded, called again,
// failed for want of bidders, or asked of others.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

void DdsDispatcher::award_closed() {
  if (closed_.empty()) return;
  std::vector<BidWindow> batch;
  batch.swap(closed_);
  // One decision for the batch, in plan order: each award counts the ones before it.
  std::sort(batch.begin(), batch.end(), [](const BidWindow& a, const BidWindow& b) { return a.call.step < b.call.step; });
  if (options_.batch_award) policy_.award_together(batch, [this](const BidWindow& w, const std::string& agent) { award(w, &agent); });
  for (const auto& w : batch) award(w);
}

void DdsDispatcher::award(const BidWindow& w, const std::string* agent) {
  const Decision d = policy_.decide(w, agent);
  if (d.kind == Decision::Kind::wait) return;  // nobody yet: start() auctions it then
  if (d.kind == Decision::Kind::nobody) {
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
  const bool ahead = !w.starts_now();
  if (d.kind == Decision::Kind::ask_others) {
    // The bids of this window count in the next too (taken again by then, or not): the step
    // goes to the best of all those asked, and a round never asks an agent twice.
    const std::string next = call_for_bids(w.call, w.attempt, ahead, d.others, w.round + 1);
    if (auto n = windows_.find(next); n != windows_.end()) n->second.bids.insert(w.bids.begin(), w.bids.end());
    return;
  }
  Assignment a;
  a.call = w.call;
  a.call_id = w.call_id;
  a.agent = d.agent;
  a.cost = d.cost;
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

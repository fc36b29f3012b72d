// Deadlines: bid windows that time out or re-send, acknowledgements not heard, reservations
// renewed, agents silent or lost past their grace; what the executor waits on and until when.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

bool DdsDispatcher::outstanding() const {
  // Auctions ahead and reservations are not waited on: nothing waits on them yet.
  if (std::any_of(windows_.begin(), windows_.end(), [](const auto& w) { return w.second.starts_now(); })) return true;
  return std::any_of(live_.begin(), live_.end(), [&](int step) { return !assigned_.at(step).reserved; });
}

Clock::time_point DdsDispatcher::next_deadline(Clock::time_point limit) const {
  auto deadline = limit;
  for (const auto& [id, w] : windows_) deadline = std::min({deadline, w.deadline, w.next_resend});
  for (const auto& [id, d] : direct_) {
    if (!d.ready) deadline = std::min(deadline, d.next_ping);
  }
  for (const auto& [id, at] : lost_since_) deadline = std::min(deadline, at);
  for (int step : live_) {
    const Assignment& a = assigned_.at(step);
    if (a.reserved) deadline = std::min(deadline, a.next_refresh);
    deadline = std::min(deadline, a.acknowledged ? a.last_heard + options_.silence + std::chrono::milliseconds(1) : a.ack_deadline);
  }
  return deadline;
}

std::string DdsDispatcher::describe_outstanding() const {
  std::string s;
  int shown = 0;
  for (const auto& [id, w] : windows_) {
    if (shown++ == 5) break;
    s += (s.empty() ? "" : "; ") + std::string("bidding on step ") + std::to_string(w.call.step) + " " + describe(w.call) + " (" +
         std::to_string(w.bids.size()) + " of " + std::to_string(w.expected.size()) + " expected bids)";
  }
  for (int step : live_) {
    if (shown++ >= 10) break;
    const Assignment& a = assigned_.at(step);
    s += (s.empty() ? "" : "; ") + std::string("step ") + std::to_string(step) + " " + describe(a.call) + " at " + a.agent +
         (a.reserved ? " (reserved)" : a.acknowledged ? " (last state " + std::to_string(static_cast<int>(a.last)) + ")" : " (not acknowledged)");
  }
  return s.empty() ? "nothing" : s;
}

void DdsDispatcher::lose_agents_lost() {
  if (lost_since_.empty()) return;
  const auto t = Clock::now();
  for (auto it = lost_since_.begin(); it != lost_since_.end();) {
    if (t < it->second) {
      ++it;
      continue;
    }
    const std::string id = it->first;
    it = lost_since_.erase(it);
    const auto* work = policy_.work_of(id);
    if (!work) continue;
    const std::vector<int> steps(work->begin(), work->end());  // lose() takes them out
    for (int step : steps) lose(step, "agent " + id + " lost liveliness while running step " + std::to_string(step));
  }
}

void DdsDispatcher::lose(int step, const std::string& why) {
  auto it = assigned_.find(step);
  if (it == assigned_.end() || it->second.finished) return;
  Assignment& a = it->second;
  finish(step, a);
  // Lost as far as we are concerned (silence may come before DDS says so): no call waits for
  // its bid until it announces itself again.
  if (auto ag = agents_.find(a.agent); ag != agents_.end()) ag->second.alive = false;
  for (auto& [id, w] : windows_) w.expected.erase(a.agent);
  if (options_.on_agent_loss == DispatchOptions::OnAgentLoss::fail) {
    emit({bt::StepEvent::Kind::failed, step, now(), a.agent, 0, why + " " + describe(a.call)});
    return;
  }
  // Tell it to stop, should it still be there, and ask the others under a new call id:
  // whatever the lost agent reports later on the old call is ignored.
  send(step, a, bus::CallKind::cancel);
  if (on_note) on_note({"rebid", step, a.agent, 0.0, now()});
  const bt::StepCall call = a.call;
  const bool reserved = a.reserved;
  forget(it);
  call_for_bids(call, 0, reserved);
}

void DdsDispatcher::check_deadlines() {
  const auto t = Clock::now();
  // The scan below walks every window, channel and assignment: with a thousand agents, three
  // thousand entries. It runs when a deadline is due (soonest_: every deadline set since the
  // last walk lowered it), not after every event, and at most once a scan period: in a burst
  // (a layer of a wide plan ending together) its deadlines (resends from first_resend, 20 ms by
  // default; acknowledgements and silences of seconds) come at most that period late. A
  // deadline set without due_by waits for the walk a second after the last at the latest.
  // Awards of the windows that closed are not waited on.
  if (t < next_scan_ || t < soonest_) {
    award_closed();
    return;
  }
  next_scan_ = t + kScanEvery;
  lose_agents_lost();
  std::vector<std::string> expired;
  for (auto& [id, window] : windows_) {
    BidWindow& w = window;  // a plain reference: lambdas may not capture a structured binding (clang 14)
    if (t >= w.deadline) {
      expired.push_back(id);
      continue;
    }
    if (t < w.next_resend) continue;
    // Agents discovered since the call went out count too. The call is written again (the same
    // call id: a repeat only refreshes a bid) while an expected agent that has never answered
    // a call of ours has not bid: its reader may not have been matched when the call went out.
    // An agent that answered before gets every call (reliable, matched): its bid is on the way,
    // and repeating the call to every agent would only flood them.
    if (!w.chosen) {
      for (const auto& a : policy_.capable(w.call)) w.expected.insert(a);
    }
    const bool missing = w.expected.empty() || std::any_of(w.expected.begin(), w.expected.end(), [&](const std::string& a) {
                           auto ag = agents_.find(a);
                           return !w.bids.count(a) && (ag == agents_.end() || !ag->second.answered);
                         });
    if (missing && w.chosen) {
      // Only to the few asked, on their channels: to the fleet, every capable agent would bid.
      for (const auto& a : w.expected) {
        if (w.bids.count(a) || !direct_.count(a)) continue;
        bus::Call c = w.message;
        c.target_agent = a;
        write_direct(direct_.at(a), c);
      }
    } else if (missing) {
      calls_->write(w.message);
    }
    w.resend_every = std::min(w.resend_every * 2, std::chrono::duration_cast<std::chrono::milliseconds>(options_.bid_timeout));
    w.next_resend = t + w.resend_every;
  }
  for (const auto& id : expired) close_window(id);
  ping_directs(t);
  std::vector<int> silent;
  for (int step : live_) {
    const Assignment& a = assigned_.at(step);
    if (a.acknowledged && t - a.last_heard > options_.silence) silent.push_back(step);
  }
  for (int step : silent) {
    const std::string& agent = assigned_.at(step).agent;
    // Reported lost and silent since (its grace not over yet): that is the reason.
    lose(step, lost_since_.count(agent) ? "agent " + agent + " lost liveliness while running step " + std::to_string(step)
                                        : "agent " + agent + " sent nothing for " +
                                              std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(options_.silence).count()) +
                                              " ms while running step " + std::to_string(step));
  }
  const std::vector<int> live(live_.begin(), live_.end());  // finish() takes them out
  for (int step : live) {
    Assignment& a = assigned_.at(step);
    if (a.reserved && t >= a.next_refresh) {
      send(step, a, bus::CallKind::reserve);  // renewed, or the agent gives it back
      a.next_refresh = t + options_.hold_refresh;
    }
    if (a.acknowledged || t < a.ack_deadline) continue;
    // The assignment (a volatile sample) may have been lost: send it again, then give up.
    if (a.resends >= options_.bid_retries && a.reserved) {
      // Nobody holds it (the agent may be gone before DDS says so): the step is called for
      // bids when it starts, as a step never won ahead.
      send(step, a, bus::CallKind::cancel);
      finish(step, a);
      forget(assigned_.find(step));
      continue;
    }
    if (a.resends >= options_.bid_retries) {
      finish(step, a);
      emit({bt::StepEvent::Kind::failed, step, now(), a.agent, 0,
            "agent " + a.agent + " never acknowledged the assignment of " + describe(a.call)});
      continue;
    }
    ++a.resends;
    a.ack_deadline = t + options_.bid_timeout;
    send(step, a, a.reserved ? bus::CallKind::reserve : a.started ? bus::CallKind::start : bus::CallKind::assign);
  }
  award_closed();
  soonest_ = next_deadline(t + std::chrono::seconds(1));  // the walk saw every deadline there is
}

}  // namespace parex::dispatch

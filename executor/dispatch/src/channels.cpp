// Agent channels: the partition of calls meant for one agent, opened when it is seen, used once
// it answers a ping there, and asked again when its readers change.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

namespace {

// A channel's readers are counted again after this (direct_ready).
constexpr auto kRecountReaders = std::chrono::milliseconds(10);

}  // namespace

bus::Call DdsDispatcher::assignment_call(int step, const Assignment& a, bus::CallKind kind) const {
  bus::Call c;
  c.run_id = a.wire_run.empty() ? options_.run_id : a.wire_run;
  c.step_id = a.wire_step >= 0 ? a.wire_step : step;
  c.call_id = a.call_id;
  c.kind = kind;
  c.action = a.call.action;
  c.args = a.call.args;
  c.expected_duration = a.call.expected_duration;
  c.target_agent = a.agent;
  return c;
}

void DdsDispatcher::send(int step, const Assignment& a, bus::CallKind kind) {
  const bus::Call c = assignment_call(step, a, kind);
  if (a.direct) {
    if (auto it = direct_.find(a.agent); it != direct_.end() && it->second.writer) {
      write_direct(it->second, c);
      return;
    }
  }
  calls_->write(c);
}

bool DdsDispatcher::route_for(int step, const std::string& agent) {
  // The step awarded again to the agent that still has it (two auctions both awarded): the
  // same way, or the first award's cancel could overtake the second (two writers are not
  // ordered with each other). Other steps' calls may go either way: each has its own call id.
  if (auto it = assigned_.find(step); it != assigned_.end() && !it->second.finished && it->second.agent == agent) return it->second.direct;
  return direct_ready(agent);
}

int DdsDispatcher::ready_channels() const {
  int n = 0;
  for (const auto& [id, d] : direct_) n += d.ready;
  return n;
}

bool DdsDispatcher::direct_ready(const std::string& agent) {
  auto it = direct_.find(agent);
  if (!options_.direct_calls || it == direct_.end() || !it->second.ready) return false;
  Direct& d = it->second;
  // Counted at most once per kRecountReaders: a burst of calls asks this of every agent for each.
  const auto t = Clock::now();
  if (t - d.counted < kRecountReaders) return true;
  if (d.matched_readers() == d.matched) {
    d.counted = t;
    return true;
  }
  // A reader came or went (the agent restarted, say): its new reader may not be in step yet.
  d.ask_again(options_.first_resend);
  due_by(t);
  return false;
}

void DdsDispatcher::open_direct(const std::string& agent, const std::string& version) {
  if (!options_.direct_calls || direct_.count(agent)) return;
  Direct d;
  d.writer = bus_.call_writer_to(agent);
  if (!d.writer) return;  // an id that cannot name a channel: the fleet's calls only
  if (options_.batch_calls && bus::reads_call_batches(version)) d.batch = bus_.batch_writer_to(agent);
  d.ask_again(options_.first_resend);
  due_by(d.next_ping);
  direct_.emplace(agent, std::move(d));
}

void DdsDispatcher::ping_directs(Clock::time_point t) {
  for (auto& [id, d] : direct_) {
    if (d.ready || t < d.next_ping) continue;
    const int matched = d.matched_readers();
    if (matched == 0) {
      d.next_ping = t + options_.first_resend;  // not matched yet: look again soon
      continue;
    }
    d.next_ping = t + d.ping_every;
    d.ping_every = std::min(d.ping_every * 2, std::chrono::milliseconds(1000));
    d.pinged_matched = matched;  // an answer vouches for these readers, not for ones matched later
    bus::Call ping;
    ping.run_id = options_.run_id;
    ping.step_id = -1;
    ping.call_id = direct_ping_ + id;
    ping.kind = bus::CallKind::call_for_bids;
    ping.target_agent = id;
    write_direct(d, ping);
  }
}

void DdsDispatcher::write_direct(Direct& d, const bus::Call& c) {
  if (!d.batch) {
    d.writer->write(c);
    return;
  }
  bus::validate(c);  // a bad call is refused where it is made, as a single write would
  d.queued.push_back(c);
  batches_due_ = true;
}

void DdsDispatcher::flush_calls() {
  if (!batches_due_) return;
  batches_due_ = false;
  std::string failed;
  for (auto& [id, d] : direct_) {
    if (d.queued.empty()) continue;
    std::vector<bus::Call> calls;
    calls.swap(d.queued);  // taken out first: nothing stays queued for a later run
    bus::CallBatch b;
    b.run_id = options_.run_id;
    b.target_agent = id;
    try {
      for (std::size_t i = 0; i < calls.size(); i += bus::kBatchMax) {
        const auto end = std::min(calls.size(), i + bus::kBatchMax);
        b.calls.assign(calls.begin() + static_cast<std::ptrdiff_t>(i), calls.begin() + static_cast<std::ptrdiff_t>(end));
        d.batch->write(b);
      }
    } catch (const std::exception& e) {
      if (failed.empty()) failed = id + ": " + e.what();  // the others still go
    }
  }
  if (!failed.empty()) throw bus::BusError("calls to " + failed);
}

}  // namespace parex::dispatch

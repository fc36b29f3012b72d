// The DDS dispatcher's life and event loop: its readers and writers, the inbox DDS callbacks
// fill, the plan clock, runs begun and reset, agents seen and lost, and wait().
#include "parex/dispatch/dds_dispatcher.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>

#include "dispatch_internal.hpp"
#include "parex/dispatch/plan_run.hpp"

namespace parex::dispatch {

namespace {

// PENDING samples written in one pass of wait() with nothing else to handle.
constexpr int kAnnounceAtOnce = 50;
// wait() wakes at least this often (an interruption, timers and idle work are looked at then).
constexpr auto kWakeAtLeastEvery = std::chrono::milliseconds(50);

}  // namespace

DdsDispatcher::DdsDispatcher(bus::Bus& bus, DispatchOptions options)
    : bus_(bus),
      options_(std::move(options)),
      policy_(agents_, options_, [this] { return now(); }, [this](const std::string& agent) { return direct_ready(agent); }) {
  t0_ = Clock::now();
  calls_ = bus_.writer<bus::Call>();
  static std::atomic<int> dispatchers{0};
  direct_ping_ = "direct-" + std::to_string(::getpid()) + "-" + std::to_string(++dispatchers) + "-";
  status_ = std::make_unique<bus::RotatingWriter<bus::ActionStatus>>(bus_, bus_.options().keep_runs,
                                                                     [](const bus::ActionStatus& s) { return s.run_id; });
  bid_reader_ = bus_.reader<bus::Bid>({[this](const bus::Bid& b) { enqueue(b); }, {}});
  bid_batch_reader_ = bus_.reader<bus::BidBatch>({[this](const bus::BidBatch& batch) {
                                                    {
                                                      std::lock_guard lock(inbox_mutex_);
                                                      for (const auto& b : batch.bids)
                                                        inbox_.push_back(bus::Bid{batch.run_id, b.step_id, b.call_id, batch.agent_id, b.cost});
                                                    }
                                                    inbox_cv_.notify_one();
                                                  },
                                                  {}});
  // Made again now and then (Fast DDS readers keep every run's instances otherwise); the
  // repeats that brings are stale or not forward, and on_status drops them.
  status_reader_ = std::make_unique<bus::RotatingReader<bus::ActionStatus>>(
      bus_, bus_.options().keep_runs, [](const bus::ActionStatus& s) { return s.run_id; },
      // Not its own samples (PENDING, BIDDING, awards, ends written again): they say nothing of
      // the agents, and read back they cost a delivery and a pass each.
      bus::ReaderHandlers<bus::ActionStatus>{[this](const bus::ActionStatus& s) { enqueue(s); }, {}, true});
  agent_reader_ = bus_.reader<bus::AgentInfo>({[this](const bus::AgentInfo& a) { enqueue(AgentSeen{a}); },
                                               [this](const bus::AgentInfo& a) { enqueue(AgentLost{a.agent_id}); }});
}

DdsDispatcher::~DdsDispatcher() {
  // Readers first: no callback may run into a half-destroyed dispatcher.
  agent_reader_.reset();
  status_reader_.reset();
  bid_batch_reader_.reset();
  bid_reader_.reset();
  try {
    flush_calls();  // what is queued still goes
  } catch (const std::exception& e) {
    spdlog::warn("calls not written at the end: {}", e.what());
  }
}

void DdsDispatcher::enqueue(Item item) {
  {
    std::lock_guard lock(inbox_mutex_);
    inbox_.push_back(std::move(item));
  }
  inbox_cv_.notify_one();
}

std::string DdsDispatcher::new_call_id() {
  return options_.run_id.substr(0, 8) + "-" + std::to_string(++call_counter_);
}

void DdsDispatcher::interrupt(const std::string& why, bool hand_over) {
  {
    std::lock_guard lock(inbox_mutex_);
    if (interrupted_ && !hand_over_) return;  // a stop already asked for stays one
    interrupted_ = why;
    hand_over_ = hand_over;
  }
  inbox_cv_.notify_one();
}

double DdsDispatcher::now() const {
  return std::chrono::duration<double>(Clock::now() - t0_).count() / options_.time_scale;
}

void DdsDispatcher::wake_at(double t) {
  if (t > now()) timers_.insert(t);
}

std::vector<AgentView> DdsDispatcher::agents() const {
  std::vector<AgentView> out;
  out.reserve(agents_.size());
  for (const auto& [id, a] : agents_) out.push_back(a);
  return out;
}

bool DdsDispatcher::wait_for_agents(int count, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  ping_call_ = "ping-" + options_.run_id.substr(0, 8);
  auto answered = [&] {
    // Ready: its calls reach us both ways (it answered a ping) and we know what it can do.
    return static_cast<int>(std::count_if(agents_.begin(), agents_.end(), [](const auto& a) {
      return a.second.alive && a.second.answered_ping && !a.second.capabilities.empty();
    }));
  };
  auto next_ping = Clock::now();
  while (answered() < count) {
    if (Clock::now() >= deadline) return false;
    if (Clock::now() >= next_ping) {
      bus::Call ping;
      ping.run_id = options_.run_id;
      ping.step_id = -1;
      ping.call_id = ping_call_;
      ping.kind = bus::CallKind::call_for_bids;
      calls_->write(ping);
      next_ping = Clock::now() + std::chrono::milliseconds(200);
    }
    ping_directs(Clock::now());
    if (!process_until(std::min(next_ping, deadline))) return false;
  }
  // Their channels too, for a moment: until then calls to them go to the whole fleet (and an
  // agent that reads no channel never answers there).
  const auto channels_by = std::min(deadline, Clock::now() + std::chrono::milliseconds(500));
  auto channels_ready = [&] {
    return std::all_of(agents_.begin(), agents_.end(), [&](const auto& a) {
      auto d = direct_.find(a.first);
      return !a.second.alive || !a.second.answered_ping || d == direct_.end() || d->second.ready || d->second.matched_readers() == 0;
    });
  };
  while (!channels_ready() && Clock::now() < channels_by) {
    ping_directs(Clock::now());
    if (!process_until(std::min(next_deadline(channels_by), channels_by))) return false;
  }
  return true;
}

int DdsDispatcher::settle_discovery(std::chrono::milliseconds quiet, std::chrono::milliseconds limit) {
  const auto deadline = Clock::now() + limit;
  auto last_new = Clock::now();
  std::size_t known = agents_.size();
  // Until the first agent shows (cross-vendor discovery can take a second), then until none
  // new has appeared for `quiet`.
  while (Clock::now() < deadline && (known == 0 || Clock::now() - last_new < quiet)) {
    if (!process_until(known == 0 ? deadline : std::min(deadline, last_new + quiet))) break;
    if (agents_.size() != known) {
      known = agents_.size();
      last_new = Clock::now();
    }
  }
  int live = 0;
  for (const auto& [id, a] : agents_) live += a.alive && !a.capabilities.empty();
  if (live == 0) return 0;
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  wait_for_agents(live, std::max(left, std::chrono::milliseconds(0)));
  int answered = 0;
  for (const auto& [id, a] : agents_) answered += a.alive && a.answered_ping && !a.capabilities.empty();
  return answered;
}

std::map<int, bus::ActionStatus> DdsDispatcher::agent_reports(std::chrono::milliseconds listen) {
  const auto until = Clock::now() + listen;
  while (Clock::now() < until && process_until(until)) {
  }
  return reports_;
}

void DdsDispatcher::adopt(const bt::StepCall& call, const std::string& call_id, const std::string& agent) {
  Assignment a;
  a.call = call;
  a.call_id = call_id;
  a.agent = agent;
  a.acknowledged = true;
  a.last = bus::ActionState::running;
  a.last_heard = Clock::now();
  record(std::move(a));
}

void DdsDispatcher::begin(int steps, bool announce, std::vector<std::vector<int>> after, std::vector<std::string> texts) {
  t0_ = Clock::now();
  policy_.begin(steps, std::move(after));
  texts_ = std::move(texts);
  announce_next_ = 0;
  announce_end_ = announce ? std::max(0, steps) : 0;
}

void DdsDispatcher::announce_pending(int most) {
  for (int written = 0; announce_next_ < announce_end_ && written < most; ++announce_next_) {
    const int s = announce_next_;
    // Called for bids (BIDDING, or assigned without an auction) before its turn: past PENDING.
    if (policy_.was_called(s) || assigned_.count(s)) continue;
    write_status(s, bus::ActionState::pending, "", "");
    ++written;
  }
}

bool DdsDispatcher::process_until(Clock::time_point until) {
  flush_calls();  // what this pass wrote goes before the dispatcher waits
  std::deque<Item> items;
  {
    std::unique_lock lock(inbox_mutex_);
    inbox_cv_.wait_until(lock, until, [&] { return !inbox_.empty() || interrupted_.has_value(); });
    if (interrupted_) return false;
    items.swap(inbox_);
  }
  for (const auto& i : items) process(i);
  return true;
}

void DdsDispatcher::drain() {
  std::deque<Item> items;
  {
    std::lock_guard lock(inbox_mutex_);
    items.swap(inbox_);
  }
  for (const auto& i : items) process(i);
  award_closed();
  release_prepared();
  announce_pending(announce_end_);
  flush_calls();
}

bool DdsDispatcher::reserved(int step) const {
  auto it = assigned_.find(step);
  return it != assigned_.end() && it->second.reserved && it->second.acknowledged && !it->second.finished;
}

bool DdsDispatcher::can_hand_over(int step) const {
  auto it = assigned_.find(step);
  if (it == assigned_.end()) return false;
  const Assignment& a = it->second;
  return a.finished ? a.last == bus::ActionState::succeeded : a.started || !a.reserved;
}

void DdsDispatcher::reset(DispatchOptions options, const std::vector<std::pair<int, int>>& adopt) {
  drain();
  // The steps the next run adopts, as their agents know them.
  std::vector<Assignment> kept;
  for (const auto& [from, to] : adopt) {
    auto it = assigned_.find(from);
    if (it == assigned_.end()) continue;  // (no agent had it: the runtime waits in vain, and says so)
    Assignment a = it->second;
    if (a.wire_run.empty()) {
      a.wire_run = options_.run_id;
      a.wire_step = from;
    }
    a.call.step = to;
    a.reserved = false;
    kept.push_back(std::move(a));
    policy_.forget(from);
    live_.erase(from);
    assigned_.erase(it);
  }
  cancel_reservations();  // under the last run's id
  for (auto& [id, d] : direct_) d.queued.clear();  // written by now; nothing of this run goes later
  batches_due_ = false;
  options_ = std::move(options);
  windows_.clear();
  closed_.clear();
  late_bidders_.clear();
  lost_since_.clear();
  prepared_.clear();
  assigned_.clear();
  live_.clear();
  policy_.reset();
  timers_.clear();
  ready_.clear();
  reports_.clear();
  ended_.clear();
  texts_.clear();
  call_counter_ = 0;
  // The bus was renewed since the last run (Bus::renew): each channel's writer is new to its
  // agent's reader, however many readers it matches.
  if (const int r = bus_.renewals(); r != renewals_) {
    renewals_ = r;
    for (auto& [id, d] : direct_) d.ask_again(options_.first_resend);
  }
  taken_over_.clear();
  for (Assignment& a : kept) {
    const int step = a.call.step;
    taken_over_[{a.wire_run, a.wire_step}] = step;
    a.last_heard = Clock::now();
    // Ended while the replan was being made: said again, in the next run.
    if (a.finished && a.last == bus::ActionState::succeeded) {
      emit({bt::StepEvent::Kind::done, step, 0.0, a.agent, 1.0, "", -1.0});
    } else if (a.finished) {
      emit({bt::StepEvent::Kind::failed, step, 0.0, a.agent, 0.0,
            a.last == bus::ActionState::failed ? "its agent reported it failed while the run was replanned"
                                               : "its agent ended it or was lost while the run was replanned"});
    }
    record(std::move(a));
  }
  soonest_ = Clock::now();
  std::lock_guard lock(inbox_mutex_);
  interrupted_.reset();
  hand_over_ = false;
}

void DdsDispatcher::write_status(int step, bus::ActionState state, const std::string& call_id, const std::string& agent,
                                 const std::string& message) {
  bus::ActionStatus s;
  s.run_id = options_.run_id;
  s.step_id = step;
  s.call_id = call_id;
  s.state = state;
  s.agent_id = agent;
  s.start_time = wall_seconds();
  s.message = message;
  if (step >= 0 && static_cast<std::size_t>(step) < texts_.size()) s.action = texts_[static_cast<std::size_t>(step)];
  status_->write(s);
}

void DdsDispatcher::process(const Item& item) {
  if (const auto* b = std::get_if<bus::Bid>(&item)) {
    on_bid(*b);
  } else if (const auto* s = std::get_if<bus::ActionStatus>(&item)) {
    on_status(*s);
  } else if (const auto* seen = std::get_if<AgentSeen>(&item)) {
    auto& a = agents_[seen->info.agent_id];
    a.id = seen->info.agent_id;
    a.capabilities = seen->info.capabilities;
    a.state = seen->info.state;
    a.concurrency = std::max(1, static_cast<int>(seen->info.concurrency));
    if (a.parex_version != seen->info.parex_version) {
      a.parex_version = seen->info.parex_version;
      if (const auto warning = bus::version_mismatch("agent " + a.id, a.parex_version); !warning.empty()) spdlog::warn("{}", warning);
    }
    const bool back = !a.alive;
    a.alive = true;
    if (seen->info.state != bus::AgentState::offline) lost_since_.erase(a.id);  // there again: its steps stay
    if (auto d = direct_.find(a.id); d != direct_.end() && (back || seen->info.state == bus::AgentState::offline)) {
      d->second.ask_again(options_.first_resend);  // a restarted agent's reader may not be in step yet
      due_by(d->second.next_ping);
    }
    if (seen->info.state != bus::AgentState::offline && !a.capabilities.empty()) open_direct(a.id, a.parex_version);
  } else if (const auto* lost = std::get_if<AgentLost>(&item)) {
    auto it = agents_.find(lost->id);
    if (it != agents_.end()) it->second.alive = false;
    if (auto d = direct_.find(lost->id); d != direct_.end()) {
      d->second.ask_again(options_.first_resend);  // when it is back
      due_by(d->second.next_ping);
    }
    // Its steps are given up after a grace, unless it is there again meanwhile: an agent that
    // renews its bus (Bus::renew) is lost for a moment and then seen again, and still has them.
    if (policy_.work_of(lost->id)) {
      // Within half the silence: a loss DDS reports on time is still the reason given.
      const auto [l, inserted] = lost_since_.try_emplace(lost->id, Clock::now() + std::min(options_.loss_grace, options_.silence / 2));
      due_by(l->second);
    }
    // it will not answer open calls
    for (auto& [id, w] : windows_) w.expected.erase(lost->id);
  }
}

void DdsDispatcher::emit(bt::StepEvent e) { ready_.push_back(std::move(e)); }

std::optional<bt::StepEvent> DdsDispatcher::wait() {
  // What the runtime's last event made (the starts and calls of one happening) goes now, not
  // after every event queued behind it: batching must not delay a start.
  flush_calls();
  auto quiet_since = Clock::now();
  for (;;) {
    if (Clock::now() - quiet_since > std::chrono::seconds(30)) {
      // Every wait here is bounded (bid windows, acknowledgements, silence): say what it is on.
      spdlog::warn("no step has moved for 30 s; waiting on: {}", describe_outstanding());
      quiet_since = Clock::now();
    }
    {
      std::lock_guard lock(inbox_mutex_);
      if (interrupted_) {
        std::string why = *interrupted_;
        interrupted_.reset();
        const auto kind = hand_over_ ? bt::StepEvent::Kind::handover : bt::StepEvent::Kind::abort;
        hand_over_ = false;
        return bt::StepEvent{kind, -1, now(), "", 0, why};
      }
    }
    check_deadlines();
    release_prepared();
    flush_calls();  // the awards and resends just made go before PENDING samples and publications
    if (!ready_.empty()) {
      bt::StepEvent e = std::move(ready_.front());
      ready_.pop_front();
      return e;
    }
    while (!timers_.empty() && *timers_.begin() <= now()) {
      const double t = *timers_.begin();
      timers_.erase(timers_.begin());
      return bt::StepEvent{bt::StepEvent::Kind::timer, -1, t, "", 0, ""};
    }
    if (!outstanding() && timers_.empty()) return std::nullopt;
    bool idle = false;
    {
      std::lock_guard lock(inbox_mutex_);
      idle = inbox_.empty();
    }
    if (idle) announce_pending(kAnnounceAtOnce);
    if (idle && on_idle) on_idle();
    // Not before the next scan: a deadline that passed meanwhile is handled there.
    auto deadline = std::max(std::min(soonest_, Clock::now() + kWakeAtLeastEvery), next_scan_);
    if (idle && announce_next_ < announce_end_) deadline = Clock::now();  // more to announce: only look for events
    if (!timers_.empty()) {
      const auto at = t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(*timers_.begin() * options_.time_scale));
      deadline = std::min(deadline, at);
    }
    process_until(deadline);  // an interruption is answered at the top
  }
}

}  // namespace parex::dispatch

// Bidding, assignment and status tracking over the bus; the plan clock in wall time.
#include "parex/dispatch/dds_dispatcher.hpp"
#include "parex/dispatch/plan_run.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

namespace parex::dispatch {

namespace {

using Clock = std::chrono::steady_clock;

std::string describe(const bt::StepCall& c) {
  std::string s = "(" + c.action;
  for (const auto& a : c.args) s += " " + a;
  return s + ")";
}

constexpr double kSame = 1e-9;  // plan seconds: costs and times this close are equal
constexpr std::size_t kFewestBidders = 2;  // asked on a step many can do, however busy the fleet
// Auctions ahead wait for the auctions of steps that start now opened within this many first
// re-send periods (20 ms by default: 100 ms; a plan's first layer is called within tens of ms).
constexpr int kHoldAheadResends = 5;
// award() asks others for a step whose bidders were all taken at most this many times over.
constexpr int kMostRounds = 4;
// A channel's readers are counted again after this (direct_ready).
constexpr auto kRecountReaders = std::chrono::milliseconds(10);
// PENDING samples written in one pass of wait() with nothing else to handle.
constexpr int kAnnounceAtOnce = 50;
// wait() looks at the deadlines at least this often, should one have been set without due_by.
constexpr auto kWakeAtLeastEvery = std::chrono::milliseconds(50);

// Ids in natural order: "a2" before "a10" (a tie between equal offers must not favour the
// agents whose ids sort first as strings).
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t iz = i, jz = j;  // skip leading zeros
      while (iz + 1 < ie && a[iz] == '0') ++iz;
      while (jz + 1 < je && b[jz] == '0') ++jz;
      if (ie - iz != je - jz) return ie - iz < je - jz;
      const int c = a.compare(iz, ie - iz, b, jz, je - jz);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;
}

}  // namespace

DdsDispatcher::DdsDispatcher(bus::Bus& bus, DispatchOptions options) : bus_(bus), options_(std::move(options)) {
  t0_ = Clock::now();
  calls_ = bus_.writer<bus::Call>();
  static std::atomic<int> dispatchers{0};
  direct_ping_ = "direct-" + std::to_string(::getpid()) + "-" + std::to_string(++dispatchers) + "-";
  status_ = std::make_unique<bus::RotatingWriter<bus::ActionStatus>>(bus_, bus_.options().keep_runs,
                                                                     [](const bus::ActionStatus& s) { return s.run_id; });
  bid_reader_ = bus_.reader<bus::Bid>({[this](const bus::Bid& b) { enqueue(b); }, {}});
  // Made again now and then (Fast DDS readers keep every run's instances otherwise); the
  // repeats that brings are stale or not forward, and on_status drops them.
  status_reader_ = std::make_unique<bus::RotatingReader<bus::ActionStatus>>(
      bus_, bus_.options().keep_runs, [](const bus::ActionStatus& s) { return s.run_id; },
      bus::ReaderHandlers<bus::ActionStatus>{[this](const bus::ActionStatus& s) { enqueue(s); }, {}});
  agent_reader_ = bus_.reader<bus::AgentInfo>({[this](const bus::AgentInfo& a) { enqueue(AgentSeen{a}); },
                                               [this](const bus::AgentInfo& a) { enqueue(AgentLost{a.agent_id}); }});
}

DdsDispatcher::~DdsDispatcher() {
  // Readers first: no callback may run into a half-destroyed dispatcher.
  agent_reader_.reset();
  status_reader_.reset();
  bid_reader_.reset();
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

void DdsDispatcher::interrupt(const std::string& why) {
  {
    std::lock_guard lock(inbox_mutex_);
    interrupted_ = why;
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
      return !a.second.alive || !a.second.answered_ping || d == direct_.end() || d->second.ready || d->second.writer->matched_readers() == 0;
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

void DdsDispatcher::begin(int steps, bool announce, std::vector<std::vector<int>> after) {
  t0_ = Clock::now();
  after_ = std::move(after);
  called_duration_.assign(static_cast<std::size_t>(std::max(0, steps)), -1.0);
  announce_next_ = 0;
  announce_end_ = announce ? std::max(0, steps) : 0;
}

void DdsDispatcher::announce_pending(int most) {
  for (int written = 0; announce_next_ < announce_end_ && written < most; ++announce_next_) {
    const int s = announce_next_;
    // Called for bids (BIDDING, or assigned without an auction) before its turn: past PENDING.
    if (called_duration_[static_cast<std::size_t>(s)] >= 0.0 || assigned_.count(s)) continue;
    write_status(s, bus::ActionState::pending, "", "");
    ++written;
  }
}

bool DdsDispatcher::process_until(Clock::time_point until) {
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
}

bool DdsDispatcher::reserved(int step) const {
  auto it = assigned_.find(step);
  return it != assigned_.end() && it->second.reserved && it->second.acknowledged && !it->second.finished;
}

void DdsDispatcher::reset(DispatchOptions options) {
  drain();
  cancel_reservations();  // under the last run's id
  options_ = std::move(options);
  windows_.clear();
  asked_.clear();
  closed_.clear();
  late_bidders_.clear();
  lost_since_.clear();
  prepared_.clear();
  called_duration_.clear();
  assigned_.clear();
  live_.clear();
  outstanding_.clear();
  timers_.clear();
  ready_.clear();
  reports_.clear();
  call_counter_ = 0;
  bid_round_ = 0.0;  // plan seconds: the time scale may differ
  // The bus was renewed since the last run (Bus::renew): each channel's writer is new to its
  // agent's reader, however many readers it matches.
  if (const int r = bus_.renewals(); r != renewals_) {
    renewals_ = r;
    for (auto& [id, d] : direct_) d.ask_again(options_.first_resend);
  }
  soonest_ = Clock::now();
  std::lock_guard lock(inbox_mutex_);
  interrupted_.reset();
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
  status_->write(s);
}

std::vector<std::string> DdsDispatcher::capable_live_agents(const bt::StepCall& call) const {
  std::vector<std::string> out;
  for (const auto& [id, a] : agents_) {
    if (!a.alive || a.state == bus::AgentState::offline) continue;
    for (const auto& c : a.capabilities) {
      if (bus::matches(c, call.action, call.args)) {
        out.push_back(id);
        break;
      }
    }
  }
  return out;
}

std::vector<std::string> DdsDispatcher::choose_bidders(const bt::StepCall& call, std::vector<std::string> capable, bool ahead, bool again) {
  const auto k = static_cast<std::size_t>(std::max(0, options_.max_bidders));
  const auto all_up_to = std::max(k, static_cast<std::size_t>(std::max(0, options_.ask_all_up_to)));
  if (k == 0 || (!again && capable.size() <= all_up_to)) return capable;
  std::vector<std::string> ready;
  for (const auto& id : capable) {
    if (direct_ready(id)) ready.push_back(id);
  }
  if (!again && ready.size() < k) return capable;  // the others' channels are not in step yet: ask the fleet
  // An agent fits when it would be free by the time the step can start: now, or (ahead) when
  // its predecessors are expected to end.
  const double enabled = ahead ? enabled_in(call.step) : 0.0;
  struct Rank {
    const std::string* id;
    bool before;  // it fits and runs one of the step's predecessors
    bool fits;
    int asked;    // open calls it is asked in (of those that ask a few)
    double free;  // fits: when its work before the step ends; does not: when the step could start,
                  // one duration later for each open call it is asked in (each may take it first)
  };
  std::vector<Rank> rank;
  rank.reserve(ready.size());
  std::size_t fresh = 0;  // agents that fit and are asked in no other open call
  for (const auto& id : ready) {
    const Slot slot = slot_for(id, ahead, enabled, call.expected_duration);
    const bool fits = slot.start <= enabled + kSame;
    const auto n = asked_.find(id);
    const int asked = n == asked_.end() ? 0 : n->second;
    const double free = fits ? slot.before : slot.start + asked * call.expected_duration;
    rank.push_back({&id, fits && runs_one_before(id, call.step), fits, asked, free});
    fresh += fits && asked == 0;
  }
  std::sort(rank.begin(), rank.end(), [](const Rank& ra, const Rank& rb) {
    if (ra.before != rb.before) return ra.before;
    if (ra.fits != rb.fits) return ra.fits;
    // Of those that fit, the one asked in fewer open calls, then the one free latest (it leaves
    // the ones free sooner to other steps); of the others, the one that could start first,
    // counting a duration for each open call it is asked in.
    // (Times compared exactly: a tolerance here would not be a strict weak order.)
    if (ra.fits && ra.asked != rb.asked) return ra.asked < rb.asked;
    if (ra.free != rb.free) return ra.fits ? ra.free > rb.free : ra.free < rb.free;
    if (ra.asked != rb.asked) return ra.asked < rb.asked;
    return natural_less(*ra.id, *rb.id);
  });
  // As many as fit and are free of other calls, between two and max_bidders: when a burst of
  // calls opens at once (a layer of a hundred interchangeable steps), each asks a few agents of
  // its own, not eight that every other call asks too. An award whose bidders were all taken
  // asks others (award()).
  const std::size_t n = std::min({rank.size(), k, std::max<std::size_t>(fresh, kFewestBidders)});
  std::vector<std::string> chosen;
  chosen.reserve(n);
  for (std::size_t i = 0; i < n; ++i) chosen.push_back(*rank[i].id);
  return chosen;
}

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

void DdsDispatcher::cancel_reservations() {
  prepared_.clear();
  const std::vector<int> live(live_.begin(), live_.end());  // finish() takes them out
  for (int step : live) {
    Assignment& a = assigned_.at(step);
    if (!a.reserved) continue;
    send(step, a, bus::CallKind::cancel);
    finish(step, a);
  }
  for (auto w = windows_.begin(); w != windows_.end();) w = w->second.reserve ? erase_window(w) : std::next(w);
}

void DdsDispatcher::uncount_asked(const BidWindow& w) {
  for (const auto& a : w.asked) {
    if (auto n = asked_.find(a); n != asked_.end() && --n->second <= 0) asked_.erase(n);
  }
}

std::map<std::string, DdsDispatcher::BidWindow>::iterator DdsDispatcher::erase_window(std::map<std::string, BidWindow>::iterator it) {
  uncount_asked(it->second);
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
  if (call.step >= 0 && static_cast<std::size_t>(call.step) < called_duration_.size()) {
    called_duration_[static_cast<std::size_t>(call.step)] = call.expected_duration;
  }
  const std::vector<std::string> capable = capable_live_agents(call);
  // One live agent can do it (a robot's own action), it has answered us and its channel is in
  // step: an auction would decide nothing, and it cost two messages and two status samples on
  // every step. It is assigned (or reserved) at once, as if the agent had bid the planned
  // duration. One that is gone never acknowledges: an assignment is sent again, then fails the
  // step, as any other; a reservation is sent again, then dropped (check_deadlines), and the
  // step is called for bids at its start.
  if (options_.assign_sole_agent && attempt == 0 && among.empty() && capable.size() == 1 && agents_.at(capable.front()).answered &&
      direct_ready(capable.front())) {
    w.bids[capable.front()] = Offer{call.expected_duration, Clock::now()};
    w.expected.insert(capable.front());
    award(w);
    return w.call_id;
  }
  const std::vector<std::string> asked =
      attempt > 0 ? capable : (among.empty() ? choose_bidders(call, capable, reserve) : choose_bidders(call, among, reserve, true));
  w.chosen = asked.size() < capable.size();
  w.expected.insert(asked.begin(), asked.end());
  if (w.chosen) {
    w.asked = asked;
    for (const auto& a : asked) ++asked_[a];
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
    direct_.at(a).writer->write(c);
  }
  return id;
}

double DdsDispatcher::left_of(const Assignment& a) const {
  double left = a.call.expected_duration;
  if (a.running_since) left -= std::chrono::duration<double>(Clock::now() - *a.running_since).count() / options_.time_scale;
  return std::max(0.0, left);
}

double DdsDispatcher::enabled_in(int step, int depth) const {
  double left = 0.0;
  if (step < 0 || static_cast<std::size_t>(step) >= after_.size()) return left;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    auto it = assigned_.find(p);
    if (it == assigned_.end()) {
      // Called for bids and not awarded yet: it starts about now (one never called is done,
      // from an earlier run that this one resumes, or not started, and then not waited on here).
      if (static_cast<std::size_t>(p) < called_duration_.size()) left = std::max(left, called_duration_[static_cast<std::size_t>(p)]);
      continue;
    }
    if (it->second.finished) continue;
    // A reservation ends its duration after its own predecessors (one level further: enough
    // to tell a step held for the next layer from one that starts now).
    const double own = it->second.reserved && depth > 0 ? enabled_in(p, depth - 1) : 0.0;
    left = std::max(left, own + left_of(it->second));
  }
  return left;
}

DdsDispatcher::Slot DdsDispatcher::slot_for(const std::string& agent, bool ahead, double enabled, double duration) const {
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return {enabled, 0.0};
  int concurrency = 1;
  if (auto ag = agents_.find(agent); ag != agents_.end()) concurrency = std::max(1, ag->second.concurrency);
  if (concurrency > 1) {
    const double backlog = known_backlog(agent, ahead);
    return {std::max(enabled, backlog), backlog};
  }
  // One slot. What runs (or is queued) comes first; each reservation then takes the slot from
  // when its own predecessors end (or when the slot frees, if later), in the order they are
  // enabled. Held, a reservation leaves the slot free before that: the step fits in a gap that
  // it can start in and end before the next reservation starts, or after the last one.
  double t = 0.0;
  std::vector<std::pair<double, double>> held;  // enabled in, duration
  for (int step : it->second) {
    const Assignment& a = assigned_.at(step);
    if (a.reserved) {
      held.emplace_back(enabled_in(step), left_of(a));
    } else {
      t += left_of(a);
    }
  }
  std::sort(held.begin(), held.end());
  double start = std::max(enabled, t);
  double before = t;  // the end of the agent's work just before `start`
  for (const auto& [e, d] : held) {
    const double from = std::max(t, e);
    if (start + duration <= from + kSame) break;  // fits before this reservation
    t = from + d;
    before = t;
    start = std::max(start, t);
  }
  return {start, before};
}

bool DdsDispatcher::runs_one_before(const std::string& agent, int step) const {
  if (step < 0 || static_cast<std::size_t>(step) >= after_.size()) return false;
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return false;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    if (it->second.count(p)) return true;
  }
  return false;
}

std::vector<std::string> DdsDispatcher::sooner_and_not_asked(const BidWindow& w, bool ahead, double enabled, double start) {
  const double by = std::max(kSame, 2.0 * bid_round_);
  std::vector<std::string> out;
  for (const auto& id : capable_live_agents(w.call)) {
    if (w.expected.count(id) || w.bids.count(id)) continue;
    if (direct_ready(id) && slot_for(id, ahead, enabled, w.call.expected_duration).start < start - by) out.push_back(id);
  }
  return out;
}

std::pair<int, int> DdsDispatcher::load(const std::string& agent) const {
  std::pair<int, int> l{0, 0};
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return l;
  for (int step : it->second) (assigned_.at(step).reserved ? l.second : l.first)++;
  return l;
}

void DdsDispatcher::finish(int step, Assignment& a) {
  a.finished = true;
  live_.erase(step);
  if (auto it = outstanding_.find(a.agent); it != outstanding_.end()) it->second.erase(step);
}

void DdsDispatcher::record(Assignment a) {
  const int step = a.call.step;
  if (auto old = assigned_.find(step); old != assigned_.end() && !old->second.finished) {
    // Two auctions for one step both awarded (one closed while the other was being opened):
    // the earlier winner is told to drop it, so no step runs twice.
    spdlog::warn("step {} was awarded twice ({} then {}): the first award is cancelled", step, old->second.agent, a.agent);
    send(step, old->second, bus::CallKind::cancel);
    finish(step, old->second);
  }
  if (!a.finished) {
    live_.insert(step);
    outstanding_[a.agent].insert(step);
    due_by(a.reserved ? std::min(a.ack_deadline, a.next_refresh) : a.ack_deadline);
  }
  assigned_[step] = std::move(a);
}

void DdsDispatcher::forget(std::map<int, Assignment>::iterator it) {
  live_.erase(it->first);
  assigned_.erase(it);
}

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

double DdsDispatcher::known_backlog(const std::string& agent, bool with_reserved) const {
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return 0.0;
  int concurrency = 1;
  if (auto ag = agents_.find(agent); ag != agents_.end()) concurrency = std::max(1, ag->second.concurrency);
  const auto [active, held] = load(agent);
  // While it has a free slot a new step starts at once.
  if (active + (with_reserved ? held : 0) < concurrency) return 0.0;
  double total = 0.0;
  for (int step : it->second) {
    const Assignment& a = assigned_.at(step);
    if (a.reserved && !with_reserved) continue;
    total += left_of(a);
  }
  return total / concurrency;
}

void DdsDispatcher::cancel(int step) {
  forget_prepared(step);
  auto it = assigned_.find(step);
  if (it == assigned_.end() || it->second.finished) {
    // still bidding: drop the window, nobody runs it
    for (auto w = windows_.begin(); w != windows_.end();) {
      w = w->second.call.step == step ? erase_window(w) : std::next(w);
    }
    return;
  }
  send(step, it->second, bus::CallKind::cancel);
  finish(step, it->second);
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
    const bool back = !a.alive;
    a.alive = true;
    if (seen->info.state != bus::AgentState::offline) lost_since_.erase(a.id);  // there again: its steps stay
    if (auto d = direct_.find(a.id); d != direct_.end() && (back || seen->info.state == bus::AgentState::offline)) {
      d->second.ask_again(options_.first_resend);  // a restarted agent's reader may not be in step yet
      due_by(d->second.next_ping);
    }
    if (seen->info.state != bus::AgentState::offline && !a.capabilities.empty()) open_direct(a.id);
  } else if (const auto* lost = std::get_if<AgentLost>(&item)) {
    auto it = agents_.find(lost->id);
    if (it != agents_.end()) it->second.alive = false;
    if (auto d = direct_.find(lost->id); d != direct_.end()) {
      d->second.ask_again(options_.first_resend);  // when it is back
      due_by(d->second.next_ping);
    }
    // Its steps are given up after a grace, unless it is there again meanwhile: an agent that
    // renews its bus (Bus::renew) is lost for a moment and then seen again, and still has them.
    if (auto o = outstanding_.find(lost->id); o != outstanding_.end() && !o->second.empty()) {
      // Within half the silence: a loss DDS reports on time is still the reason given.
      const auto [l, inserted] = lost_since_.try_emplace(lost->id, Clock::now() + std::min(options_.loss_grace, options_.silence / 2));
      due_by(l->second);
    }
    // it will not answer open calls
    for (auto& [id, w] : windows_) w.expected.erase(lost->id);
  }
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
    const auto o = outstanding_.find(id);
    if (o == outstanding_.end()) continue;
    const std::vector<int> steps(o->second.begin(), o->second.end());  // lose() takes them out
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
    bid_round_ = bid_round_ == 0.0 ? took : bid_round_ + (took - bid_round_) / 8.0;
  }
  it->second.bids[bid.agent_id] = Offer{bid.cost, Clock::now()};  // a repeat refreshes it
  if (auto ag = agents_.find(bid.agent_id); ag != agents_.end()) ag->second.answered = true;
  if (on_note) on_note({"bid", bid.step_id, bid.agent_id, bid.cost, now()});
  // Agents discovered since the call went out count too, and so does the bidder, whose
  // announcement may not have reached us yet (it answers: it is there, and it can).
  if (!it->second.chosen) {
    for (const auto& id : capable_live_agents(it->second.call)) it->second.expected.insert(id);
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
  uncount_asked(it->second);
  closed_.push_back(std::move(it->second));
  windows_.erase(it);
}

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

bus::Call DdsDispatcher::assignment_call(int step, const Assignment& a, bus::CallKind kind) const {
  bus::Call c;
  c.run_id = options_.run_id;
  c.step_id = step;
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
      it->second.writer->write(c);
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
  if (d.writer->matched_readers() == d.matched) {
    d.counted = t;
    return true;
  }
  // A reader came or went (the agent restarted, say): its new reader may not be in step yet.
  d.ask_again(options_.first_resend);
  due_by(t);
  return false;
}

void DdsDispatcher::open_direct(const std::string& agent) {
  if (!options_.direct_calls || direct_.count(agent)) return;
  Direct d;
  d.writer = bus_.call_writer_to(agent);
  if (!d.writer) return;  // an id that cannot name a channel: the fleet's calls only
  d.ask_again(options_.first_resend);
  due_by(d.next_ping);
  direct_.emplace(agent, std::move(d));
}

void DdsDispatcher::ping_directs(Clock::time_point t) {
  for (auto& [id, d] : direct_) {
    if (d.ready || t < d.next_ping) continue;
    const int matched = d.writer->matched_readers();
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
    d.writer->write(ping);
  }
}

void DdsDispatcher::on_status(const bus::ActionStatus& s) {
  if (s.run_id != options_.run_id) return;
  if (!s.agent_id.empty() && s.state >= bus::ActionState::assigned) {
    auto [r, inserted] = reports_.try_emplace(s.step_id, s);
    if (!inserted && static_cast<int>(s.state) > static_cast<int>(r->second.state)) r->second = s;
  }
  auto it = assigned_.find(s.step_id);
  // Not assigned (our own PENDING/BIDDING samples, or reports a resume reads): nothing to move.
  if (it == assigned_.end()) return;
  Assignment& a = it->second;
  // Only the assigned agent, on the assigned call, moves the step: anything else is a stray,
  // late or replayed sample.
  if (s.call_id != a.call_id || s.agent_id != a.agent) {
    if (!s.agent_id.empty() && s.agent_id != a.agent) {
      spdlog::warn("dropped a status sample for step {} from {} on call '{}': the step is assigned to {} on '{}'", s.step_id, s.agent_id,
                   s.call_id, a.agent, a.call_id);
    }
    return;
  }
  if (a.finished) return;
  // Our own award, read back (a participant's readers get its writers' samples): it says
  // nothing of the agent. Taken for an acknowledgement, a lost assignment was never sent again.
  if (s.state == bus::ActionState::assigned && s.message == bus::kAwarded) return;
  a.last_heard = Clock::now();  // progress reports and repeats count as signs of life
  lost_since_.erase(a.agent);   // ... and say it is there (reported lost: a renewal)
  if (a.started && s.state == bus::ActionState::assigned && s.message == bus::kReserved) return;  // from before the start
  if (!bus::is_forward(a.last, s.state) && !(s.state == bus::ActionState::assigned && !a.acknowledged)) return;
  if (s.state == bus::ActionState::assigned || s.state == bus::ActionState::running) {
    a.acknowledged = true;
    due_by(a.last_heard + options_.silence + std::chrono::milliseconds(1));  // its silence deadline from now on
  }
  if (s.state != bus::ActionState::assigned) a.last = s.state;
  switch (s.state) {
    case bus::ActionState::running:
      if (!a.running_since) a.running_since = Clock::now();
      emit({bt::StepEvent::Kind::started, s.step_id, now(), a.agent, s.progress, ""});
      break;
    case bus::ActionState::succeeded:
      finish(s.step_id, a);
      // The agent's own working time (wall seconds on its clock) in plan seconds.
      emit({bt::StepEvent::Kind::done, s.step_id, now(), a.agent, 1.0, "", std::max(0.0, s.work_time) / options_.time_scale});
      break;
    case bus::ActionState::failed:
      finish(s.step_id, a);
      emit({bt::StepEvent::Kind::failed, s.step_id, now(), a.agent, 0, s.message.empty() ? "the agent reported failure" : s.message});
      break;
    case bus::ActionState::cancelled:
      finish(s.step_id, a);
      if (a.reserved) {
        // The agent gave the reservation back: auction it again (ahead, as before).
        const bt::StepCall call = a.call;
        forget(it);
        call_for_bids(call, 0, true);
        break;
      }
      emit({bt::StepEvent::Kind::cancelled, s.step_id, now(), a.agent, 0, s.message});
      break;
    default: break;
  }
}

void DdsDispatcher::emit(bt::StepEvent e) { ready_.push_back(std::move(e)); }

void DdsDispatcher::check_deadlines() {
  const auto t = Clock::now();
  // The scan below walks every window, channel and assignment. In a burst (a layer of a wide
  // plan ending together: hundreds of events back to back) it ran once per event. Its
  // deadlines (resends from first_resend, 20 ms by default; acknowledgements and silences of
  // seconds) come at most a scan period late. Awards of the windows that closed are not
  // waited on.
  if (t < next_scan_) {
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
      for (const auto& a : capable_live_agents(w.call)) w.expected.insert(a);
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
        direct_.at(a).writer->write(c);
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

std::optional<bt::StepEvent> DdsDispatcher::wait() {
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
        return bt::StepEvent{bt::StepEvent::Kind::abort, -1, now(), "", 0, why};
      }
    }
    check_deadlines();
    release_prepared();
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

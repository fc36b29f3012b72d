// The agent's loop: calls in, bids and status out, performers polled on one thread.
#include "parex/agents/agent.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <thread>

namespace parex::agents {

namespace {

using Clock = std::chrono::steady_clock;

double wall_epoch() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

Agent::Agent(bus::Bus& bus, AgentOptions options, PerformerFactory factory)
    : bus_(bus), options_(std::move(options)), factory_(std::move(factory)) {
  info_ = bus_.writer<bus::AgentInfo>();
  bids_ = bus_.writer<bus::Bid>();
  bid_batches_ = bus_.writer<bus::BidBatch>();
  // Its reports of the newest keep_runs runs stay on parex/status (a resumed executor reads
  // them); older runs' leave with the writer generation that held them.
  status_ = std::make_unique<bus::RotatingWriter<bus::ActionStatus>>(bus_, bus_.options().keep_runs,
                                                                     [](const bus::ActionStatus& s) { return s.run_id; });
  // The fleet's calls, and those the executor addresses to this agent alone (its channel).
  calls_ = bus_.call_reader_for({[this](const bus::Call& c) {
                                   {
                                     std::lock_guard lock(mutex_);
                                     inbox_.push_back({c, false});
                                   }
                                   cv_.notify_one();
                                 },
                                 {}},
                                {options_.id},
                                // An executor of 0.3.0 or later writes our channel's calls in batches.
                                [this](const bus::CallBatch& b) {
                                  {
                                    std::lock_guard lock(mutex_);
                                    for (const auto& c : b.calls) inbox_.push_back({c, true});
                                  }
                                  cv_.notify_one();
                                });
  announce();
}

Agent::~Agent() {
  calls_.reset();
  // Say goodbye: the executor need not wait for the lease to expire.
  bus::AgentInfo info;
  info.agent_id = options_.id;
  info.capabilities = options_.capabilities;
  info.state = bus::AgentState::offline;
  info_->write(info);
  info_->wait_for_acks(std::chrono::milliseconds(500));
}

void Agent::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
}

void Agent::announce() {
  if (options_.announce_every.count() > 0 && announced_ != Clock::time_point{} && Clock::now() - announced_ < options_.announce_every) {
    announce_due_ = true;  // run() announces it at the end of the period
    return;
  }
  announce_now();
}

void Agent::announce_now() {
  announced_ = Clock::now();
  announce_due_ = false;
  bus::AgentInfo info;
  info.agent_id = options_.id;
  info.capabilities = options_.capabilities;
  const bool busy = !work_.empty();
  info.state = busy ? bus::AgentState::busy : bus::AgentState::idle;
  info.concurrency = options_.concurrency;
  if (busy) {
    info.run_id = work_.front().call.run_id;
    info.current_step = work_.front().call.step_id;
  }
  info_->write(info);
}

bool Agent::can(const bus::Call& c) const {
  for (const auto& cap : options_.capabilities) {
    if (bus::matches(cap, c.action, c.args)) return true;
  }
  return false;
}

double Agent::backlog() const {
  // Work held for later (reservations) is not ahead of a step that starts now: it may not
  // start before its own predecessors end. The executor, which knows when a call is for a
  // reservation, counts held work itself there.
  double total = 0.0;
  int active = 0;
  for (const auto& w : work_) {
    if (w.held) continue;
    ++active;
    if (w.running) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - w.started).count() / options_.time_scale;
      total += std::max(0.0, w.estimate - elapsed);
    } else {
      total += w.estimate;
    }
  }
  // With spare capacity a new step starts at once.
  if (active < options_.concurrency) return 0.0;
  return total / std::max(1, options_.concurrency);
}

void Agent::report(const Work& w, bus::ActionState state, double progress, const std::string& message, double work_time) {
  bus::ActionStatus s;
  s.run_id = w.call.run_id;
  s.step_id = w.call.step_id;
  s.call_id = w.call.call_id;
  s.state = state;
  s.agent_id = options_.id;
  s.progress = progress;
  s.start_time = wall_epoch();
  if (state == bus::ActionState::succeeded || state == bus::ActionState::failed || state == bus::ActionState::cancelled) {
    s.end_time = s.start_time;
  }
  s.work_time = work_time;
  s.action = bus::action_text(w.call);
  // A step held for later says so: a resumed executor must not take it for work under way.
  s.message = message.empty() && w.held && state == bus::ActionState::assigned ? bus::kReserved : message;
  status_->write(s);
}

bool Agent::started_and_cancelled(const bus::Call& c) const {
  if (!accepted_.count({c.run_id, c.step_id}) || finished_.count({c.run_id, c.step_id})) return false;
  return std::none_of(work_.begin(), work_.end(),
                      [&](const Work& w) { return w.call.run_id == c.run_id && w.call.step_id == c.step_id && !w.cancelling; });
}

void Agent::bid(const bus::Call& c) {
  bus::Bid b;
  b.run_id = c.run_id;
  b.step_id = c.step_id;
  b.call_id = c.call_id;
  b.agent_id = options_.id;
  if (c.step_id < 0) {
    b.cost = 0.0;  // a ping: the executor checks that calls reach us and our bids reach it
  } else {
    auto probe = factory_(c);
    b.cost = backlog() + probe->estimate(c);
  }
  if (answering_batch_) {
    batched_bids_.push_back(std::move(b));
    return;
  }
  bids_->write(b);
}

void Agent::flush_bids() {
  if (batched_bids_.empty()) return;
  // One BidBatch per run, in the order the calls came, even of one bid: the answer to a
  // channel's ping then shows the executor that this way back works too.
  std::vector<bus::Bid> bids;
  bids.swap(batched_bids_);
  std::vector<std::string> runs;
  for (const auto& b : bids)
    if (std::find(runs.begin(), runs.end(), b.run_id) == runs.end()) runs.push_back(b.run_id);
  for (const auto& run : runs) {
    bus::BidBatch batch;
    batch.run_id = run;
    batch.agent_id = options_.id;
    for (const auto& b : bids) {
      if (b.run_id != run) continue;
      batch.bids.push_back({b.step_id, b.call_id, b.cost});
      if (batch.bids.size() == bus::kBatchMax) {
        bid_batches_->write(batch);
        batch.bids.clear();
      }
    }
    if (!batch.bids.empty()) bid_batches_->write(batch);
  }
}

void Agent::remember_run(const std::string& run_id) {
  if (std::find(runs_.begin(), runs_.end(), run_id) != runs_.end()) return;
  runs_.push_back(run_id);
  ++runs_since_renewal_;
  if (runs_.size() <= bus_.options().keep_runs) return;
  // The oldest run is forgotten (what was accepted and how it ended), unless work of it is
  // still here: then it stays until a later run comes (never run a step twice).
  const std::string old = runs_.front();
  for (const auto& w : work_) {
    if (w.call.run_id == old) return;
  }
  runs_.pop_front();
  bus::erase_run(accepted_, old);
  bus::erase_run(finished_, old);
}

AgentMemory Agent::memory() const {
  return {runs_.size(), accepted_.size(), finished_.size(), status_->groups(), bus_.renewals()};
}

void Agent::accept(const bus::Call& c) {
  remember_run(c.run_id);
  if (!accepted_.insert({c.run_id, c.step_id}).second) {
    // Already ours: a duplicated or replayed assignment, or a new call for a step we took
    // before (the executor lost us for a while and called again). Never run it twice: report
    // under the call the executor now waits on.
    for (auto& w : work_) {
      if (w.call.run_id == c.run_id && w.call.step_id == c.step_id && !w.cancelling) {
        w.call.call_id = c.call_id;
        if (c.kind == bus::CallKind::reserve && w.held) w.held_until = Clock::now() + options_.hold_timeout;  // renewed
        if (c.kind != bus::CallKind::reserve) w.held = false;
        report(w, w.running ? bus::ActionState::running : bus::ActionState::assigned, 0.0);
        return;
      }
    }
    Work done;
    done.call = c;
    if (auto f = finished_.find({c.run_id, c.step_id}); f != finished_.end()) {
      report(done, f->second.succeeded ? bus::ActionState::succeeded : bus::ActionState::failed, 1.0, f->second.message,
             f->second.work_time.value_or(0.0) * options_.time_scale);
    } else {
      // Started here, then cancelled by the executor: said at once, not left unanswered.
      report(done, bus::ActionState::failed, 0.0, "step " + std::to_string(c.step_id) + " was started here and cancelled; it is not run twice");
    }
    return;
  }
  Work w;
  w.call = c;
  try {
    w.performer = factory_(c);
    w.estimate = w.performer->estimate(c);
  } catch (const std::exception& e) {
    report(w, bus::ActionState::failed, 0.0, std::string("the agent could not take the step: ") + e.what());
    return;
  }
  w.held = c.kind == bus::CallKind::reserve;
  w.held_until = Clock::now() + options_.hold_timeout;
  w.last_report = Clock::now();
  // Work that starts in this pass (a free slot, nothing queued before it) says RUNNING at once:
  // an ASSIGNED sample just ahead of it would only be one more for the executor to take in
  // while the performer starts (a command's fork/exec waits for a CPU on a small machine).
  int ahead = 0;
  for (const auto& other : work_) ahead += other.running || !other.held ? 1 : 0;
  const bool starts_now = !w.held && ahead < options_.concurrency;
  work_.push_back(std::move(w));
  if (!starts_now) report(work_.back(), bus::ActionState::assigned, 0.0);
}

void Agent::release(const bus::Call& c) {
  for (auto& w : work_) {
    if (w.call.run_id == c.run_id && w.call.step_id == c.step_id && w.call.call_id == c.call_id) {
      w.held = false;  // poll_work starts it as soon as there is capacity
      // The executor waits to hear of the start: RUNNING follows in this pass when a slot is
      // free; otherwise the step queues, and ASSIGNED says the start came.
      int running = 0;
      for (const auto& other : work_) running += other.running ? 1 : 0;
      if (!w.running && running >= options_.concurrency) report(w, bus::ActionState::assigned, 0.0);
      return;
    }
  }
  accept(c);  // the reservation never reached us, or was given back: the start call says it all
}

void Agent::begin(Work& w) {
  ++started_;
  w.running = true;
  w.started = Clock::now();
  try {
    w.performer->start(w.call);
  } catch (const std::exception& e) {
    w.failure = std::string("the performer could not start: ") + e.what();
  }
  report(w, bus::ActionState::running, 0.0);
  w.last_report = w.started;
  announce();
}

void Agent::start_queued() {
  int running = 0;
  for (auto& w : work_) running += w.running ? 1 : 0;
  for (auto& w : work_) {
    if (running >= options_.concurrency) break;
    if (!w.running && !w.held) {
      begin(w);
      ++running;
      if (options_.crash_after > 0 && started_ == options_.crash_after) {
        // Fault injection for tests: die in the middle of this action, as a crashed robot would.
        std::this_thread::sleep_for(std::chrono::duration<double>(w.estimate * options_.time_scale / 2));
        std::abort();
      }
    }
  }
}

void Agent::poll_work() {
  start_queued();
  const int completed_before = completed_;
  for (auto it = work_.begin(); it != work_.end();) {
    if (it->held && Clock::now() >= it->held_until) {
      // The executor stopped renewing it: give it back, and let it be won again later.
      report(*it, bus::ActionState::cancelled, 0.0, "reservation expired");
      accepted_.erase({it->call.run_id, it->call.step_id});
      it = work_.erase(it);
      announce();
      continue;
    }
    if (!it->running) {
      // queued behind other work: still say it is ours, so the executor knows we are alive
      if (Clock::now() - it->last_report >= options_.progress_period) {
        report(*it, bus::ActionState::assigned, 0.0);
        it->last_report = Clock::now();
      }
      ++it;
      continue;
    }
    if (it->cancelling) {
      // Cancelled while running: CANCELLED once the performer has stopped (its processes gone).
      if (it->performer->stopped()) {
        report(*it, bus::ActionState::cancelled, 0.0, "cancelled by the executor");
        it = work_.erase(it);
        announce();
      } else {
        ++it;
      }
      continue;
    }
    double progress = 0.0;
    std::optional<Outcome> outcome;
    if (it->failure) {
      outcome = Outcome{false, *it->failure, std::nullopt};
    } else {
      try {
        outcome = it->performer->poll(progress);
      } catch (const std::exception& e) {
        outcome = Outcome{false, std::string("the performer failed: ") + e.what(), std::nullopt};
      }
    }
    if (outcome) {
      const double worked = outcome->work_time ? *outcome->work_time * options_.time_scale
                                               : std::chrono::duration<double>(Clock::now() - it->started).count();
      // The outcome's message, or else the performer's last one: the step's last word.
      if (outcome->message.empty()) outcome->message = it->performer->message();
      report(*it, outcome->succeeded ? bus::ActionState::succeeded : bus::ActionState::failed, outcome->succeeded ? 1.0 : progress,
             outcome->message, worked);
      Outcome kept = *outcome;
      kept.work_time = worked / options_.time_scale;  // for a repeated final report
      if (std::find(runs_.begin(), runs_.end(), it->call.run_id) != runs_.end()) finished_[{it->call.run_id, it->call.step_id}] = kept;
      ++completed_;
      it = work_.erase(it);
      announce();
    } else {
      // Progress at the progress period; a new message sooner (a command's "message" line is
      // news), but not more often than a tenth of the period.
      const auto since = Clock::now() - it->last_report;
      std::string message = it->performer->message();
      if (since >= options_.progress_period || (message != it->last_message && since >= options_.progress_period / 10)) {
        report(*it, bus::ActionState::running, progress, message);
        it->last_report = Clock::now();
        it->last_message = std::move(message);
      }
      ++it;
    }
  }
  // What ended made room: the work queued behind it starts now, not at the next wake.
  if (completed_ != completed_before) start_queued();
}

void Agent::on_call(const bus::Call& c) {
  switch (c.kind) {
    case bus::CallKind::call_for_bids:
      // A step we started and the executor cancelled is not run again here: no bid for it.
      if (c.step_id < 0 || (can(c) && !started_and_cancelled(c))) bid(c);
      break;
    case bus::CallKind::assign:
    case bus::CallKind::reserve:
      if (c.target_agent == options_.id && can(c)) accept(c);
      break;
    case bus::CallKind::start:
      if (c.target_agent == options_.id && can(c)) release(c);
      break;
    case bus::CallKind::cancel:
      if (c.target_agent != options_.id) break;
      for (auto it = work_.begin(); it != work_.end(); ++it) {
        if (it->call.run_id == c.run_id && it->call.step_id == c.step_id && it->call.call_id == c.call_id && !it->cancelling) {
          if (it->running) {
            it->performer->cancel();
            if (!it->performer->stopped()) {  // reported CANCELLED by poll_work once it has
              it->cancelling = true;
              break;
            }
          }
          // Never started: it may be given to us again (a re-auction); started work never twice.
          if (!it->running) accepted_.erase({it->call.run_id, it->call.step_id});
          report(*it, bus::ActionState::cancelled, 0.0, "cancelled by the executor");
          work_.erase(it);
          announce();
          break;
        }
      }
      break;
  }
}

void Agent::run() {
  for (;;) {
    std::deque<Incoming> calls;
    // Sleep until a call arrives, some work may finish, or a progress report is due.
    auto until = Clock::now() + options_.idle_wake;
    if (announce_due_) until = std::min(until, announced_ + options_.announce_every);
    for (const auto& w : work_) {
      until = std::min(until, w.last_report + options_.progress_period);
      if (!w.running) continue;  // queued: it starts when running work ends (a wake below)
      const auto hint = w.cancelling ? std::nullopt : w.performer->next_change();  // stopping: looked at each poll period
      until = std::min(until, hint ? *hint : Clock::now() + options_.poll_period);
    }
    {
      std::unique_lock lock(mutex_);
      cv_.wait_until(lock, until, [&] { return stop_ || !inbox_.empty(); });
      if (stop_) return;
      calls.swap(inbox_);
    }
    for (const auto& c : calls) {
      answering_batch_ = c.batched;
      on_call(c.call);
    }
    answering_batch_ = false;
    flush_bids();
    poll_work();
    if (announce_due_ && Clock::now() >= announced_ + options_.announce_every) announce_now();
    renew_when_idle();
  }
}

void Agent::renew_when_idle() {
  if (options_.renew_every <= 0 || runs_since_renewal_ < options_.renew_every || !work_.empty()) return;
  {
    std::lock_guard lock(mutex_);
    if (!inbox_.empty()) return;  // a call came meanwhile: answer it first
  }
  runs_since_renewal_ = 0;
  bus_.renew();  // calls that come meanwhile are lost; the executor calls again
}

// --- the simulated robot ---------------------------------------------------------------------

namespace {

class SimulatedPerformer final : public Performer {
 public:
  SimulatedPerformer(const SimulatedWork& cfg, const bus::Call& call) : cfg_(cfg) {
    planned_ = call.expected_duration;
    if (cfg.estimate) {
      if (auto e = cfg.estimate(call)) planned_ = *e;
    }
    // The draw depends on the seed and the step only, like the in-process simulation.
    std::seed_seq seq{static_cast<std::uint64_t>(cfg.seed), static_cast<std::uint64_t>(call.step_id),
                      static_cast<std::uint64_t>(std::hash<std::string>{}(call.run_id))};
    std::mt19937_64 rng(seq);
    realised_ = planned_;
    if (cfg.durations == "paper" && planned_ > 0) {
      std::normal_distribution<double> normal(0.75 * planned_, 0.125 * planned_);
      realised_ = std::max(0.01, normal(rng));
    }
    std::uniform_real_distribution<double> u(0.0, 1.0);
    fails_ = u(rng) < cfg.fail_prob;
    for (const auto& c : cfg.fail_on) fails_ = fails_ || bus::matches(c, call.action, call.args);
  }
  double estimate(const bus::Call&) const override { return planned_; }
  void start(const bus::Call&) override { started_ = Clock::now(); }
  std::optional<Clock::time_point> next_change() const override {
    return started_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(realised_ * cfg_.time_scale));
  }
  std::optional<Outcome> poll(double& progress) override {
    const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count() / cfg_.time_scale;
    progress = realised_ > 0 ? std::min(1.0, elapsed / realised_) : 1.0;
    if (elapsed < realised_) return std::nullopt;
    if (fails_) return Outcome{false, "simulated failure", realised_};
    return Outcome{true, "", realised_};
  }
  void cancel() override {}

 private:
  SimulatedWork cfg_;
  double planned_ = 0.0;
  double realised_ = 0.0;
  bool fails_ = false;
  Clock::time_point started_;
};

}  // namespace

PerformerFactory simulated_performers(SimulatedWork work) {
  return [work](const bus::Call& call) { return std::make_unique<SimulatedPerformer>(work, call); };
}

}  // namespace parex::agents

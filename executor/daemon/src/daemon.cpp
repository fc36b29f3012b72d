// The serving executor: requests in, plan runs out. The queue, the replies and the slots
// belong to the thread in serve(); a slot's thread owns its run until it reports Finished; a
// checker thread owns a request from Received until it reports Checked.
#include "parex/daemon/daemon.hpp"

#include <fmt/core.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <variant>

#include "parex/bt/trace.hpp"
#include "parex/bus/recent.hpp"
#include "parex/dispatch/plan_run.hpp"

namespace parex::daemon {

namespace {

using Clock = std::chrono::steady_clock;

struct Received {
  bus::PlanRequest request;
  Clock::time_point at;
};
struct Checked {
  Received received;
  std::shared_ptr<CheckedRequest> result;
};
struct Finished {
  std::size_t slot;
};
// A slot's run was planned again (a step failed, or a new goal came): the request goes on under a new run id.
struct Continued {
  std::size_t slot;
  std::string run_id;
};
using Item = std::variant<Received, Checked, bus::RunControl, Finished, Continued>;

struct Job {
  std::string run_id;
  bus::PlanRequest request;
  CheckedRequest checked;
  Clock::time_point received;
  std::vector<std::string> replans;  // the runs that continue it (serve()'s thread updates them)
  const std::string& current() const { return replans.empty() ? run_id : replans.back(); }
  bool answers_to(const std::string& id) const { return id == run_id || std::find(replans.begin(), replans.end(), id) != replans.end(); }
};

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return std::string(buf).substr(0, bus::kIdMax);
}

}  // namespace

class Daemon::Impl {
 public:
  Impl(Daemon& owner, bus::Bus& bus, DaemonOptions options)
      : owner_(owner), bus_(bus), options_(std::move(options)), book_(bus.options().keep_runs), finished_(bus.options().keep_runs) {
    started_ = dispatch::wall_seconds();
    // The newest keep_runs runs (and replies) stay on the topics for late joiners; older ones go.
    const std::size_t keep = bus_.options().keep_runs;
    plans_ = std::make_unique<bus::RotatingWriter<bus::PlanStatus>>(bus_, keep, [](const bus::PlanStatus& p) { return p.run_id; });
    facts_ = std::make_unique<bus::RotatingWriter<bus::KnowledgeState>>(bus_, keep, [](const bus::KnowledgeState& k) { return k.run_id; });
    replies_writer_ = std::make_unique<bus::RotatingWriter<bus::RequestReply>>(bus_, keep, [](const bus::RequestReply& r) { return r.request_id; });
    info_ = bus_.writer<bus::DaemonInfo>();
    for (int i = 0; i < std::max(1, options_.max_runs); ++i) {
      auto slot = std::make_unique<Slot>();
      dispatch::DispatchOptions o = options_.dispatch;
      o.run_id = "idle-" + options_.name;
      slot->dispatcher = std::make_unique<dispatch::DdsDispatcher>(bus_, o);
      slots_.push_back(std::move(slot));
    }
    requests_ = bus_.reader<bus::PlanRequest>({[this](const bus::PlanRequest& r) { enqueue(Received{r, Clock::now()}); }, {}});
    controls_ = bus_.reader<bus::RunControl>({[this](const bus::RunControl& c) { enqueue(c); }, {}});
  }

  ~Impl() {
    controls_.reset();
    requests_.reset();
    stop_checkers();
    for (auto& s : slots_) {
      if (s->thread.joinable()) s->thread.join();
    }
  }

  DaemonMemory memory() const {
    return {book_.size(), finished_.size(), plans_->groups(), facts_->groups(), replies_writer_->groups(), bus_.renewals()};
  }

  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
  }

  void serve() {
    refuse_a_namesake();
    for (int i = 0; i < std::max(1, options_.check_threads); ++i) checkers_.emplace_back([this] { check_loop(); });
    publish_info();
    if (owner_.on_ready) owner_.on_ready();
    for (;;) {
      std::deque<Item> items;
      bool stopping = false;
      {
        std::unique_lock lock(mutex_);
        cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return !inbox_.empty() || stop_; });
        items.swap(inbox_);
        stopping = stop_;
      }
      for (auto& i : items) handle(std::move(i), stopping);
      if (stopping) break;
      check_deadlines();
      renew_when_idle();
      schedule();
      for (auto& s : slots_) {
        if (!s->job) s->dispatcher->drain();
      }
    }
    shutdown();
  }

 private:
  struct Slot {
    std::unique_ptr<dispatch::DdsDispatcher> dispatcher;
    std::thread thread;
    std::optional<Job> job;  // while a run occupies the slot
    std::atomic<bool> cancel{false};
    std::string cancel_reason;
    // A new goal asked for (parex-ctl goal), taken by the run's thread when the run hands over.
    std::mutex goal_mutex;
    std::optional<dispatch::GoalChange> goal;
    bool goals_closed = false;            // the request is ending: a goal now is refused
    std::atomic<bool> dispatching{false};  // its agents answered and its first step went out
    dispatch::PlanRunOutcome outcome;
    std::string early_failure;  // the run never started (agents missing)
    double first_dispatch_ms = -1;
  };

  // Two daemons of one name in a partition would both accept every request: run it twice.
  // A predecessor that crashed may still be announced for a moment (until its liveliness
  // lapses): that one is waited for, not refused.
  void refuse_a_namesake() {
    std::mutex m;
    std::condition_variable cv;
    std::optional<bus::DaemonInfo> other;
    bool gone = false;
    const std::string host = host_name();
    const auto pid = static_cast<std::int32_t>(getpid());
    auto mine = [&](const bus::DaemonInfo& d) { return d.name == options_.name && !(d.host == host && d.pid == pid); };
    auto reader = bus_.reader<bus::DaemonInfo>({[&](const bus::DaemonInfo& d) {
                                                  if (!mine(d)) return;
                                                  {
                                                    std::lock_guard lock(m);
                                                    other = d;
                                                    gone = false;
                                                  }
                                                  cv.notify_all();
                                                },
                                                [&](const bus::DaemonInfo& d) {
                                                  if (!mine(d)) return;
                                                  {
                                                    std::lock_guard lock(m);
                                                    gone = true;
                                                  }
                                                  cv.notify_all();
                                                }});
    std::unique_lock lock(m);
    cv.wait_for(lock, options_.name_check, [&] { return other.has_value(); });
    if (!other) return;
    // On this host, a pid that is no longer there is a daemon that died.
    const bool here = other->host == host;
    const bool dead_here = here && ::kill(other->pid, 0) != 0 && errno == ESRCH;
    if (here && !dead_here && !gone) {
      throw DaemonError(fmt::format("a daemon named '{}' already serves here (pid {} on {}): give this one another --name", options_.name,
                                    other->pid, other->host));
    }
    if (dead_here || gone) {
      log(fmt::format("the daemon named '{}' before this one (pid {} on {}) is gone: serving in its place", options_.name, other->pid, other->host));
      return;
    }
    log(fmt::format("a daemon named '{}' is announced (pid {} on {}): waiting up to {:.1f} s for its liveliness to lapse", options_.name,
                    other->pid, other->host, options_.namesake_wait.count() / 1000.0));
    if (cv.wait_for(lock, options_.namesake_wait, [&] { return gone; })) {
      log(fmt::format("the daemon named '{}' (pid {} on {}) is gone: serving in its place", options_.name, other->pid, other->host));
      return;
    }
    throw DaemonError(fmt::format("a daemon named '{}' already serves here (pid {} on {}): give this one another --name", options_.name,
                                  other->pid, other->host));
  }

  // On a checker thread: the slow part of a request (parse, ground, replay) away from serve().
  void check_loop() {
    for (;;) {
      Received r;
      {
        std::unique_lock lock(checks_mutex_);
        checks_cv_.wait(lock, [&] { return checks_stop_ || !checks_.empty(); });
        if (checks_stop_) return;
        r = std::move(checks_.front());
        checks_.pop_front();
      }
      auto result = std::make_shared<CheckedRequest>(check_request(r.request, options_.max_text, options_.plan_timeout));
      enqueue(Checked{std::move(r), std::move(result)});
    }
  }

  // Waits for the checks under way (each bounded by --max-text); returns those never begun.
  std::deque<Received> stop_checkers() {
    std::deque<Received> left;
    {
      std::lock_guard lock(checks_mutex_);
      checks_stop_ = true;
      left.swap(checks_);
    }
    checks_cv_.notify_all();
    for (auto& t : checkers_) t.join();
    checkers_.clear();
    return left;
  }

  void enqueue(Item item) {
    {
      std::lock_guard lock(mutex_);
      inbox_.push_back(std::move(item));
    }
    cv_.notify_one();
  }

  void log(const std::string& line) {
    if (owner_.on_log) owner_.on_log(line);
  }

  void reply(const std::string& request_id, bool accepted, const std::string& run_id, const std::string& message) {
    bus::RequestReply r{request_id, options_.name, accepted, run_id, message};
    book_.try_emplace(r.request_id, r);
    replies_writer_->write(r);
  }

  void publish_plan(const std::string& run_id, bus::PlanState state, int steps, const std::string& message) {
    bus::PlanStatus p;
    p.run_id = run_id;
    p.state = state;
    p.steps_total = steps;
    if (state != bus::PlanState::pending) p.end_time = dispatch::wall_seconds();
    p.message = message;
    plans_->write(p);
  }

  void publish_info() {
    bus::DaemonInfo d;
    d.name = options_.name;
    d.host = host_name();
    d.pid = static_cast<std::int32_t>(getpid());
    d.max_runs = static_cast<std::int32_t>(slots_.size());
    for (const auto& s : slots_) {
      if (s->job) d.running.push_back(s->job->current());
    }
    for (const auto& j : queue_) d.queued.push_back(j.run_id);
    d.runs_finished = runs_finished_;
    d.started = started_;
    info_->write(d);
  }

  void handle(Item item, bool stopping) {
    if (auto* r = std::get_if<Received>(&item)) {
      on_request(r->request, r->at, stopping);
    } else if (auto* c = std::get_if<Checked>(&item)) {
      on_checked(std::move(*c), stopping);
    } else if (auto* c = std::get_if<bus::RunControl>(&item)) {
      on_control(*c);
    } else if (auto* c = std::get_if<Continued>(&item)) {
      Slot& s = *slots_[c->slot];
      if (!s.job) return;
      log(fmt::format("run {} was planned again: it goes on as run {}", s.job->current(), c->run_id));
      finished_.try_emplace(s.job->current(), bus::PlanState::failed);
      s.job->replans.push_back(c->run_id);
      publish_info();
    } else {
      finish(std::get<Finished>(item).slot);
    }
  }

  void reject(const bus::PlanRequest& req, const std::string& why) {
    reply(req.request_id, false, "", why);
    log(fmt::format("rejected request {} from {}: {}", req.request_id, req.client, first_line(why)));
  }

  void on_request(const bus::PlanRequest& req, Clock::time_point at, bool stopping) {
    if (req.daemon != options_.name) return;  // addressed to another daemon of this partition
    if (const auto* earlier = book_.get(req.request_id)) {
      replies_writer_->write(*earlier);  // a repeat: the same answer, nothing run again
      return;
    }
    if (checking_.count(req.request_id)) return;  // a repeat of one being checked: its answer comes
    if (stopping) return reject(req, "daemon " + options_.name + " is stopping and takes no more requests");
    if (req.deadline > 0 && req.deadline <= dispatch::wall_seconds()) return reject(req, "the request's deadline passed before it arrived");
    checking_.insert(req.request_id);
    {
      std::lock_guard lock(checks_mutex_);
      checks_.push_back(Received{req, at});
    }
    checks_cv_.notify_one();
  }

  void on_checked(Checked c, bool stopping) {
    const bus::PlanRequest& req = c.received.request;
    checking_.erase(req.request_id);
    if (stopping) return reject(req, "daemon " + options_.name + " is stopping and takes no more requests");
    if (!c.result->error.empty()) return reject(req, c.result->error);
    Job job{bt::new_run_id(), req, std::move(*c.result), c.received.at, {}};
    const int steps = static_cast<int>(job.checked.loaded->ground.steps.size());
    const std::size_t ahead = queue_.size();
    const std::string planned = job.checked.planned;
    publish_plan(job.run_id, bus::PlanState::pending, steps, planned);
    reply(req.request_id, true, job.run_id, planned);
    log(fmt::format("accepted request {} from {}: run {}, {} steps{}{}", req.request_id, req.client, job.run_id, steps,
                    ahead ? fmt::format(" (queued behind {})", ahead) : "", planned.empty() ? "" : " (" + planned + ")"));
    queue_.push_back(std::move(job));
    publish_info();
  }

  void on_control(const bus::RunControl& c) {
    if (c.daemon != options_.name) return;
    if (const auto* earlier = book_.get(c.request_id)) {
      replies_writer_->write(*earlier);
      return;
    }
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->run_id != c.run_id) continue;
      publish_plan(c.run_id, bus::PlanState::cancelled, static_cast<int>(it->checked.loaded->ground.steps.size()),
                   "cancelled before it started (request " + c.request_id + ")");
      queue_.erase(it);
      finished_.try_emplace(c.run_id, bus::PlanState::cancelled);
      reply(c.request_id, true, c.run_id, "cancelled before it started");
      log(fmt::format("run {} CANCELLED before it started (request {})", c.run_id, c.request_id));
      publish_info();
      return;
    }
    if (c.command == bus::ControlCommand::goal) {
      on_goal(c);
      return;
    }
    for (auto& s : slots_) {
      if (!s->job || !s->job->answers_to(c.run_id)) continue;
      cancel_running(*s, "cancelled by request " + c.request_id + ": running steps cancelled");
      reply(c.request_id, true, c.run_id, "cancelling: running steps are being cancelled");
      log(fmt::format("cancelling run {} (request {})", c.run_id, c.request_id));
      return;
    }
    const bus::PlanState* done = finished_.get(c.run_id);
    reply(c.request_id, false, c.run_id,
          done ? fmt::format("run {} already ended {}", c.run_id, bus::to_string(*done))
                                  : fmt::format("daemon {} has no run {}", options_.name, c.run_id));
  }

  // A new goal for a running run: checked against its problem, then the run hands over to a
  // new plan for it from where the world is, the steps under way adopted.
  void on_goal(const bus::RunControl& c) {
    for (auto& s : slots_) {
      if (!s->job || !s->job->answers_to(c.run_id)) continue;
      if (c.run_id != s->job->current()) {
        reply(c.request_id, false, c.run_id, fmt::format("run {} was replanned: give the goal to run {}", c.run_id, s->job->current()));
        return;
      }
      const auto& job = *s->job;
      const std::string why =
          dispatch::goal_error(*job.checked.loaded, job.request.domain_name.empty() ? "domain.pddl" : job.request.domain_name, job.request.domain, c.text);
      if (!why.empty()) {
        reply(c.request_id, false, c.run_id, why);
        return;
      }
      if (s->cancel) {
        reply(c.request_id, false, c.run_id, fmt::format("run {} is being cancelled", c.run_id));
        return;
      }
      if (!s->dispatching) {
        reply(c.request_id, false, c.run_id, fmt::format("run {} is still waiting for its agents: give the goal once it runs", c.run_id));
        return;
      }
      {
        std::lock_guard lock(s->goal_mutex);
        if (s->goals_closed) {
          reply(c.request_id, false, c.run_id, fmt::format("run {} is ending: submit the new goal as a new request", c.run_id));
          return;
        }
        s->goal = dispatch::GoalChange{c.text, "request " + c.request_id};  // (a later goal replaces one not yet taken)
      }
      s->dispatcher->interrupt("a new goal from request " + c.request_id + ": replanning", true);
      reply(c.request_id, true, c.run_id, "replanning run " + c.run_id + " for the new goal");
      log(fmt::format("run {}: a new goal {} (request {})", c.run_id, c.text, c.request_id));
      return;
    }
    for (const auto& j : queue_) {
      if (j.run_id == c.run_id) {
        reply(c.request_id, false, c.run_id, fmt::format("run {} has not started: cancel it and submit the new goal", c.run_id));
        return;
      }
    }
    const bus::PlanState* done = finished_.get(c.run_id);
    reply(c.request_id, false, c.run_id,
          done ? fmt::format("run {} already ended {}", c.run_id, bus::to_string(*done))
               : fmt::format("daemon {} has no run {}", options_.name, c.run_id));
  }

  void cancel_running(Slot& s, const std::string& why) {
    if (s.cancel.exchange(true)) return;
    s.dispatcher->interrupt(why);
  }

  void check_deadlines() {
    const double now = dispatch::wall_seconds();
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->request.deadline > 0 && it->request.deadline <= now) {
        publish_plan(it->run_id, bus::PlanState::cancelled, static_cast<int>(it->checked.loaded->ground.steps.size()),
                     "the deadline passed before the run could start");
        finished_.try_emplace(it->run_id, bus::PlanState::cancelled);
        log(fmt::format("run {} CANCELLED: its deadline passed while queued", it->run_id));
        it = queue_.erase(it);
        publish_info();
      } else {
        ++it;
      }
    }
    for (auto& s : slots_) {
      if (s->job && s->job->request.deadline > 0 && s->job->request.deadline <= now) {
        cancel_running(*s, "the run's deadline passed: running steps cancelled");
      }
    }
  }

  void schedule() {
    if (renewal_due()) return;  // the runs under way end first, then the bus is renewed
    while (!queue_.empty()) {
      std::size_t running = 0;
      bool all_concurrent = true;
      std::optional<std::size_t> idle;
      for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (slots_[i]->job) {
          ++running;
          all_concurrent = all_concurrent && slots_[i]->job->request.concurrent;
        } else if (!idle) {
          idle = i;
        }
      }
      // First come, first served: the head of the queue waits for its turn, nothing overtakes it.
      const bool may = running == 0 || (idle && queue_.front().request.concurrent && all_concurrent);
      if (!may || !idle) return;
      start(*idle, std::move(queue_.front()));
      queue_.pop_front();
      publish_info();
    }
  }

  void start(std::size_t index, Job job) {
    Slot& s = *slots_[index];
    s.job = std::move(job);
    s.cancel = false;
    {
      std::lock_guard lock(s.goal_mutex);
      s.goal.reset();
      s.goals_closed = false;
    }
    s.dispatching = false;
    s.early_failure.clear();
    s.outcome = {};
    s.first_dispatch_ms = -1;
    dispatch::DispatchOptions o = options_.dispatch;
    o.run_id = s.job->run_id;
    o.time_scale = s.job->request.time_scale > 0 ? s.job->request.time_scale : options_.time_scale;
    s.dispatcher->reset(o);
    log(fmt::format("run {} started (request {})", s.job->run_id, s.job->request.request_id));
    s.thread = std::thread([this, &s, index] {
      try {
        run(s, index);
      } catch (const std::exception& e) {
        // A bus or trace error ends this run, never the daemon.
        s.early_failure = std::string("the daemon could not go on with the run: ") + e.what();
        publish_plan(s.job->run_id, bus::PlanState::failed, 0, s.early_failure);
      }
      enqueue(Finished{index});
    });
  }

  // On the slot's thread.
  void run(Slot& s, std::size_t index) {
    const Job& job = *s.job;
    std::ofstream trace;
    if (!options_.trace_dir.empty()) {
      trace.open(std::filesystem::path(options_.trace_dir) / (job.run_id + ".jsonl"));
      if (!trace) log(fmt::format("run {}: cannot write its trace in {}", job.run_id, options_.trace_dir));
    }
    const auto& loaded = *job.checked.loaded;
    const int steps = static_cast<int>(loaded.ground.steps.size());
    if (options_.wait_agents > 0 && !s.dispatcher->wait_for_agents(options_.wait_agents, options_.agent_timeout)) {
      s.early_failure = s.cancel ? "cancelled before it started"
                                 : fmt::format("fewer than {} agent(s) answered within {} ms", options_.wait_agents,
                                               options_.agent_timeout.count());
      publish_plan(job.run_id, s.cancel ? bus::PlanState::cancelled : bus::PlanState::failed, steps, s.early_failure);
      return;
    }
    dispatch::PlanRunSettings rs;
    rs.run_id = job.run_id;
    rs.run.mode = bt::parse_mode(job.request.mode.empty() ? "bt" : job.request.mode);
    rs.run.builder = job.request.builder.empty() ? "compact" : job.request.builder;
    rs.run.overrun = options_.overrun;
    rs.trace = trace.is_open() ? &trace : nullptr;
    rs.plans = plans_.get();
    rs.facts = facts_.get();
    rs.cancel_requested = &s.cancel;
    const Clock::time_point received = job.received;
    rs.on_first_dispatch = [&s, received] {
      s.first_dispatch_ms = std::chrono::duration<double, std::milli>(Clock::now() - received).count();
      s.dispatching = true;
    };
    dispatch::ReplanHooks hooks;
    hooks.on_note = [this, &job](const std::string& line) { log(fmt::format("request {}: {}", job.request.request_id, line)); };
    hooks.take_goal = [&s](bool close) -> std::optional<dispatch::GoalChange> {
      std::lock_guard lock(s.goal_mutex);
      std::optional<dispatch::GoalChange> g;
      g.swap(s.goal);
      if (!g && close) s.goals_closed = true;
      return g;
    };
    hooks.goal_pending = [&s]() {
      std::lock_guard lock(s.goal_mutex);
      return s.goal.has_value();
    };
    dispatch::DispatchOptions o = options_.dispatch;
    o.time_scale = job.request.time_scale > 0 ? job.request.time_scale : options_.time_scale;
    const int slot = static_cast<int>(index);
    hooks.on_new_run = [this, index, slot, &o](const std::string& next, const std::string&, const pddl::LoadedPlan&, const graph::PlanGraph& g) {
      enqueue(Continued{index, next});
      if (options_.on_run_start) options_.on_run_start(slot, g, o.time_scale);
    };
    if (options_.on_run_start) options_.on_run_start(slot, *job.checked.graph, o.time_scale);
    if (options_.on_steps) {
      rs.on_steps = [this, slot](const std::vector<bt::StepRecord>& steps, double now) { options_.on_steps(slot, steps, now); };
    }
    s.outcome = dispatch::run_with_replanning(*s.dispatcher, loaded, *job.checked.graph, rs, o, job.request.domain_name.empty() ? "domain.pddl" : job.request.domain_name,
                                              job.request.domain, options_.replan, hooks)
                    .outcome;
  }

  void finish(std::size_t index) {
    Slot& s = *slots_[index];
    if (s.thread.joinable()) s.thread.join();
    if (!s.job) return;
    const std::string run_id = s.job->current();
    bus::PlanState state = s.outcome.status.state;
    if (!s.early_failure.empty()) {
      state = s.cancel ? bus::PlanState::cancelled : bus::PlanState::failed;
      log(fmt::format("run {} {}: {}", run_id, bus::to_string(state), s.early_failure));
    } else {
      const auto& r = s.outcome.result;
      std::string line = fmt::format("run {} {}", run_id, bus::to_string(state));
      if (r.success) {
        line += fmt::format(": makespan {:.3f} plan s, ratio {:.4f}, overhead {:.3f} plan s", s.outcome.metrics.makespan,
                            s.outcome.metrics.ratio, s.outcome.metrics.overhead);
      }
      if (!r.success && !r.failure.empty()) line += ": " + first_line(r.failure);
      if (s.first_dispatch_ms >= 0) line += fmt::format("; first dispatch {:.1f} ms after the request arrived", s.first_dispatch_ms);
      log(line);
    }
    if (owner_.on_run_end) {
      RunReport report{s.job->run_id, s.job->replans, s.job->request.request_id, state,
                       s.early_failure.empty() ? s.outcome.result.failure : s.early_failure, s.outcome.metrics.makespan,
                       s.outcome.metrics.ratio, s.first_dispatch_ms};
      owner_.on_run_end(report);
    }
    finished_.try_emplace(run_id, state);
    ++runs_finished_;
    s.job.reset();
    publish_info();
  }

  // Every renew_every runs the bus is renewed (see DaemonOptions::renew_every): once due, no run
  // starts until those under way have ended. Requests are still checked meanwhile (off the bus);
  // one that arrives during the renewal itself is lost here, and its client writes it again.
  bool renewal_due() const {
    return options_.renew_every > 0 && bus_.options().renewable && runs_finished_ - renewed_at_ >= options_.renew_every;
  }
  void renew_when_idle() {
    if (!renewal_due()) return;
    for (const auto& s : slots_) {
      if (s->job) return;
    }
    renewed_at_ = runs_finished_;
    const auto t0 = Clock::now();
    if (!bus_.renew()) return;
    log(fmt::format("bus renewed after {} runs in {:.0f} ms: participant made again (Cyclone DDS frees the keys written only with it)",
                    runs_finished_, std::chrono::duration<double, std::milli>(Clock::now() - t0).count()));
  }

  void shutdown() {
    for (const auto& j : queue_) {
      publish_plan(j.run_id, bus::PlanState::cancelled, static_cast<int>(j.checked.loaded->ground.steps.size()),
                   "daemon " + options_.name + " stopped before the run started");
      log(fmt::format("run {} CANCELLED: the daemon stopped before it started", j.run_id));
    }
    queue_.clear();
    for (auto& s : slots_) {
      if (s->job) cancel_running(*s, "daemon " + options_.name + " stopping: running steps cancelled");
    }
    for (std::size_t i = 0; i < slots_.size(); ++i) finish(i);
    std::deque<Item> late;
    {
      std::lock_guard lock(mutex_);
      late.swap(inbox_);
    }
    for (auto& r : stop_checkers()) reject(r.request, "daemon " + options_.name + " is stopping and takes no more requests");
    {
      std::lock_guard lock(mutex_);
      for (auto& i : inbox_) late.push_back(std::move(i));  // what the checkers sent meanwhile
      inbox_.clear();
    }
    for (auto& i : late) {
      if (auto* r = std::get_if<Received>(&i)) on_request(r->request, r->at, true);
      if (auto* c = std::get_if<Checked>(&i)) on_checked(std::move(*c), true);
    }
    publish_info();
    // What was published last (final plan states, replies) reaches the readers before we go.
    plans_->wait_for_acks(std::chrono::seconds(2));
    replies_writer_->wait_for_acks(std::chrono::seconds(1));
    info_->wait_for_acks(std::chrono::seconds(1));
  }

  Daemon& owner_;
  bus::Bus& bus_;
  DaemonOptions options_;
  double started_ = 0;
  std::mutex mutex_;  // guards inbox_ and stop_, the only state DDS threads and slots touch
  std::condition_variable cv_;
  std::deque<Item> inbox_;
  bool stop_ = false;
  // Endpoints after the inbox their callbacks fill: destroyed first.
  std::unique_ptr<bus::RotatingWriter<bus::PlanStatus>> plans_;
  std::unique_ptr<bus::RotatingWriter<bus::KnowledgeState>> facts_;
  std::unique_ptr<bus::RotatingWriter<bus::RequestReply>> replies_writer_;
  std::unique_ptr<bus::Writer<bus::DaemonInfo>> info_;
  std::unique_ptr<bus::Reader<bus::PlanRequest>> requests_;
  std::unique_ptr<bus::Reader<bus::RunControl>> controls_;
  std::vector<std::unique_ptr<Slot>> slots_;

  std::deque<Job> queue_;
  std::set<std::string> checking_;  // request ids with the checkers
  std::mutex checks_mutex_;         // guards checks_ and checks_stop_ (serve() and the checkers)
  std::condition_variable checks_cv_;
  std::deque<Received> checks_;
  bool checks_stop_ = false;
  std::vector<std::thread> checkers_;
  // The replies given (a repeated request gets the same answer and is not run again) and how
  // the recent runs ended: the newest keep_runs of each.
  bus::RecentMap<std::string, bus::RequestReply> book_;
  bus::RecentMap<std::string, bus::PlanState> finished_;
  int runs_finished_ = 0;
  int renewed_at_ = 0;  // runs_finished_ at the last renewal
};

Daemon::Daemon(bus::Bus& bus, DaemonOptions options) : impl_(std::make_unique<Impl>(*this, bus, std::move(options))) {}
Daemon::~Daemon() = default;
void Daemon::serve() { impl_->serve(); }
void Daemon::stop() { impl_->stop(); }
DaemonMemory Daemon::memory() const { return impl_->memory(); }

}  // namespace parex::daemon

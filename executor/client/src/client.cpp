// The client: DDS callbacks fill one state under one mutex; calls wait on it, bounded.
#include "parex/client/client.hpp"

#include "parex/bus/recent.hpp"

#include <fmt/core.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>

namespace parex::client {

namespace {

using Clock = std::chrono::steady_clock;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ClientError(path + ": cannot read the file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string new_request_id() {
  static std::mt19937_64 rng{std::random_device{}()};
  static std::mutex m;
  std::lock_guard lock(m);
  return fmt::format("req-{:016x}{:08x}", rng(), static_cast<std::uint32_t>(rng()));
}

std::string default_name() {
  char host[128] = {};
  gethostname(host, sizeof host - 1);
  return std::string("parex-client@").append(host).append(":").append(std::to_string(getpid())).substr(0, bus::kIdMax);
}

bool terminal(bus::PlanState s) {
  return s == bus::PlanState::succeeded || s == bus::PlanState::failed || s == bus::PlanState::cancelled;
}

struct DaemonSeen {
  bus::DaemonInfo info;
  bool alive = true;
  std::chrono::steady_clock::time_point lost_at;  // when alive last became false
};

}  // namespace

Submission Submission::from_files(const std::string& domain, const std::string& problem, const std::string& plan) {
  // No plan file: the daemon plans first.
  return from_texts(domain, read_file(domain), problem, read_file(problem), plan, plan.empty() ? std::string() : read_file(plan));
}

Submission Submission::from_texts(std::string domain_name, std::string domain, std::string problem_name, std::string problem,
                                  std::string plan_name, std::string plan) {
  Submission s;
  s.domain_name = std::move(domain_name);
  s.domain = std::move(domain);
  s.problem_name = std::move(problem_name);
  s.problem = std::move(problem);
  s.plan_name = std::move(plan_name);
  s.plan = std::move(plan);
  return s;
}

class Client::Impl {
 public:
  explicit Impl(ClientOptions options) : options_(std::move(options)) {
    if (options_.name.empty()) options_.name = default_name();
    bus::BusOptions bo;
    bo.domain_id = options_.domain_id;
    bo.partition = options_.partition;
    bo.keep_runs = options_.keep_runs;
    bo.security = options_.security;
    bo.lease = options_.lease;
    bus_ = bus::make_bus(options_.vendor, bo);
    requests_ = bus_->writer<bus::PlanRequest>();
    controls_ = bus_->writer<bus::RunControl>();
    daemon_reader_ = bus_->reader<bus::DaemonInfo>({[this](const bus::DaemonInfo& d) {
                                                      warn_on_version(d);
                                                      update([&] { daemons_[d.name] = {d, true, {}}; });
                                                    },
                                                    [this](const bus::DaemonInfo& d) {
                                                      update([&] {
                                                        auto& seen = daemons_[d.name];
                                                        if (seen.alive) seen.lost_at = Clock::now();
                                                        seen.alive = false;
                                                      });
                                                    }});
    // Readers of per-run topics are made again now and then (bus::RotatingReader): Fast DDS
    // readers otherwise keep every run's instances. Repeats that brings are harmless here.
    const std::size_t keep = options_.keep_runs;
    reply_reader_ = std::make_unique<bus::RotatingReader<bus::RequestReply>>(
        *bus_, keep, [](const bus::RequestReply& r) { return r.request_id; },
        bus::ReaderHandlers<bus::RequestReply>{[this](const bus::RequestReply& r) { update([&] {
                                                   if (!replies_.forgotten(r.request_id)) replies_[r.request_id] = r;
                                                 });
                                               },
                                               {}});
    plan_reader_ = std::make_unique<bus::RotatingReader<bus::PlanStatus>>(*bus_, keep, [](const bus::PlanStatus& p) { return p.run_id; },
                                                                         bus::ReaderHandlers<bus::PlanStatus>{[this](const bus::PlanStatus& p) {
                                                    update([&] {
                                                      if (plans_.forgotten(p.run_id)) return;  // a late repeat of an old run
                                                      auto [it, inserted] = plans_.try_emplace(p.run_id, p);
                                                      const auto& was = it->second;
                                                      const bool news = inserted || was.state != p.state || was.steps_succeeded != p.steps_succeeded ||
                                                                        was.steps_running != p.steps_running || was.steps_failed != p.steps_failed ||
                                                                        was.message != p.message;
                                                      // an end is final, whatever arrives after it
                                                      if (!inserted && !terminal(it->second.state)) it->second = p;
                                                      if (watching_ == p.run_id && news) feedback_.push_back({Feedback::Kind::plan, p, {}});
                                                    });
                                                  },
                                                  {}});
    // Made now, not in wait(): matched with the agents' writers before a run starts, so no
    // step's report is missed. Samples of runs nobody waits for are dropped on arrival.
    step_reader_ = std::make_unique<bus::RotatingReader<bus::ActionStatus>>(
        *bus_, keep, [](const bus::ActionStatus& a) { return a.run_id; },
        bus::ReaderHandlers<bus::ActionStatus>{[this](const bus::ActionStatus& a) {
                                                 update([&] {
                                                   if (watching_.empty() || a.run_id != watching_) return;
                                                   // Only news: a state further on, or more progress in the same one, or a new
                                                   // message at no less progress (a reader made again repeats what was said, and
                                                   // may say older things late).
                                                   const auto key = std::make_pair(a.run_id, a.step_id);
                                                   auto [it, fresh] = fed_.try_emplace(key, Fed{a.state, a.progress, a.message});
                                                   const Fed& was = it->second;
                                                   const bool same = was.state == a.state;
                                                   if (!fresh && !bus::is_forward(was.state, a.state) && !(same && a.progress > was.progress) &&
                                                       !(same && a.progress >= was.progress && a.message != was.message)) {
                                                     return;
                                                   }
                                                   it->second = Fed{a.state, a.progress, a.message};
                                                   feedback_.push_back({Feedback::Kind::step, {}, a});
                                                 });
                                               },
                                               {}});
    facts_reader_ = std::make_unique<bus::RotatingReader<bus::KnowledgeState>>(
        *bus_, keep, [](const bus::KnowledgeState& k) { return k.run_id; },
        bus::ReaderHandlers<bus::KnowledgeState>{[this](const bus::KnowledgeState& k) {
                                                   update([&] {
                                                     if (facts_.forgotten(k.run_id)) return;
                                                     auto [it, inserted] = facts_.try_emplace(k.run_id, k);
                                                     if (!inserted && k.happenings >= it->second.happenings) it->second = k;
                                                   });
                                                 },
                                                 {}});
  }

  ~Impl() {
    step_reader_.reset();
    facts_reader_.reset();
    plan_reader_.reset();
    reply_reader_.reset();
    daemon_reader_.reset();
  }

  std::vector<bus::DaemonInfo> daemons(std::chrono::milliseconds settle) {
    std::unique_lock lock(mutex_);
    const auto deadline = Clock::now() + options_.timeout;
    cv_.wait_until(lock, deadline, [&] { return live_count() > 0; });
    pause(lock, settle);
    std::vector<bus::DaemonInfo> out;
    for (const auto& [name, d] : daemons_) {
      if (d.alive) out.push_back(d.info);
    }
    return out;
  }

  std::string submit(const Submission& s) {
    bus::PlanRequest r;
    r.request_id = new_request_id();
    r.daemon = resolve();
    r.client = options_.name;
    r.domain_name = s.domain_name;
    r.domain = s.domain;
    r.problem_name = s.problem_name;
    r.problem = s.problem;
    r.plan_name = s.plan_name;
    r.plan = s.plan;
    r.mode = s.mode;
    r.builder = s.builder;
    r.time_scale = s.time_scale;
    r.deadline = s.deadline;
    r.concurrent = s.concurrent;
    try {
      bus::validate(r);
    } catch (const bus::BusError& e) {
      throw ClientError(std::string("the request is too large for the wire: ") + e.what());
    }
    const bus::RequestReply reply = exchange(r.request_id, r.daemon, [&] { requests_->write(r); });
    if (!reply.accepted) throw Rejected(reply.message);
    return reply.run_id;
  }

  std::string cancel(const std::string& run_id) {
    bus::RunControl c;
    c.request_id = new_request_id();
    c.daemon = resolve(run_id);
    c.run_id = run_id;
    c.command = bus::ControlCommand::cancel;
    const bus::RequestReply reply = exchange(c.request_id, c.daemon, [&] { controls_->write(c); });
    if (!reply.accepted) throw Rejected(reply.message);
    return reply.message;
  }

  std::string goal(const std::string& run_id, const std::string& goal) {
    bus::RunControl c;
    c.request_id = new_request_id();
    c.daemon = resolve(run_id);
    c.run_id = run_id;
    c.command = bus::ControlCommand::goal;
    c.text = goal;
    try {
      bus::validate(c);
    } catch (const bus::BusError& e) {
      throw ClientError(std::string("the goal is too large for the wire: ") + e.what());
    }
    const bus::RequestReply reply = exchange(c.request_id, c.daemon, [&] { controls_->write(c); });
    if (!reply.accepted) throw Rejected(reply.message);
    return reply.message;
  }

  bus::PlanStatus wait(std::string run_id, const std::function<void(const Feedback&)>& feedback, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    watching_ = run_id;
    fed_.clear();
    feedback_.clear();
    const bool bounded = timeout.count() > 0;
    const auto deadline = Clock::now() + timeout;
    std::string owner = daemon_;
    bool grace_given = false;
    for (;;) {
      while (!feedback_.empty()) {
        Feedback f = std::move(feedback_.front());
        feedback_.pop_front();
        if (feedback) {
          lock.unlock();
          feedback(f);
          lock.lock();
        }
      }
      auto it = plans_.find(run_id);
      if (it != plans_.end() && terminal(it->second.state) && !bus::replanned_as(it->second).empty()) {
        // Failed and planned again: the request goes on as the run named; follow it.
        run_id = bus::replanned_as(it->second);
        watching_ = run_id;
        fed_.clear();
        continue;
      }
      if (it != plans_.end() && terminal(it->second.state)) {
        // The steps' last reports come from the agents, the run's end from the daemon: they
        // may arrive in either order. A moment for the former before returning.
        if (feedback && !grace_given) {
          grace_given = true;
          pause(lock, std::chrono::milliseconds(200));
          continue;
        }
        watching_.clear();
        return it->second;
      }
      if (owner.empty()) owner = owner_of(run_id);
      if (!owner.empty()) {
        if (lost_for_good(owner)) {
          watching_.clear();
          throw ClientError(fmt::format("daemon {} was lost (its liveliness lease expired, and it was not back within {:.1f} s) while run {} was {}",
                                        owner, options_.daemon_grace.count() / 1000.0, run_id,
                                        it == plans_.end() ? "unknown" : bus::to_string(it->second.state)));
        }
      }
      if (bounded && Clock::now() >= deadline) {
        watching_.clear();
        throw ClientError(fmt::format("run {} did not end within {:.1f} s", run_id, timeout.count() / 1000.0));
      }
      cv_.wait_for(lock, std::chrono::milliseconds(200));
    }
  }

  std::optional<bus::PlanStatus> status(const std::string& run_id, std::chrono::milliseconds wait) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, wait, [&] { return plans_.count(run_id) > 0; });
    auto it = plans_.find(run_id);
    if (it == plans_.end()) return std::nullopt;
    return it->second;
  }

  std::vector<bus::PlanStatus> runs(std::chrono::milliseconds settle) {
    std::unique_lock lock(mutex_);
    cv_.wait_until(lock, Clock::now() + options_.timeout, [&] { return live_count() > 0; });
    pause(lock, settle);
    std::vector<bus::PlanStatus> out;
    for (const auto& [id, p] : plans_) out.push_back(p);
    return out;
  }

  std::optional<bus::KnowledgeState> facts(const std::string& run_id, std::chrono::milliseconds wait) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, wait, [&] { return facts_.count(run_id) > 0; });
    auto it = facts_.find(run_id);
    if (it == facts_.end()) return std::nullopt;
    return it->second;
  }

  std::vector<bus::ActionStatus> steps(const std::string& run_id, std::chrono::milliseconds wait, std::chrono::milliseconds settle) {
    // A reader of its own: parex/status is transient-local, so it is given every writer's
    // latest sample of each step, whenever the run was.
    std::mutex m;
    std::condition_variable cv;
    std::map<int, bus::ActionStatus> latest;
    auto reader = bus_->reader<bus::ActionStatus>({[&](const bus::ActionStatus& a) {
                                                     if (a.run_id != run_id) return;
                                                     std::lock_guard lock(m);
                                                     auto [it, fresh] = latest.try_emplace(a.step_id, a);
                                                     if (!fresh && bus::is_forward(it->second.state, a.state)) it->second = a;
                                                     if (!fresh && it->second.state == a.state && it->second.action.empty()) it->second.action = a.action;
                                                     cv.notify_all();
                                                   },
                                                   {}});
    {
      std::unique_lock lock(m);
      if (cv.wait_for(lock, wait, [&] { return !latest.empty(); })) cv.wait_for(lock, settle, [] { return false; });
    }
    reader.reset();
    std::vector<bus::ActionStatus> out;
    for (auto& [step, s] : latest) out.push_back(std::move(s));
    return out;
  }

  const std::string& daemon() const { return daemon_; }

 private:
  // Once per daemon name and release: a daemon of another parex release is named with both.
  void warn_on_version(const bus::DaemonInfo& d) {
    const std::string warning = bus::version_mismatch("daemon " + d.name, d.parex_version);
    if (warning.empty()) return;
    {
      std::lock_guard lock(mutex_);
      if (!version_warned_.insert(d.name + "\n" + d.parex_version).second) return;
    }
    if (options_.on_version_mismatch) {
      options_.on_version_mismatch(warning);
    } else {
      std::fprintf(stderr, "parex client: %s\n", warning.c_str());
    }
  }

  template <class F>
  void update(F&& f) {
    {
      std::lock_guard lock(mutex_);
      f();
    }
    cv_.notify_all();
  }

  // Lets samples in for `d` (a bare wait_for would return at the first one).
  void pause(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds d) {
    const auto until = Clock::now() + d;
    cv_.wait_until(lock, until, [&] { return Clock::now() >= until; });
  }

  // Lost, and not announced again within the grace (a renewing daemon is back sooner).
  bool lost_for_good(const std::string& name) const {
    auto d = daemons_.find(name);
    return d != daemons_.end() && !d->second.alive && Clock::now() - d->second.lost_at >= options_.daemon_grace;
  }

  int live_count() const {
    int n = 0;
    for (const auto& [name, d] : daemons_) n += d.alive;
    return n;
  }

  std::string owner_of(const std::string& run_id) const {
    for (const auto& [name, d] : daemons_) {
      for (const auto& r : d.info.running) {
        if (r == run_id) return name;
      }
      for (const auto& r : d.info.queued) {
        if (r == run_id) return name;
      }
    }
    return {};
  }

  // Fast DDS matches a liveliness writer only if its lease is not longer than the reader's.
  std::string lease_hint() const {
    if (options_.vendor != bus::Vendor::fastdds) return {};
    return fmt::format(" (on Fast DDS a daemon whose --lease is longer than this client's {} ms is not seen)", options_.lease.count());
  }

  std::string where() const {
    return fmt::format("{} domain {}{}", bus::to_string(options_.vendor), options_.domain_id,
                       options_.partition.empty() ? "" : " partition '" + options_.partition + "'");
  }

  // The daemon to address: the named one, else the run's owner, else the only one serving.
  std::string resolve(const std::string& run_id = "") {
    std::unique_lock lock(mutex_);
    if (!daemon_.empty()) return daemon_;
    const auto deadline = Clock::now() + options_.timeout;
    const std::string& wanted = options_.daemon;
    if (!wanted.empty()) {
      if (!cv_.wait_until(lock, deadline, [&] { return daemons_.count(wanted) && daemons_.at(wanted).alive; })) {
        throw ClientError(fmt::format("no daemon named '{}' answered on {} within {:.1f} s{}", wanted, where(), options_.timeout.count() / 1000.0,
                                      live_count() ? " (others did: see parex-ctl list)" : ""));
      }
      return daemon_ = wanted;
    }
    auto ended = [&] {
      auto p = plans_.find(run_id);
      return !run_id.empty() && p != plans_.end() && terminal(p->second.state);
    };
    if (!cv_.wait_until(lock, deadline, [&] { return live_count() > 0 && (run_id.empty() || !owner_of(run_id).empty() || ended()); })) {
      if (live_count() == 0) {
        throw ClientError(fmt::format("no parex-executor --serve answered on {} within {:.1f} s{}", where(), options_.timeout.count() / 1000.0,
                                      lease_hint()));
      }
      throw ClientError(fmt::format("no daemon on {} has run {} queued or running", where(), run_id));
    }
    if (!run_id.empty() && owner_of(run_id).empty()) {
      throw Rejected(fmt::format("run {} already ended {}", run_id, bus::to_string(plans_.at(run_id).state)));
    }
    if (!run_id.empty()) return daemon_ = owner_of(run_id);
    pause(lock, std::chrono::milliseconds(300));  // others answering a little later
    std::vector<std::string> names;
    for (const auto& [name, d] : daemons_) {
      if (d.alive) names.push_back(name);
    }
    if (names.size() > 1) {
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
      throw ClientError(fmt::format("{} daemons serve {} ({}): name one (--daemon)", names.size(), where(), all));
    }
    return daemon_ = names.front();
  }

  // Writes (and re-writes, with the same request id: the daemon answers a repeat with its first
  // answer) until the reply comes or the timeout passes.
  bus::RequestReply exchange(const std::string& request_id, const std::string& daemon, const std::function<void()>& write) {
    const auto deadline = Clock::now() + options_.timeout;
    auto pause = std::chrono::milliseconds(250);
    std::unique_lock lock(mutex_);
    for (;;) {
      lock.unlock();
      write();
      lock.lock();
      const auto next = std::min(deadline, Clock::now() + pause);
      if (cv_.wait_until(lock, next, [&] { return replies_.count(request_id) > 0; })) return replies_.at(request_id);
      if (lost_for_good(daemon)) {
        throw ClientError(fmt::format("daemon {} was lost before it answered request {} (and was not back within {:.1f} s)", daemon,
                                      request_id, options_.daemon_grace.count() / 1000.0));
      }
      if (Clock::now() >= deadline) {
        throw ClientError(fmt::format("daemon {} did not answer request {} within {:.1f} s", daemon, request_id,
                                      options_.timeout.count() / 1000.0));
      }
      pause = std::min(pause * 2, std::chrono::milliseconds(2000));
    }
  }

  ClientOptions options_;
  std::mutex mutex_;  // guards the maps below; DDS callbacks take it only to store a sample
  std::condition_variable cv_;
  std::map<std::string, DaemonSeen> daemons_;
  std::set<std::string> version_warned_;  // daemon name and release, once each
  // The newest keep_runs of each: a mission controller submits for days.
  bus::RecentMap<std::string, bus::RequestReply> replies_{options_.keep_runs};
  bus::RecentMap<std::string, bus::PlanStatus> plans_{options_.keep_runs};
  bus::RecentMap<std::string, bus::KnowledgeState> facts_{options_.keep_runs};
  std::string watching_;
  struct Fed {
    bus::ActionState state;
    double progress;
    std::string message;
  };
  std::map<std::pair<std::string, int>, Fed> fed_;  // the watched run's steps' last feedback
  std::deque<Feedback> feedback_;
  std::string daemon_;
  // The readers after what their callbacks touch (destroyed first, also if the constructor
  // throws), the bus before them.
  std::unique_ptr<bus::Bus> bus_;
  std::unique_ptr<bus::Writer<bus::PlanRequest>> requests_;
  std::unique_ptr<bus::Writer<bus::RunControl>> controls_;
  std::unique_ptr<bus::Reader<bus::DaemonInfo>> daemon_reader_;
  std::unique_ptr<bus::Reader<bus::RequestReply>> reply_reader_;
  std::unique_ptr<bus::Reader<bus::PlanStatus>> plan_reader_;
  std::unique_ptr<bus::Reader<bus::KnowledgeState>> facts_reader_;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> step_reader_;
};

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Client::~Client() = default;
std::vector<bus::DaemonInfo> Client::daemons(std::chrono::milliseconds settle) { return impl_->daemons(settle); }
std::string Client::submit(const Submission& s) { return impl_->submit(s); }
std::string Client::cancel(const std::string& run_id) { return impl_->cancel(run_id); }
std::string Client::goal(const std::string& run_id, const std::string& goal) { return impl_->goal(run_id, goal); }
bus::PlanStatus Client::wait(const std::string& run_id, const std::function<void(const Feedback&)>& feedback,
                             std::chrono::milliseconds timeout) {
  return impl_->wait(run_id, feedback, timeout);
}
std::optional<bus::PlanStatus> Client::status(const std::string& run_id, std::chrono::milliseconds wait) { return impl_->status(run_id, wait); }
std::vector<bus::PlanStatus> Client::runs(std::chrono::milliseconds settle) { return impl_->runs(settle); }
std::optional<bus::KnowledgeState> Client::facts(const std::string& run_id, std::chrono::milliseconds wait) {
  return impl_->facts(run_id, wait);
}
std::vector<bus::ActionStatus> Client::steps(const std::string& run_id, std::chrono::milliseconds wait, std::chrono::milliseconds settle) {
  return impl_->steps(run_id, wait, settle);
}
const std::string& Client::daemon() const { return impl_->daemon(); }

}  // namespace parex::client

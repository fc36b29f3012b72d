// parex-bench daemon: request -> first dispatch through a serving executor. The daemon runs in
// this process (its own participant), the client library in another participant; a sample is
// Client::submit() called -> the run's first call for bids seen on parex/call. No agent: the
// call goes out whether anyone bids or not, and the run is cancelled before the next sample.
// Then the same request behind a large one: a generated lattice of `behind_steps` steps is
// submitted from a second client, and once it is on the wire the small one is: its reply
// must not wait for the large one's check.
#include "daemon_latency.hpp"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "parex/client/client.hpp"
#include "parex/daemon/daemon.hpp"
#include "parex/sim/lattice.hpp"

namespace parex::bench {

namespace {

using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(static_cast<double>(v.size()) * p))];
}

}  // namespace

DaemonLatency measure_daemon(bus::Vendor client_vendor, bus::Vendor daemon_vendor, int domain, int samples, const std::string& plan_dir,
                             int robots, int behind_steps) {
  auto daemon_bus = bus::make_bus(daemon_vendor, {domain, "parex-bench-daemon", std::chrono::milliseconds(1000), {}});
  daemon::DaemonOptions o;
  o.name = "bench";
  o.name_check = std::chrono::milliseconds(0);  // a partition of its own
  o.dispatch.bid_timeout = std::chrono::milliseconds(5000);
  daemon::Daemon d(*daemon_bus, o);
  std::mutex m;
  std::condition_variable cv;
  std::map<std::string, double> inside;  // run id -> the daemon's own request -> dispatch figure
  d.on_run_end = [&](const daemon::RunReport& r) {
    {
      std::lock_guard lock(m);
      inside[r.run_id] = r.first_dispatch_ms;
    }
    cv.notify_all();
  };
  std::thread server([&] { d.serve(); });
  struct Stop {
    daemon::Daemon& d;
    std::thread& t;
    ~Stop() {
      d.stop();
      t.join();
    }
  } stop{d, server};

  client::ClientOptions co;
  co.vendor = client_vendor;
  co.domain_id = domain;
  co.partition = "parex-bench-daemon";
  co.timeout = std::chrono::milliseconds(20000);
  client::Client c(co);
  auto watch_bus = bus::make_bus(client_vendor, {domain, "parex-bench-daemon", std::chrono::milliseconds(1000), {}});
  std::map<std::string, Clock::time_point> first_call;
  auto calls = watch_bus->call_reader_for({[&](const bus::Call& call) {
                                               if (call.step_id < 0 || call.kind != bus::CallKind::call_for_bids) return;
                                               {
                                                 std::lock_guard lock(m);
                                                 first_call.try_emplace(call.run_id, Clock::now());
                                               }
                                               cv.notify_all();
                                             },
                                             {}},
                                           {"*"});
  const std::string n = std::to_string(robots);
  const client::Submission plan = client::Submission::from_files(plan_dir + "/domain.pddl", plan_dir + "/problem-" + n + ".pddl",
                                                                 plan_dir + "/plan-" + n + ".plan");
  DaemonLatency out;
  std::vector<double> to_dispatch, to_accept, in_daemon;
  const int warmup = 5;
  for (int i = 0; i < samples + warmup; ++i) {
    const auto t0 = Clock::now();
    const std::string run = c.submit(plan);
    const auto accepted = Clock::now();
    std::unique_lock lock(m);
    if (!cv.wait_for(lock, std::chrono::seconds(20), [&] { return first_call.count(run) > 0; })) {
      throw std::runtime_error("daemon: no call for bids of run " + run + " within 20 s");
    }
    const auto dispatched = first_call.at(run);
    lock.unlock();
    c.cancel(run);
    const bus::PlanStatus end = c.wait(run, {}, std::chrono::milliseconds(20000));
    if (end.state != bus::PlanState::cancelled) throw std::runtime_error("daemon: run " + run + " ended " + bus::to_string(end.state));
    lock.lock();
    cv.wait_for(lock, std::chrono::seconds(5), [&] { return inside.count(run) > 0; });
    if (i < warmup) continue;
    to_dispatch.push_back(std::chrono::duration<double, std::milli>(dispatched - t0).count());
    to_accept.push_back(std::chrono::duration<double, std::milli>(accepted - t0).count());
    if (inside.count(run) && inside[run] >= 0) in_daemon.push_back(inside[run]);
  }
  out.samples = static_cast<int>(to_dispatch.size());
  out.dispatch_p50 = percentile(to_dispatch, 0.5);
  out.dispatch_p99 = percentile(to_dispatch, 0.99);
  out.accept_p50 = percentile(to_accept, 0.5);
  out.inside_p50 = in_daemon.empty() ? -1 : percentile(in_daemon, 0.5);
  if (behind_steps > 0) {
    sim::Lattice l;
    l.width = 20;
    l.depth = std::max(1, behind_steps / l.width);
    const auto files = sim::make_lattice(l);
    const client::Submission large =
        client::Submission::from_texts("lattice-domain.pddl", files.domain, "lattice-problem.pddl", files.problem, "lattice.plan", files.plan);
    out.behind_steps = l.width * l.depth;
    client::ClientOptions lo = co;
    lo.name = "parex-bench-large";
    client::Client big(lo);
    std::size_t large_seen = 0;  // large requests seen on parex/request
    auto requests = watch_bus->reader<bus::PlanRequest>({[&](const bus::PlanRequest& r) {
                                                           if (r.plan.size() < files.plan.size()) return;
                                                           {
                                                             std::lock_guard lock(m);
                                                             ++large_seen;
                                                           }
                                                           cv.notify_all();
                                                         },
                                                         {}});
    // Matched with both clients' request writers before the first is written: a request the
    // daemon answers at once is not written again, and one written just after a match can be
    // lost for this reader (docs/dds.md, interoperability 8; in-process delivery is off, so this is the wire).
    const auto matched_by = Clock::now() + std::chrono::seconds(10);
    while (requests->matched_writers() < 2 && Clock::now() < matched_by) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::vector<double> behind, large_accept;
    const int trials = std::max(3, samples / 10);
    for (int i = 0; i < trials; ++i) {
      std::string large_run;
      double large_ms = -1;
      const auto t_large = Clock::now();
      std::exception_ptr large_failed;
      std::thread submitter([&] {
        try {
          large_run = big.submit(large);
          large_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_large).count();
        } catch (...) {
          large_failed = std::current_exception();
        }
      });
      // Joined on every way out: a thread left joinable would end the process.
      struct Join {
        std::thread& t;
        ~Join() {
          if (t.joinable()) t.join();
        }
      } join{submitter};
      {
        std::unique_lock lock(m);
        if (!cv.wait_for(lock, std::chrono::seconds(20), [&] { return large_seen > static_cast<std::size_t>(i); })) {
          throw std::runtime_error("daemon: the large request never appeared on parex/request");
        }
      }
      const auto t0 = Clock::now();
      const std::string run = c.submit(plan);
      behind.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      submitter.join();
      if (large_failed) std::rethrow_exception(large_failed);
      large_accept.push_back(large_ms);
      // Cancelled, unless it has ended by itself meanwhile (the daemon then refuses the cancel).
      auto cancel = [](client::Client& by, const std::string& id) {
        try {
          by.cancel(id);
        } catch (const client::Rejected&) {
        }
      };
      cancel(c, run);
      cancel(big, large_run);
      c.wait(run, {}, std::chrono::milliseconds(20000));
      big.wait(large_run, {}, std::chrono::milliseconds(20000));
    }
    requests.reset();
    out.behind_accept_p50 = percentile(behind, 0.5);
    out.large_accept_p50 = percentile(large_accept, 0.5);
  }
  calls.reset();
  return out;
}

}  // namespace parex::bench

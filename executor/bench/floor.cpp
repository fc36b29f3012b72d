// parex-bench fleet --floor (see floor.hpp).
#include "floor.hpp"

#include <fmt/core.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "parex/sim/lattice.hpp"
#include "processes.hpp"

namespace parex::bench {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kFloorRun = "00000000-f100-4000-8000-000000000000";

std::atomic<bool> g_stop{false};
void on_term(int) { g_stop = true; }

bus::ActionStatus succeeded(const std::string& agent, int step) {
  bus::ActionStatus s;
  s.run_id = kFloorRun;
  s.step_id = step;
  s.call_id = "floor";
  s.state = bus::ActionState::succeeded;
  s.agent_id = agent;
  return s;
}

bus::Call start(const std::string& agent, int step) {
  bus::Call c;
  c.run_id = kFloorRun;
  c.step_id = step;
  c.call_id = "floor-" + std::to_string(step);
  c.kind = bus::CallKind::start;
  c.action = "work";
  c.expected_duration = 1.0;
  c.target_agent = agent;
  return c;
}

}  // namespace

int run_floor_agent(bus::Vendor vendor, int domain_id, int lease_ms, const std::vector<std::string>& ids, double time_scale) {
  signal(SIGTERM, on_term);
  signal(SIGINT, on_term);
  auto b = bus::make_bus(vendor, {domain_id, "", std::chrono::milliseconds(lease_ms), {}});
  auto status = b->writer<bus::ActionStatus>();
  std::mutex m;
  std::condition_variable cv;
  std::multimap<Clock::time_point, std::pair<int, std::string>> due;  // when each started step ends, and whose
  const std::set<std::string> ours(ids.begin(), ids.end());
  auto calls = b->call_reader_for({[&](const bus::Call& c) {
                                     if (c.run_id != kFloorRun || c.kind != bus::CallKind::start || !ours.count(c.target_agent)) return;
                                     if (c.step_id < 0) {  // the driver's handshake: answered at once
                                       status->write(succeeded(c.target_agent, c.step_id));
                                       return;
                                     }
                                     const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                                         std::chrono::duration<double>(c.expected_duration * time_scale));
                                     {
                                       std::lock_guard lock(m);
                                       due.emplace(end, std::make_pair(c.step_id, c.target_agent));
                                     }
                                     cv.notify_one();
                                   },
                                   {}},
                                  ids);
  std::unique_lock lock(m);
  while (!g_stop) {
    if (due.empty()) {
      cv.wait_for(lock, 100ms);
      continue;
    }
    const auto next = due.begin()->first;
    if (Clock::now() < next) {
      cv.wait_until(lock, std::min(next, Clock::now() + 100ms));
      continue;
    }
    const auto [step, id] = due.begin()->second;
    due.erase(due.begin());
    lock.unlock();
    status->write(succeeded(id, step));
    lock.lock();
  }
  return 0;
}

FloorResult run_floor(bus::Vendor vendor, int width, int depth, double time_scale, int domain_id, int lease_ms,
                      const std::string& self_exe, int per_process) {
  FloorResult r;
  auto b = bus::make_bus(vendor, {domain_id, "", std::chrono::milliseconds(lease_ms), {}});
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::pair<int, Clock::time_point>> seen;  // SUCCEEDED steps, as they arrive
  auto reader = b->reader<bus::ActionStatus>({[&](const bus::ActionStatus& s) {
                                                if (s.run_id != kFloorRun || s.state != bus::ActionState::succeeded) return;
                                                {
                                                  std::lock_guard lock(m);
                                                  seen.emplace_back(s.step_id, Clock::now());
                                                }
                                                cv.notify_one();
                                              },
                                              {}});
  std::vector<std::unique_ptr<bus::Writer<bus::Call>>> to;
  for (int j = 0; j < width; ++j) {
    to.push_back(b->call_writer_to(sim::lattice_agent_id(j)));
    if (!to.back()) throw std::runtime_error("no channel for " + sim::lattice_agent_id(j));
  }
  const auto spawned = Clock::now();
  Processes agents;
  const int per = std::max(1, per_process);
  for (int first = 0; first < width; first += per) {
    std::vector<std::string> argv{self_exe, "fleet-floor-agent", "--dds", bus::to_string(vendor), "--domain-id", std::to_string(domain_id),
                                  "--lease", std::to_string(lease_ms), "--time-scale", fmt::format("{}", time_scale), "--id"};
    for (int j = first; j < std::min(width, first + per); ++j) argv.push_back(sim::lattice_agent_id(j));
    agents.start(argv);
  }

  // Handshake: ping each agent's channel until it answers (a sample just after a match can be
  // lost, docs/dds.md, interoperability 8), within 120 s.
  std::vector<bool> ready(static_cast<std::size_t>(width), false);
  int n_ready = 0;
  const auto handshake_deadline = Clock::now() + 120s;
  while (n_ready < width && Clock::now() < handshake_deadline) {
    for (int j = 0; j < width; ++j) {
      if (!ready[static_cast<std::size_t>(j)]) to[static_cast<std::size_t>(j)]->write(start(sim::lattice_agent_id(j), -(j + 1)));
    }
    std::unique_lock lock(m);
    cv.wait_for(lock, 100ms);
    for (const auto& [step, t] : seen) {
      const int j = -step - 1;
      if (step < 0 && j < width && !ready[static_cast<std::size_t>(j)]) {
        ready[static_cast<std::size_t>(j)] = true;
        ++n_ready;
      }
    }
    seen.clear();
  }
  if (n_ready < width) {
    r.failure = fmt::format("{} of {} floor agents answered within 120 s", n_ready, width);
    return r;
  }
  r.discovery_s = std::chrono::duration<double>(Clock::now() - spawned).count();
  std::this_thread::sleep_for(200ms);  // late handshake answers are dropped below
  {
    std::lock_guard lock(m);
    seen.clear();
  }

  const int steps = width * depth;
  std::vector<Clock::time_point> started(static_cast<std::size_t>(steps)), done(static_cast<std::size_t>(steps));
  std::vector<bool> is_started(static_cast<std::size_t>(steps), false), is_done(static_cast<std::size_t>(steps), false);
  auto index = [&](int k, int j) { return static_cast<std::size_t>(k * width + ((j % width) + width) % width); };
  auto release = [&](int k, int j) {
    const auto s = index(k, j);
    if (is_started[s]) return;
    is_started[s] = true;
    started[s] = Clock::now();
    to[s % static_cast<std::size_t>(width)]->write(start(sim::lattice_agent_id(static_cast<int>(s % static_cast<std::size_t>(width))),
                                                         static_cast<int>(s)));
  };
  const auto t0 = Clock::now();
  for (int j = 0; j < width; ++j) release(0, j);
  int completed = 0;
  auto last_progress = Clock::now();
  std::vector<double> hops;
  hops.reserve(static_cast<std::size_t>(steps));
  while (completed < steps) {
    std::deque<std::pair<int, Clock::time_point>> batch;
    {
      std::unique_lock lock(m);
      cv.wait_for(lock, 100ms, [&] { return !seen.empty(); });
      batch.swap(seen);
    }
    for (const auto& [step, t] : batch) {
      if (step < 0 || step >= steps || is_done[static_cast<std::size_t>(step)]) continue;
      const auto s = static_cast<std::size_t>(step);
      is_done[s] = true;
      done[s] = t;
      ++completed;
      last_progress = Clock::now();
      hops.push_back((std::chrono::duration<double>(t - started[s]).count() - time_scale) * 1000.0);
      const int k = step / width, j = step % width;
      if (k + 1 >= depth) continue;
      // (k+1, c) needs (k, c) and (k, c+1): this step feeds c = j and c = j-1.
      for (int c : {j, j - 1}) {
        if (is_done[index(k, c)] && is_done[index(k, c + 1)]) release(k + 1, c);
      }
    }
    if (Clock::now() - last_progress > 30s) {
      r.failure = fmt::format("no step reported done for 30 s ({} of {} done)", completed, steps);
      return r;
    }
  }
  Clock::time_point end = t0;
  for (const auto& t : done) end = std::max(end, t);
  r.makespan = std::chrono::duration<double>(end - t0).count() / time_scale;
  std::sort(hops.begin(), hops.end());
  r.hop_p50_ms = hops[hops.size() / 2];
  r.hop_p99_ms = hops[std::min(hops.size() - 1, static_cast<std::size_t>(static_cast<double>(hops.size()) * 0.99))];
  r.ok = true;
  return r;
}

}  // namespace parex::bench

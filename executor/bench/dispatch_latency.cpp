// Dispatch latency: the DdsDispatcher in this process, one parex-agent process doing a
// fixed-length action; each sample is start() -> the started event (bids, assignment, RUNNING).
#include "dispatch_latency.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "parex/dispatch/dds_dispatcher.hpp"

namespace parex::bench {

void ensure_credentials(const std::string& dir, const std::string& bin_dir) {
  if (!std::filesystem::exists(std::filesystem::path(dir) / "identity_ca.pem")) {
    throw std::runtime_error(dir + " is not a fleet's credentials folder: make it with parex-keys init " + dir);
  }
  for (const auto& [name, role] : {std::pair<std::string, std::string>{"bench-executor", "executor"}, {"bench-agent", "agent"}}) {
    if (std::filesystem::exists(std::filesystem::path(dir) / name / "permissions.p7s")) continue;
    const std::string command = bin_dir + "/parex-keys add '" + dir + "' " + name + " --role " + role + " >/dev/null";
    if (std::system(command.c_str()) != 0) throw std::runtime_error("cannot make credentials: " + command);
  }
}

DispatchLatency measure_dispatch(bus::Vendor executor, bus::Vendor agent, int domain, int samples, const std::string& bin_dir,
                                 const std::string& security, Pinger* rtt, double action_seconds, const std::string& performer) {
  if (performer != "sim" && performer != "exec" && performer != "python") throw std::invalid_argument("performer: sim, exec or python");
  const std::string agent_keys = security.empty() ? "" : security + "/bench-agent";
  // The build tree's module (bin/../python) before an installed one.
  const std::filesystem::path build_python = std::filesystem::path(bin_dir).parent_path() / "python";
  if (performer == "python" && std::filesystem::exists(build_python / "parex" / "__init__.py")) {
    const char* was = std::getenv("PYTHONPATH");
    ::setenv("PYTHONPATH", (build_python.string() + (was != nullptr && *was != '\0' ? std::string(":") + was : "")).c_str(), 1);
  }
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string exe = performer == "python" ? "python3" : bin_dir + "/parex-agent";
    const std::string d = std::to_string(domain);
    std::vector<const char*> argv{exe.c_str()};
    if (performer == "python") argv.insert(argv.end(), {"-m", "parex"});
    argv.insert(argv.end(), {"--id", "bench-agent", "--can", "noop", "--dds", bus::to_string(agent), "--domain-id", d.c_str()});
    if (performer != "python") argv.insert(argv.end(), {"--durations", "fixed"});
    // The step's planned duration, as a program: sleep's own start is part of the action.
    if (performer == "exec") argv.insert(argv.end(), {"--exec", "noop=sh -c 'exec sleep \"$PAREX_DURATION\"'"});
    if (!agent_keys.empty()) argv.insert(argv.end(), {"--security", agent_keys.c_str()});
    argv.push_back(nullptr);
    execvp(exe.c_str(), const_cast<char* const*>(argv.data()));
    _exit(127);
  }
  struct Reap {
    pid_t pid;
    ~Reap() {
      kill(pid, SIGTERM);
      int status = 0;
      waitpid(pid, &status, 0);
    }
  } reap{pid};
  auto b = bus::make_bus(executor, {domain, "", std::chrono::milliseconds(1000), security.empty() ? "" : security + "/bench-executor"});
  dispatch::DispatchOptions o;
  o.run_id = "7d4e0b9a-5c3f-4e21-9a8b-0c1d2e3f4a5b";
  o.assign_sole_agent = false;  // one agent: "auctioned at start" must still be an auction
  dispatch::DdsDispatcher d(*b, o);
  if (!d.wait_for_agents(1, std::chrono::seconds(30))) throw std::runtime_error("dispatch: the agent process (" + performer + ") never answered");
  const int warmup = 20;
  d.begin(2 * (samples + warmup));
  auto percentile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(static_cast<double>(v.size()) * q))];
  };
  auto wait_for = [&](int step, bt::StepEvent::Kind kind) {
    for (;;) {
      auto e = d.wait();
      if (!e) throw std::runtime_error("dispatch: no event");
      if (e->kind == bt::StepEvent::Kind::failed) throw std::runtime_error("dispatch: " + e->message);
      if (e->step == step && e->kind == kind) return;
    }
  };
  std::vector<double> at_start, ahead, round_trips;
  for (int i = 0; i < 2 * (samples + warmup); ++i) {
    const bool reserve = i % 2 == 1;  // interleaved, so both see the same conditions
    const bt::StepCall call{i, "noop", {}, action_seconds};  // the agent's plan second is a wall second
    if (reserve) {
      d.prepare(call);
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!d.reserved(i)) {
        if (std::chrono::steady_clock::now() > until) throw std::runtime_error("dispatch: the reservation was never acknowledged");
        d.drain();
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    // Each timed exchange begins after the same quiet time: the first after a pause would
    // otherwise pay this host's wake-ups for the second.
    const auto quiet = std::chrono::milliseconds(1);
    if (rtt) {
      std::this_thread::sleep_for(quiet);
      const double us = rtt->round_trip_us();
      if (i >= 2 * warmup) round_trips.push_back(us / 1000);
    }
    std::this_thread::sleep_for(quiet);
    const auto t0 = std::chrono::steady_clock::now();
    d.start(call);
    wait_for(i, bt::StepEvent::Kind::started);
    const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (i >= 2 * warmup) (reserve ? ahead : at_start).push_back(dt);
    wait_for(i, bt::StepEvent::Kind::done);  // the step ends before the next
  }
  DispatchLatency r{percentile(at_start, 0.5), percentile(at_start, 0.99), percentile(ahead, 0.5), percentile(ahead, 0.99),
                    static_cast<int>(at_start.size())};
  if (rtt) {
    r.rtt_p50_ms = percentile(round_trips, 0.5);
    r.rtt_p99_ms = percentile(round_trips, 0.99);
  }
  return r;
}

}  // namespace parex::bench

// Dispatch latency: the DdsDispatcher in this process, one parex-agent process doing a
// zero-length action; each sample is start() -> the started event (bids, assignment, RUNNING).
#include "dispatch_latency.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <vector>

#include "parex/dispatch/dds_dispatcher.hpp"

namespace parex::bench {

DispatchLatency measure_dispatch(bus::Vendor executor, bus::Vendor agent, int domain, int samples, const std::string& bin_dir) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string exe = bin_dir + "/parex-agent";
    const std::string d = std::to_string(domain);
    execl(exe.c_str(), exe.c_str(), "--id", "bench-agent", "--can", "noop", "--dds", bus::to_string(agent), "--domain-id", d.c_str(),
          "--durations", "fixed", static_cast<char*>(nullptr));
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
  auto b = bus::make_bus(executor, {domain, "", std::chrono::milliseconds(1000)});
  dispatch::DispatchOptions o;
  o.run_id = "7d4e0b9a-5c3f-4e21-9a8b-0c1d2e3f4a5b";
  dispatch::DdsDispatcher d(*b, o);
  if (!d.wait_for_agents(1, std::chrono::seconds(30))) throw std::runtime_error("dispatch: the agent process never answered");
  d.begin(samples + 20);
  std::vector<double> ms;
  for (int i = 0; i < samples + 20; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    d.start({i, "noop", {}, 0.0});
    bool started = false;
    while (!started) {
      auto e = d.wait();
      if (!e) throw std::runtime_error("dispatch: no event");
      if (e->kind == bt::StepEvent::Kind::failed) throw std::runtime_error("dispatch: " + e->message);
      if (e->step == i && e->kind == bt::StepEvent::Kind::started) started = true;
    }
    const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (i >= 20) ms.push_back(dt);  // the first ones warm up
    // let the (zero-length) step finish before the next
    for (;;) {
      auto e = d.wait();
      if (!e || (e->step == i && e->kind == bt::StepEvent::Kind::done)) break;
    }
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms[std::min(ms.size() - 1, static_cast<std::size_t>(ms.size() * 0.99))], static_cast<int>(ms.size())};
}

}  // namespace parex::bench

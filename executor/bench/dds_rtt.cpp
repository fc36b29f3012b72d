// Ping-pong over parex/status: the pinger writes (run, step 0) with a sequence number in
// `progress`, the echo answers on (run, step 1). DDS callbacks only hand samples to a queue;
// the main thread answers, as in the executor and the agents.
#include "dds_rtt.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

namespace parex::bench {
namespace {

using namespace std::chrono_literals;
const std::string kRun = "5a0c4c1e-7d0b-4f43-9a1e-6b7c2d9e0f11";

class Mailbox {
 public:
  void put(double v) {
    {
      std::lock_guard lock(m_);
      values_.push_back(v);
    }
    cv_.notify_one();
  }
  std::optional<double> take(std::chrono::milliseconds timeout) {
    std::unique_lock lock(m_);
    if (!cv_.wait_for(lock, timeout, [&] { return !values_.empty(); })) return std::nullopt;
    double v = values_.front();
    values_.erase(values_.begin());
    return v;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<double> values_;
};

bus::ActionStatus sample(int step, double seq) {
  bus::ActionStatus s;
  s.run_id = kRun;
  s.step_id = step;
  s.call_id = "rtt";
  s.state = bus::ActionState::running;
  s.progress = seq;
  return s;
}

// Echo child process with stdin kept as a lifeline: it exits when the pinger goes away.
struct EchoChild {
  pid_t pid = -1;
  int lifeline = -1;
  EchoChild(const std::string& exe, bus::Vendor vendor, int domain, const std::string& security) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    pid = fork();
    if (pid == 0) {
      dup2(fds[0], STDIN_FILENO);
      const std::string d = std::to_string(domain);
      if (security.empty()) {
        execl(exe.c_str(), exe.c_str(), "dds-echo", "--dds", bus::to_string(vendor), "--domain-id", d.c_str(), static_cast<char*>(nullptr));
      } else {
        execl(exe.c_str(), exe.c_str(), "dds-echo", "--dds", bus::to_string(vendor), "--domain-id", d.c_str(), "--security", security.c_str(),
              static_cast<char*>(nullptr));
      }
      _exit(127);
    }
    close(fds[0]);
    lifeline = fds[1];
  }
  ~EchoChild() {
    close(lifeline);
    int status = 0;
    for (int i = 0; i < 200; ++i) {
      if (waitpid(pid, &status, WNOHANG) == pid) return;
      std::this_thread::sleep_for(10ms);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
};

}  // namespace

int run_echo(bus::Vendor vendor, int domain_id, const std::string& security) {
  auto b = bus::make_bus(vendor, {domain_id, "parex-bench-rtt", 1000ms, security});
  Mailbox pings;
  auto writer = b->writer<bus::ActionStatus>();
  auto reader = b->reader<bus::ActionStatus>({[&](const bus::ActionStatus& s) {
                                                 if (s.run_id == kRun && s.step_id == 0) pings.put(s.progress);
                                               },
                                               {}});
  std::atomic<bool> stop{false};
  std::thread lifeline([&] {
    char c;
    while (read(STDIN_FILENO, &c, 1) > 0) {
    }
    stop = true;
  });
  while (!stop) {
    if (auto seq = pings.take(100ms)) writer->write(sample(1, *seq));
  }
  lifeline.join();
  return 0;
}

struct Pinger::State {
  std::unique_ptr<bus::Bus> bus;
  Mailbox pongs;
  std::unique_ptr<bus::Writer<bus::ActionStatus>> writer;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> reader;
  std::unique_ptr<EchoChild> child;
  double seq = -1;
};

Pinger::Pinger(bus::Vendor ping, bus::Vendor echo, const RttOptions& options) : s_(std::make_unique<State>()) {
  s_->bus = bus::make_bus(ping, {options.domain_id, "parex-bench-rtt", 1000ms, options.security});
  s_->writer = s_->bus->writer<bus::ActionStatus>();
  s_->reader = s_->bus->reader<bus::ActionStatus>({[this](const bus::ActionStatus& s) {
                                                     if (s.run_id == kRun && s.step_id == 1) s_->pongs.put(s.progress);
                                                   },
                                                   {}});
  s_->child = std::make_unique<EchoChild>(options.self_exe, echo, options.domain_id, options.security);
  // Discovery and synchronisation: ping until the first answer (bounded).
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  for (;;) {
    if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("dds-rtt: the echo process never answered");
    s_->writer->write(sample(0, s_->seq));
    if (auto got = s_->pongs.take(100ms); got && *got == s_->seq) break;
  }
}

Pinger::~Pinger() {
  s_->reader.reset();  // no callback into a half-destroyed state
  s_->child.reset();
}

double Pinger::round_trip_us() {
  const double seq = ++s_->seq;
  const auto t0 = std::chrono::steady_clock::now();
  s_->writer->write(sample(0, seq));
  for (;;) {
    auto got = s_->pongs.take(2s);
    if (!got) throw std::runtime_error("dds-rtt: a ping got no answer within 2 s");
    if (*got == seq) break;  // older answers (from the sync phase) are skipped
  }
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

RttResult measure_rtt(bus::Vendor ping, bus::Vendor echo, const RttOptions& options) {
  Pinger pinger(ping, echo, options);
  std::vector<double> rtts;
  rtts.reserve(static_cast<std::size_t>(options.round_trips));
  for (int i = 0; i < options.warmup + options.round_trips; ++i) {
    const double dt = pinger.round_trip_us();
    if (i >= options.warmup) rtts.push_back(dt);
  }
  std::sort(rtts.begin(), rtts.end());
  RttResult r{ping, echo, 0, 0, static_cast<int>(rtts.size())};
  r.median_us = rtts[rtts.size() / 2];
  r.p99_us = rtts[std::min(rtts.size() - 1, static_cast<std::size_t>(rtts.size() * 0.99))];
  return r;
}

}  // namespace parex::bench

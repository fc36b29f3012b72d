// Collects samples handed over by bus callbacks, for tests to wait on with a bound.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "parex/bus/bus.hpp"

namespace parex::test {

template <class T>
class Collector {
 public:
  bus::ReaderHandlers<T> handlers() {
    return {[this](const T& s) { add(samples_, s); }, [this](const T& s) { add(lost_, s); }};
  }

  // Samples that match `pred`; count only those.
  std::size_t count_if(const std::function<bool(const T&)>& pred) {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (const auto& s : samples_) n += pred(s) ? 1 : 0;
    return n;
  }

  bool wait_for(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return samples_.size() >= n; });
  }
  bool wait_for_lost(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return lost_.size() >= n; });
  }
  std::vector<T> samples() {
    std::lock_guard lock(mutex_);
    return samples_;
  }
  std::vector<T> lost() {
    std::lock_guard lock(mutex_);
    return lost_;
  }

 private:
  void add(std::vector<T>& into, const T& s) {
    {
      std::lock_guard lock(mutex_);
      into.push_back(s);
    }
    cv_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> samples_;
  std::vector<T> lost_;
};

// Readers of all five topics on one bus.
struct AllTopicsCollector {
  Collector<bus::Call> calls;
  Collector<bus::Bid> bids;
  Collector<bus::ActionStatus> statuses;
  Collector<bus::AgentInfo> agents;
  Collector<bus::PlanStatus> plans;
  std::unique_ptr<bus::Reader<bus::Call>> call_reader;
  std::unique_ptr<bus::Reader<bus::Bid>> bid_reader;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> status_reader;
  std::unique_ptr<bus::Reader<bus::AgentInfo>> agent_reader;
  std::unique_ptr<bus::Reader<bus::PlanStatus>> plan_reader;

  explicit AllTopicsCollector(bus::Bus& b)
      : call_reader(b.reader<bus::Call>(calls.handlers())),
        bid_reader(b.reader<bus::Bid>(bids.handlers())),
        status_reader(b.reader<bus::ActionStatus>(statuses.handlers())),
        agent_reader(b.reader<bus::AgentInfo>(agents.handlers())),
        plan_reader(b.reader<bus::PlanStatus>(plans.handlers())) {}

  // True once every reader has matched at least one writer (reader-side discovery done).
  bool wait_matched(std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (call_reader->matched_writers() > 0 && bid_reader->matched_writers() > 0 &&
          status_reader->matched_writers() > 0 && agent_reader->matched_writers() > 0 &&
          plan_reader->matched_writers() > 0) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
};

}  // namespace parex::test

// Signals for the command-line programs: SIGINT/SIGTERM are blocked in every thread and
// handled by one waiter thread, which calls back outside any signal context.
#pragma once

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <thread>

namespace parex::cli {

class SignalWaiter {
 public:
  // Call before any other thread starts (so they inherit the blocked mask).
  explicit SignalWaiter(std::function<void(int count)> on_signal) : on_signal_(std::move(on_signal)) {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
    thread_ = std::thread([this] {
      int count = 0;
      timespec period{0, 100'000'000};
      while (!done_) {
        if (sigtimedwait(&set_, nullptr, &period) > 0) on_signal_(++count);
      }
    });
  }
  ~SignalWaiter() {
    done_ = true;
    thread_.join();
  }
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;

 private:
  sigset_t set_;
  std::function<void(int)> on_signal_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// The object a signal acts on (the dispatcher, the daemon, the agent), while it exists. A
// Bound guard, declared after the object, unbinds it before the object is destroyed — also
// when an exception unwinds the scope — and waits for a signal callback still using it.
template <class T>
class SignalTarget {
 public:
  template <class F>
  void with(F&& f) {
    std::lock_guard lock(mutex_);
    if (target_) f(*target_);
  }
  class Bound {
   public:
    Bound(SignalTarget& s, T& target) : s_(s) {
      std::lock_guard lock(s_.mutex_);
      s_.target_ = &target;
    }
    ~Bound() {
      std::lock_guard lock(s_.mutex_);
      s_.target_ = nullptr;
    }
    Bound(const Bound&) = delete;
    Bound& operator=(const Bound&) = delete;

   private:
    SignalTarget& s_;
  };

 private:
  std::mutex mutex_;
  T* target_ = nullptr;
};

}  // namespace parex::cli

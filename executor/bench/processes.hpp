// Child processes of a benchmark (agents, daemons, echo processes): SIGTERMed and reaped when
// the owner goes, and never outliving the benchmark (SIGKILL when it dies).
#pragma once

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "rss.hpp"

namespace parex::bench {

class Processes {
 public:
  Processes() = default;
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;
  // args[0] is the program; its stdout goes to `log` (none: /dev/null), its stderr nowhere.
  pid_t start(std::vector<std::string> args, const std::string& log = {}) {
    std::fflush(nullptr);  // a child must not inherit (and print again) what stdout holds
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("cannot fork");
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      std::freopen(log.empty() ? "/dev/null" : log.c_str(), "w", stdout);
      std::freopen("/dev/null", "w", stderr);
      execv(args[0].c_str(), argv.data());
      _exit(127);
    }
    pids_.push_back(pid);
    return pid;
  }
  // True (and forgotten: it is not signalled again) when `pid` has exited.
  bool reaped(pid_t pid, int* status) {
    if (waitpid(pid, status, WNOHANG) != pid) return false;
    pids_.erase(std::remove(pids_.begin(), pids_.end(), pid), pids_.end());
    return true;
  }
  // Resident memory of them all, MB.
  double rss_mb_total() const {
    double total = 0;
    for (pid_t p : pids_) total += rss_mb(p);
    return total;
  }
  ~Processes() {
    for (pid_t p : pids_) kill(p, SIGTERM);
    for (pid_t p : pids_) {
      int status = 0;
      waitpid(p, &status, 0);
    }
  }

 private:
  std::vector<pid_t> pids_;
};

}  // namespace parex::bench

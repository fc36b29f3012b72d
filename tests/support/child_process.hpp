// A child process started by a test: its stdout read line by line with a timeout, and
// always stopped (SIGKILL) when the object goes away, so no test leaves a process behind.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace parex::test {

class ChildProcess {
 public:
  // Starts `program` with `args`; its stdout is piped to us, stderr is inherited.
  ChildProcess(const std::string& program, const std::vector<std::string>& args);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The next line of stdout, or nullopt when the timeout passes or the pipe closes.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // Every line until the output ends or the timeout passes, joined with newlines.
  std::string read_all(std::chrono::milliseconds timeout);
  // Reads lines until one equals `expected`; false on timeout or end of output.
  bool wait_for_line(const std::string& expected, std::chrono::milliseconds timeout);

  void kill_hard();  // SIGKILL and reap
  // Waits for the exit status; nullopt on timeout (the process keeps running).
  std::optional<int> wait_exit(std::chrono::milliseconds timeout);
  void close_stdin();
  // Writes one line to the child's stdin.
  void write_line(const std::string& line);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int in_fd_ = -1;
  std::string buffer_;
  bool reaped_ = false;
};

}  // namespace parex::test

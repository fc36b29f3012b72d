// The command performer: posix_spawn in a process group of its own, its output read without
// blocking on the agent's thread, its end (or its group's, after a cancel) seen with waitpid.
#include "parex/agents/command.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <optional>
#include <stdexcept>

extern char** environ;

namespace parex::agents {

namespace {

using Clock = std::chrono::steady_clock;

// Shell-like words: quotes group, a backslash escapes (outside single quotes).
std::vector<std::string> split_words(const std::string& text, const std::string& spec) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quote) {
      if (c == quote) {
        quote = 0;
      } else if (c == '\\' && quote == '"' && i + 1 < text.size()) {
        word += text[++i];
      } else {
        word += c;
      }
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (c == '\\' && i + 1 < text.size()) {
      word += text[++i];
      in_word = true;
    } else if (c == ' ' || c == '\t') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (quote) throw std::invalid_argument("--exec '" + spec + "': a quote (" + std::string(1, quote) + ") is not closed");
  if (in_word) words.push_back(word);
  return words;
}

// Each {placeholder} of a word: calls `f(name)` for it; text around is kept.
template <class F>
std::string expand_word(const std::string& word, F&& f) {
  std::string out;
  for (std::size_t i = 0; i < word.size(); ++i) {
    if (word[i] == '{') {
      const auto close = word.find('}', i);
      if (close != std::string::npos) {
        out += f(word.substr(i + 1, close - i - 1));
        i = close;
        continue;
      }
    }
    out += word[i];
  }
  return out;
}

std::string join(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : " ") + w;
  return s;
}

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

class CommandPerformer final : public Performer {
 public:
  CommandPerformer(const CommandRule& rule, const CommandOptions& options) : rule_(rule), options_(options) {}

  ~CommandPerformer() override {
    // Never an orphan: whatever is left of the group goes with the performer.
    if (pid_ > 0 && !reaped_) {  // (once reaped, its group was killed then: the id may be another's now)
      ::kill(-pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    close_pipes();
  }

  void start(const bus::Call& call) override {
    call_ = call;
    const std::vector<std::string> words = expand_command(rule_, call);
    command_ = join(words);
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
      failure_ = std::string("cannot make pipes: ") + std::strerror(errno);
      return;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attr, &none);     // the agent blocks SIGTERM in its threads: not the command
    posix_spawnattr_setsigdefault(&attr, &all);
    posix_spawnattr_setpgroup(&attr, 0);          // a group of its own: a cancel reaches its children
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

    std::vector<std::string> env_strings;
    for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
    std::string args;
    for (const auto& a : call.args) args += (args.empty() ? "" : " ") + a;
    env_strings.push_back("PAREX_RUN=" + call.run_id);
    env_strings.push_back("PAREX_STEP=" + std::to_string(call.step_id));
    env_strings.push_back("PAREX_ACTION=" + call.action);
    env_strings.push_back("PAREX_ARGS=" + args);
    env_strings.push_back("PAREX_DURATION=" + std::to_string(call.expected_duration));
    env_strings.push_back("PAREX_TIME_SCALE=" + std::to_string(options_.time_scale));
    env_strings.push_back("PAREX_AGENT=" + options_.agent_id);
    std::vector<char*> envp, argv;
    for (auto& s : env_strings) envp.push_back(s.data());
    envp.push_back(nullptr);
    std::vector<std::string> argv_strings = words;
    for (auto& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);

    pid_t pid = -1;
    const int rc = words.empty() ? ENOENT : ::posix_spawnp(&pid, argv[0], &actions, &attr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    ::close(out[1]);
    ::close(err[1]);
    out_ = out[0];
    err_ = err[0];
    set_nonblocking(out_);
    set_nonblocking(err_);
    if (rc != 0) {
      failure_ = "cannot run '" + command_ + "': " + std::strerror(rc);
      close_pipes();
      return;
    }
    pid_ = pid;
  }

  std::optional<Outcome> poll(double& progress) override {
    if (failure_) return Outcome{false, *failure_, std::nullopt};
    drain();
    progress = progress_;
    if (!reap()) return std::nullopt;
    drain();
    ::kill(-pid_, SIGKILL);  // what the command left running in its group goes with it
    progress = progress_;
    if (WIFEXITED(status_) && WEXITSTATUS(status_) == 0) return Outcome{true, message_, std::nullopt};
    std::string why = WIFEXITED(status_) ? "exit " + std::to_string(WEXITSTATUS(status_))
                                         : std::string("killed by signal ") + ::strsignal(WTERMSIG(status_));
    const std::string tail = stderr_tail();
    return Outcome{false, "'" + command_ + "': " + why + (tail.empty() ? "" : ": " + tail), std::nullopt};
  }

  void cancel() override {
    if (pid_ <= 0 || cancelled_) return;
    cancelled_ = true;
    kill_at_ = Clock::now() + options_.cancel_grace;
    ::kill(-pid_, SIGTERM);
  }

  bool stopped() override {
    if (pid_ <= 0) return true;
    drain();
    if (!killed_ && Clock::now() >= kill_at_) {
      killed_ = true;
      ::kill(-pid_, SIGKILL);
    }
    reap();
    // The group is gone once its leader is reaped and no process of it is left.
    return reaped_ && ::kill(-pid_, 0) != 0 && errno == ESRCH;
  }

  std::string message() const override { return message_; }

 private:
  bool reap() {
    if (reaped_) return true;
    const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
    if (r == pid_ || (r < 0 && errno == ECHILD)) reaped_ = true;
    return reaped_;
  }

  // Reads what is there on both pipes; complete stdout lines are taken as reports.
  void drain() {
    char buf[4096];
    for (ssize_t n; out_ >= 0 && (n = ::read(out_, buf, sizeof buf)) > 0;) {
      out_buf_.append(buf, static_cast<std::size_t>(n));
      for (auto nl = out_buf_.find('\n'); nl != std::string::npos; nl = out_buf_.find('\n')) {
        line(out_buf_.substr(0, nl));
        out_buf_.erase(0, nl + 1);
      }
    }
    for (ssize_t n; err_ >= 0 && (n = ::read(err_, buf, sizeof buf)) > 0;) {
      err_buf_.append(buf, static_cast<std::size_t>(n));
      if (err_buf_.size() > 4 * options_.stderr_tail) err_buf_.erase(0, err_buf_.size() - 2 * options_.stderr_tail);
    }
  }

  void line(const std::string& text) {
    if (text.rfind("progress ", 0) == 0) {
      try {
        progress_ = std::clamp(std::stod(text.substr(9)), 0.0, 1.0);
        return;
      } catch (const std::exception&) {
      }
    } else if (text.rfind("message ", 0) == 0) {
      message_ = text.substr(8, bus::kIdMax * 4);
      return;
    }
    std::clog << options_.agent_id << ": step " << call_.step_id << " (" << command_ << "): " << text << "\n";
  }

  std::string stderr_tail() const {
    std::string t = err_buf_;
    while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
    if (t.size() > options_.stderr_tail) t = "..." + t.substr(t.size() - options_.stderr_tail);
    for (auto& c : t) {
      if (c == '\n') c = ' ';
    }
    return t;
  }

  void close_pipes() {
    if (out_ >= 0) ::close(out_);
    if (err_ >= 0) ::close(err_);
    out_ = err_ = -1;
  }

  CommandRule rule_;
  CommandOptions options_;
  bus::Call call_;
  std::string command_;
  std::optional<std::string> failure_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
  bool cancelled_ = false;
  bool killed_ = false;
  Clock::time_point kill_at_{};
  int out_ = -1, err_ = -1;
  std::string out_buf_, err_buf_;
  double progress_ = 0.0;
  std::string message_;
};

}  // namespace

CommandRule parse_command_rule(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos) throw std::invalid_argument("--exec '" + spec + "': expected PATTERN=COMMAND, such as 'move r * *=./drive.sh {1} {2}'");
  CommandRule rule;
  rule.spec = spec;
  rule.pattern = bus::parse_capability(spec.substr(0, eq));
  rule.words = split_words(spec.substr(eq + 1), spec);
  if (rule.words.empty()) throw std::invalid_argument("--exec '" + spec + "': no command after '='");
  const std::size_t arity = rule.pattern.arg_patterns.size();
  for (const auto& w : rule.words) {
    expand_word(w, [&](const std::string& name) -> std::string {
      if (name == "run" || name == "step" || name == "0") return "";
      std::size_t used = 0;
      int n = -1;
      try {
        n = std::stoi(name, &used);
      } catch (const std::exception&) {
      }
      if (used != name.size() || n < 1) {
        throw std::invalid_argument("--exec '" + spec + "': unknown placeholder {" + name + "} (expected {0}, {1}.., {run} or {step})");
      }
      if (static_cast<std::size_t>(n) > arity) {
        throw std::invalid_argument("--exec '" + spec + "': {" + name + "} but the pattern has " + std::to_string(arity) + " argument(s)");
      }
      return "";
    });
  }
  return rule;
}

std::vector<std::string> expand_command(const CommandRule& rule, const bus::Call& call) {
  std::vector<std::string> out;
  for (const auto& w : rule.words) {
    out.push_back(expand_word(w, [&](const std::string& name) -> std::string {
      if (name == "run") return call.run_id;
      if (name == "step") return std::to_string(call.step_id);
      if (name == "0") return call.action;
      const auto n = static_cast<std::size_t>(std::stoi(name));
      return n <= call.args.size() ? call.args[n - 1] : "";
    }));
  }
  return out;
}

PerformerFactory command_performers(std::vector<CommandRule> rules, CommandOptions options, PerformerFactory otherwise) {
  auto shared = std::make_shared<const std::vector<CommandRule>>(std::move(rules));
  return [shared, options, otherwise](const bus::Call& call) -> std::unique_ptr<Performer> {
    for (const auto& r : *shared) {
      if (bus::matches(r.pattern, call.action, call.args)) return std::make_unique<CommandPerformer>(r, options);
    }
    if (otherwise) return otherwise(call);
    throw std::logic_error("no command for " + call.action + " and no other performer");
  };
}

}  // namespace parex::agents

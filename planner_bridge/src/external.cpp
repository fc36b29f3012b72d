// Running an external planner: fork, a process group of its own, /bin/sh -c with the command, a
// temporary directory as its working directory, stdout and stderr to files; on timeout SIGTERM
// to the group, SIGKILL a second later.
#include "parex/planner/external.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace parex::planner {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size())) s.replace(at, what.size(), with);
  return s;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string tail_lines(const std::string& text, std::size_t lines) {
  std::size_t at = text.size();
  while (at > 0 && (text[at - 1] == '\n' || text[at - 1] == '\r')) --at;
  const std::size_t end = at;
  for (std::size_t n = 0; at > 0; --at) {
    if (text[at - 1] == '\n' && ++n == lines) break;
  }
  return text.substr(at, end - at);
}

bool on_path(const std::string& binary) {
  if (binary.find('/') != std::string::npos) return access(binary.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (!dir.empty() && access((fs::path(dir) / binary).c_str(), X_OK) == 0) return true;
  }
  return false;
}

// What planners print when they have proven there is no plan.
bool says_unsolvable(const std::string& out) {
  static const std::regex unsolvable(R"((problem unsolvable|no solution|search exhausted|unsolvable|no plan (exists|found)))",
                                     std::regex::icase);
  return std::regex_search(out, unsolvable);
}

}  // namespace

ExternalPlanner external_planner(const std::string& spec, const std::string& binary) {
  if (spec.rfind("cmd:", 0) == 0) {
    const std::string command = spec.substr(4);
    if (command.find("{domain}") == std::string::npos || command.find("{problem}") == std::string::npos) {
      throw std::invalid_argument("--planner 'cmd:TEMPLATE': the template must name {domain} and {problem} (and {plan} if it writes a file)");
    }
    return {"cmd", command, command.find("{plan}") != std::string::npos};
  }
  // The usual command lines, as each planner's documentation gives them.
  struct Known {
    const char* name;
    const char* binary;
    const char* args;
    bool from_file;
  };
  static const Known known[] = {
      {"popf", "popf", "{domain} {problem}", false},
      {"optic", "optic-clp", "-N {domain} {problem}", false},
      {"tfd", "tfd", "{domain} {problem} {plan}", true},
      {"lpg", "lpg-td", "-o {domain} -f {problem} -n 1 -out {plan}", true},
      {"fd", "fast-downward.py", "--plan-file {plan} {domain} {problem} --alias lama-first", true},
  };
  for (const auto& k : known) {
    if (spec != k.name) continue;
    const std::string bin = binary.empty() ? k.binary : binary;
    if (!on_path(bin)) {
      throw std::invalid_argument("--planner " + spec + ": '" + bin + "' is not " +
                                  (binary.empty() ? "on PATH (give --planner-path)" : "an executable file"));
    }
    return {k.name, quoted(bin) + " " + k.args, k.from_file};
  }
  throw std::invalid_argument("--planner '" + spec + "': expected builtin, popf, optic, tfd, lpg, fd or cmd:TEMPLATE");
}

std::string extract_plan(const std::string& output) {
  static const std::regex timed(R"(^\s*[0-9]+(\.[0-9]*)?\s*:?\s*\([^()]+\)\s*(\[[^\]]*\]|[0-9.]+)?\s*(;.*)?$)");
  static const std::regex sequential(R"(^\s*\([^()]+\)\s*(;.*)?$)");
  static const std::regex lpg_duration(R"(\[D:\s*([0-9.eE+-]+)\s*;[^\]]*\])");
  static const std::regex next_plan(R"(^\s*;.*(plan found|solution found))", std::regex::icase);
  std::vector<std::string> best, current;
  double last_time = -1.0;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const bool is_timed = std::regex_match(line, timed);
    if (is_timed || std::regex_match(line, sequential)) {
      // A timed step earlier than the one before starts the next plan (they come in time order).
      const double t = is_timed ? std::strtod(line.c_str(), nullptr) : -1.0;
      if (is_timed && t + 1e-9 < last_time && !current.empty()) {
        best = std::move(current);
        current.clear();
      }
      last_time = t;
      current.push_back(std::regex_replace(line, lpg_duration, "[$1]"));
    } else if (std::regex_search(line, next_plan) && !current.empty()) {
      best = std::move(current);  // "; Plan found ...", ";;;; Solution Found": a plan begins
      current.clear();
      last_time = -1.0;
    } else if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == ';') {
      continue;  // blank lines and comments inside a plan
    } else if (!current.empty()) {
      best = std::move(current);
      current.clear();
      last_time = -1.0;
    }
  }
  if (!current.empty()) best = std::move(current);
  std::string out;
  for (const auto& l : best) out += l + "\n";
  return out;
}

ExternalOutcome run_external(const ExternalPlanner& planner, const std::string& domain, const std::string& problem,
                             std::chrono::milliseconds timeout, const std::function<void(double)>& progress) {
  ExternalOutcome o;
  const fs::path dir = fs::temp_directory_path() / ("parex-planner-" + std::to_string(getpid()) + "-" +
                                                    std::to_string(Clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  const fs::path plan_file = dir / "plan.txt";
  std::string command = planner.command;
  command = replace_all(command, "{domain}", quoted(fs::absolute(domain).string()));
  command = replace_all(command, "{problem}", quoted(fs::absolute(problem).string()));
  command = replace_all(command, "{plan}", quoted(plan_file.string()));
  const std::string out_path = (dir / "stdout.txt").string(), err_path = (dir / "stderr.txt").string();
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start the planner: fork failed");
  if (pid == 0) {
    setpgid(0, 0);  // a group of its own: the timeout reaches everything it starts
    if (chdir(dir.c_str()) != 0) _exit(126);
    if (!std::freopen(out_path.c_str(), "w", stdout) || !std::freopen(err_path.c_str(), "w", stderr)) _exit(126);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  int status = 0;
  bool done = false, timed_out = false;
  double last_progress = 0.0;
  while (!done) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      done = true;
      break;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (Clock::now() - t0 >= timeout) {
      timed_out = true;
      kill(-pid, SIGTERM);
      const auto grace = Clock::now() + std::chrono::seconds(1);
      while (waitpid(pid, &status, WNOHANG) != pid) {
        if (Clock::now() >= grace) {
          kill(-pid, SIGKILL);
          waitpid(pid, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      kill(-pid, SIGKILL);  // whatever it started and left behind
      break;
    }
    if (progress && elapsed - last_progress >= 1.0) {
      last_progress = elapsed;
      progress(elapsed);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  o.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string out = read_file(out_path), err = read_file(err_path);
  o.stderr_tail = tail_lines(err, 5);
  if (timed_out) {
    o.kind = ExternalOutcome::Kind::timed_out;
    o.message = "the planner found no plan within the time limit (" + std::to_string(timeout.count() / 1000.0).substr(0, 6) + " s)";
    return o;
  }
  std::string text;
  if (planner.plan_from_file) {
    // Anytime planners number their plans: plan.txt.1, plan.txt.2, ...; the last is the best.
    fs::path chosen = fs::exists(plan_file) ? plan_file : fs::path();
    int best = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("plan.txt.", 0) != 0) continue;
      try {
        const int n = std::stoi(name.substr(9));
        if (n > best) {
          best = n;
          chosen = e.path();
        }
      } catch (const std::exception&) {
      }
    }
    if (!chosen.empty()) text = read_file(chosen);
  } else {
    text = out;
  }
  o.plan = extract_plan(text);
  if (!o.plan.empty()) {
    o.kind = ExternalOutcome::Kind::plan;
    o.message = "the planner printed a plan of " + std::to_string(std::count(o.plan.begin(), o.plan.end(), '\n')) + " step(s)";
    return o;
  }
  if (says_unsolvable(out + "\n" + err)) {
    o.kind = ExternalOutcome::Kind::no_plan;
    o.message = "the planner says the problem is unsolvable";
    return o;
  }
  o.kind = ExternalOutcome::Kind::failed;
  o.message = o.exit_code == 0 ? "the planner exited 0 but printed no plan" : "the planner exited " + std::to_string(o.exit_code) + " without a plan";
  return o;
}

}  // namespace parex::planner

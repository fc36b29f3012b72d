// The client of a serving executor (parex-executor --serve), for mission controllers and
// parex-ctl: submit a plan, cancel a run, wait for it with feedback, read its status and its
// knowledge base. Plain DDS through the parex bus; every wait is bounded by the options'
// timeout unless a call says otherwise.
//
//   parex::client::Client c({.vendor = parex::bus::Vendor::cyclonedds, .domain_id = 7});
//   const std::string run = c.submit(parex::client::Submission::from_files("d.pddl", "p.pddl", "plan.txt"));
//   const parex::bus::PlanStatus end = c.wait(run, [](const parex::client::Feedback& f) { ... });
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "parex/bus/bus.hpp"

namespace parex::client {

// No daemon answered, a reply did not come in time, the daemon was lost, a file is unreadable.
class ClientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The daemon refused the request; what() is its located error (file:line:col).
class Rejected : public ClientError {
 public:
  using ClientError::ClientError;
};

struct Submission {
  std::string domain_name, domain;
  std::string problem_name, problem;
  std::string plan_name, plan;
  std::string mode;         // bt (default), timestamp, sequential
  std::string builder;      // compact (default), paper
  double time_scale = 0.0;  // wall seconds per plan second; 0: the daemon's default
  double deadline = 0.0;    // wall seconds since the epoch; 0: none
  bool concurrent = false;  // may run beside other runs

  // Reads the three files (their names go along, for the daemon's error messages). An empty
  // plan path (or text) asks the daemon to plan first, with its embedded planner.
  static Submission from_files(const std::string& domain, const std::string& problem, const std::string& plan);
  // The three texts as they are, with the names the daemon's messages give them.
  static Submission from_texts(std::string domain_name, std::string domain, std::string problem_name, std::string problem,
                               std::string plan_name, std::string plan);
};

struct ClientOptions {
  bus::Vendor vendor = bus::Vendor::fastdds;
  int domain_id = 0;
  std::string partition;
  std::chrono::milliseconds lease{1000};
  std::string daemon;                       // the daemon addressed; empty: the only one serving
  std::chrono::milliseconds timeout{10000}; // finding the daemon, and each reply
  std::string name;                         // how the daemon's log names us; empty: program@host:pid
  std::string security;                     // DDS Security credentials DIR/NAME (parex-keys); empty: none
  std::size_t keep_runs = 100;              // runs, replies and knowledge bases remembered (the newest)
  // A daemon that is lost and announced again within this long was renewing its participant
  // (parex-executor --renew-every): it is lost for good only after that.
  std::chrono::milliseconds daemon_grace{5000};
  // Told once per daemon that announces another parex release than this one's (a message naming
  // both); empty: written to stderr. Called on a DDS thread: keep it short.
  std::function<void(const std::string&)> on_version_mismatch;
};

// What wait() reports while a run goes on: the run's progress, or one step's new state.
struct Feedback {
  enum class Kind { plan, step };
  Kind kind = Kind::plan;
  bus::PlanStatus plan;
  bus::ActionStatus step;
};

class Client {
 public:
  explicit Client(ClientOptions options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // The live daemons of this domain and partition: waits up to the timeout for a first one,
  // then `settle` for others. Empty when none answers.
  std::vector<bus::DaemonInfo> daemons(std::chrono::milliseconds settle = std::chrono::milliseconds(300));
  // Sends the plan; returns the new run id once the daemon accepted it.
  std::string submit(const Submission& submission);
  // Asks the daemon running (or queueing) the run to cancel it; returns its answer.
  std::string cancel(const std::string& run_id);
  // Gives the running run a new goal (a PDDL goal formula, "(and (served t4) (at r1 home))"): the
  // daemon plans from where the world is, with the steps under way still running, and goes on
  // under a new run that adopts them (wait() follows it). Returns the daemon's answer; Rejected
  // when the goal is not of the run's problem (the error located in the goal text) or the run
  // is not running.
  std::string goal(const std::string& run_id, const std::string& goal);
  // Blocks until the run ends (its final status), calling `feedback` on this thread. A zero
  // timeout waits as long as the run takes; the daemon's loss ends the wait (ClientError). A
  // run that failed and was planned again is followed to the run that continues it: the status
  // returned is the last run's (its run_id says which).
  bus::PlanStatus wait(const std::string& run_id, const std::function<void(const Feedback&)>& feedback = {},
                       std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // The run's latest status, waiting up to `wait` for one to arrive.
  std::optional<bus::PlanStatus> status(const std::string& run_id, std::chrono::milliseconds wait);
  // Every run the daemons of this partition published (after `settle`).
  std::vector<bus::PlanStatus> runs(std::chrono::milliseconds settle = std::chrono::milliseconds(500));
  // The run's published knowledge base, waiting up to `wait` for it.
  std::optional<bus::KnowledgeState> facts(const std::string& run_id, std::chrono::milliseconds wait);

  // The latest report of each of the run's steps that parex/status still holds (its writers
  // keep their newest runs), by step id: waits up to `wait` for a first one, then `settle` for
  // the others. Each names its action ("(move r a b)") when its writer said it.
  std::vector<bus::ActionStatus> steps(const std::string& run_id, std::chrono::milliseconds wait = std::chrono::milliseconds(2000),
                                       std::chrono::milliseconds settle = std::chrono::milliseconds(300));

  // The daemon requests go to (resolved by the first submit or cancel).
  const std::string& daemon() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parex::client

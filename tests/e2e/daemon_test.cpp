// The daemon (parex-executor --serve) driven by parex-ctl, all as processes on loopback: each
// test starts a daemon, the agents it needs and parex-ctl commands, bounds every wait, and
// stops what it started (SIGTERM to the daemon, whose exit it checks; SIGKILL for the rest).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>

#include "child_process.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "e2e_support.hpp"
#include "parex/bt/trace.hpp"
#include "parex/pddl/knowledge_base.hpp"
#include "parex/pddl/loader.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

// Steps of `run` that `agent` reported RUNNING and then CANCELLED (a step it only held, won
// ahead of its start, is given back CANCELLED without ever running: not counted).
int cancelled_while_running(test::Collector<bus::ActionStatus>& statuses, const std::string& run, const std::string& agent) {
  std::map<int, int> seen;  // step -> bit 1 running, bit 2 cancelled
  for (const auto& s : statuses.samples()) {
    if (s.run_id != run || s.agent_id != agent) continue;
    if (s.state == bus::ActionState::running) seen[s.step_id] |= 1;
    if (s.state == bus::ActionState::cancelled) seen[s.step_id] |= 2;
  }
  int n = 0;
  for (const auto& [step, bits] : seen) n += bits == 3;
  return n;
}

using test::ChildProcess;
using test::kBidding;
using test::kBin;
using test::kSciRoc;

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("parex-daemon-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A daemon process, ready (it printed "serving as ...") when the constructor returns.
struct DaemonProcess {
  std::unique_ptr<ChildProcess> process;
  std::vector<std::string> log;  // its stdout, read so far

  DaemonProcess(const std::string& vendor, int domain, std::vector<std::string> extra) {
    std::vector<std::string> args{"--serve", "--dds", vendor, "--domain-id", std::to_string(domain)};
    args.insert(args.end(), extra.begin(), extra.end());
    process = std::make_unique<ChildProcess>(kBin + "/parex-executor", args);
    while (auto line = process->read_line(30s)) {
      log.push_back(*line);
      if (line->rfind("serving as ", 0) == 0) return;
    }
    ADD_FAILURE() << "the daemon did not report serving within 30 s" << daemons_here();
  }
  // When a daemon did not serve (a namesake already serves, say), the parex daemons on this host, as ps sees them.
  static std::string daemons_here() {
    ChildProcess ps("/bin/sh", {"-c", "ps -eo pid,ppid,etime,args | grep '[p]arex-executor --serve'"});
    return "\nparex daemons on this host (pid ppid elapsed args):\n" + ps.read_all(5s);
  }
  // SIGTERM; the exit status (-1 if it did not exit within the bound) and the rest of the log.
  int stop() {
    ::kill(process->pid(), SIGTERM);
    const std::string rest = process->read_all(20s);
    std::size_t start = 0;
    while (start < rest.size()) {
      const std::size_t end = rest.find('\n', start);
      log.push_back(rest.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return process->wait_exit(10s).value_or(-1);
  }
  // Index of the first log line that starts with `prefix`, or -1.
  int line_of(const std::string& prefix) const {
    for (std::size_t i = 0; i < log.size(); ++i) {
      if (log[i].rfind(prefix, 0) == 0) return static_cast<int>(i);
    }
    return -1;
  }
};

// parex-ctl with stderr merged into stdout.
std::unique_ptr<ChildProcess> ctl_process(const std::vector<std::string>& args) {
  std::vector<std::string> sh{"-c", "exec \"$0\" \"$@\" 2>&1", kBin + "/parex-ctl"};
  sh.insert(sh.end(), args.begin(), args.end());
  return std::make_unique<ChildProcess>("/bin/sh", sh);
}

struct CtlResult {
  int code = -1;
  std::string out;
};

CtlResult ctl(const std::vector<std::string>& args, std::chrono::seconds bound = 60s) {
  auto p = ctl_process(args);
  CtlResult r;
  r.out = p->read_all(bound);
  r.code = p->wait_exit(10s).value_or(-1);
  return r;
}

std::vector<std::string> sciroc(int robots) {
  const std::string n = std::to_string(robots);
  return {(kSciRoc / "domain.pddl").string(), (kSciRoc / ("problem-" + n + ".pddl")).string(), (kSciRoc / ("plan-" + n + ".plan")).string()};
}
std::vector<std::string> bidding(const std::string& plan = (kBidding / "plan.plan").string()) {
  return {(kBidding / "domain.pddl").string(), (kBidding / "problem.pddl").string(), plan};
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

std::unique_ptr<ChildProcess> zeta(const std::string& vendor, int domain) {
  return test::agent({"--fleet", (kBidding / "fast.yaml").string(), "--id", "zeta", "--dds", vendor, "--domain-id", std::to_string(domain),
                      "--time-scale", "0.05"});
}

}  // namespace

// Three plans submitted back to back with `parex-ctl submit --wait` (each as soon as the one
// before was accepted): all succeed, one at a time in submission order, each with its own run
// id and trace. Daemon on Cyclone DDS; agents and parex-ctl on Fast DDS.
TEST(Daemon, ThreePlansBackToBackRunInOrderEachWithItsOwnRunAndTrace) {
  const int d = test::domain::id();
  const fs::path traces = temp_dir("queue");
  auto agents = test::sciroc_agents("fastdds", d, 0.05);
  DaemonProcess daemon("cyclonedds", d, {"--time-scale", "0.05", "--trace-dir", traces.string(), "--wait-agents", "4"});
  std::vector<std::unique_ptr<ChildProcess>> clients;
  std::vector<std::string> runs;
  for (int robots : {1, 2, 3}) {
    // the second in sequential mode (checked in its trace below), the third with the paper's builder
    std::vector<std::string> extra{"--wait"};
    if (robots == 2) extra = {"--wait", "--mode", "sequential"};
    if (robots == 3) extra = {"--wait", "--builder", "paper"};
    clients.push_back(ctl_process(concat({"--domain-id", std::to_string(d), "submit"}, concat(sciroc(robots), extra))));
    const auto run = clients.back()->read_line(30s);
    ASSERT_TRUE(run.has_value()) << "submit " << robots << " printed no run id";
    ASSERT_EQ(run->size(), 36u) << *run;  // a UUID, not an error
    runs.push_back(*run);
  }
  EXPECT_EQ(std::set<std::string>(runs.begin(), runs.end()).size(), 3u);
  for (std::size_t i = 0; i < clients.size(); ++i) {
    const std::string out = clients[i]->read_all(120s);
    EXPECT_EQ(clients[i]->wait_exit(10s).value_or(-1), 0) << out;
    EXPECT_EQ(first_line(out).rfind("run " + runs[i] + " SUCCEEDED", 0), 0u) << out;
  }
  // status and list, from a client that joins afterwards (transient-local history)
  const CtlResult all = ctl({"--domain-id", std::to_string(d), "status"});
  EXPECT_EQ(all.code, 0) << all.out;
  for (const auto& run : runs) EXPECT_NE(all.out.find("run " + run + " SUCCEEDED"), std::string::npos) << all.out;
  const CtlResult list = ctl({"--dds", "cyclonedds", "--domain-id", std::to_string(d), "list"});
  EXPECT_NE(list.out.find("up to 1 run(s) at once, 3 finished"), std::string::npos) << list.out;
  ASSERT_EQ(daemon.stop(), 0);
  // one at a time, in the order submitted
  int last = -1;
  for (const auto& run : runs) {
    const int started = daemon.line_of("run " + run + " started");
    const int ended = daemon.line_of("run " + run + " SUCCEEDED");
    ASSERT_GE(started, 0) << run;
    EXPECT_GT(started, last) << run;
    EXPECT_GT(ended, started) << run;
    last = ended;
  }
  // each run's trace: every step started and ended once, under its own run id
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto records = bt::read_trace((traces / (runs[i] + ".jsonl")).string());
    const pddl::LoadedPlan plan = pddl::load_plan_files(sciroc(static_cast<int>(i) + 1)[0], sciroc(static_cast<int>(i) + 1)[1],
                                                        sciroc(static_cast<int>(i) + 1)[2]);
    std::map<std::string, int> events;
    for (const auto& r : records) {
      EXPECT_EQ(r.run, runs[i]);
      ++events[r.event];
    }
    EXPECT_EQ(events["start"], static_cast<int>(plan.ground.steps.size())) << runs[i];
    EXPECT_EQ(events["end"], static_cast<int>(plan.ground.steps.size())) << runs[i];
    // steps at once: sequential mode never overlaps; the tree (bt) does, with two or three robots
    std::set<int> open;
    std::size_t most = 0;
    for (const auto& r : records) {
      if (r.event == "start") open.insert(r.step);
      if (r.event == "end") open.erase(r.step);
      most = std::max(most, open.size());
    }
    if (i == 1) {
      EXPECT_EQ(most, 1u) << "the request's --mode sequential did not reach the run";
    } else if (i == 2) {
      EXPECT_GT(most, 1u);
    }
  }
  fs::remove_all(traces);
}

// A run cancelled mid-plan: its running step is cancelled at the agent, the run ends
// CANCELLED, and the daemon takes the next request. robot1 moves slowly: 4 s per plan s at
// fixed durations, so its first move (8 s) is still running when the cancel arrives, even on a
// loaded machine under the sanitizers (with drawn durations it once finished first in CI).
TEST(Daemon, CancelMidPlanCancelsRunningStepsAtTheAgentsAndTheNextRequestRuns) {
  const int d = test::domain::id();
  const fs::path traces = temp_dir("cancel");
  auto b = bus::make_bus(bus::Vendor::cyclonedds, {d, "", 1000ms});
  test::Collector<bus::ActionStatus> statuses;
  auto reader = b->reader<bus::ActionStatus>(statuses.handlers());
  auto robot1 = test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "--dds", "cyclonedds", "--domain-id",
                             std::to_string(d), "--time-scale", "4", "--durations", "fixed"});
  // zeta takes the next request's one step (move r home depot), and only that: with the
  // bidding fleet's "move * * *" it could win robot1's first move and finish it at once.
  std::ofstream(traces / "zeta.yaml") << "agents:\n  - id: zeta\n    can: [\"move r * *\"]\n    durations: fixed\n";
  auto fast = test::agent({"--fleet", (traces / "zeta.yaml").string(), "--id", "zeta", "--dds", "cyclonedds", "--domain-id", std::to_string(d),
                           "--time-scale", "0.05"});
  DaemonProcess daemon("cyclonedds", d, {"--trace-dir", traces.string(), "--wait-agents", "2"});
  const CtlResult submitted = ctl(concat({"--dds", "cyclonedds", "--domain-id", std::to_string(d), "submit"}, concat(sciroc(1), {"--time-scale", "4"})));
  ASSERT_EQ(submitted.code, 0) << submitted.out;
  const std::string run = first_line(submitted.out);
  ASSERT_TRUE(test::wait_for_trace_event(traces / (run + ".jsonl"), "start", 30s));
  const CtlResult cancelled = ctl({"--dds", "cyclonedds", "--domain-id", std::to_string(d), "cancel", run, "--wait"});
  EXPECT_EQ(cancelled.code, 0) << cancelled.out;
  EXPECT_NE(cancelled.out.find("run " + run + " CANCELLED"), std::string::npos) << cancelled.out;
  // the agent itself reported the step it was running as cancelled (and gave back the steps it
  // held for later, never started)
  for (int i = 0; i < 100 && cancelled_while_running(statuses, run, "robot1") == 0; ++i) std::this_thread::sleep_for(100ms);
  EXPECT_EQ(cancelled_while_running(statuses, run, "robot1"), 1);
  EXPECT_EQ(statuses.count_if([&](const bus::ActionStatus& s) { return s.run_id == run && s.state == bus::ActionState::succeeded; }), 0u);
  // the next request runs (a one-step plan zeta does quickly)
  const CtlResult next = ctl(concat({"--dds", "cyclonedds", "--domain-id", std::to_string(d), "submit"}, concat(bidding(), {"--wait", "--time-scale", "0.05"})));
  EXPECT_EQ(next.code, 0) << next.out;
  EXPECT_NE(next.out.find("SUCCEEDED: 1/1 steps"), std::string::npos) << next.out;
  reader.reset();
  ASSERT_EQ(daemon.stop(), 0);
  EXPECT_GE(daemon.line_of("run " + run + " CANCELLED"), 0);
  fs::remove_all(traces);
}

// Malformed requests are rejected with their location and the daemon keeps serving: bad
// PDDL, an unknown action, a plan that does not hold (VAL's check), a text over --max-text;
// then a run that fails (no capable agent), and still the next request runs.
TEST(Daemon, MalformedRequestsAreRejectedWithTheirLocationAndTheDaemonKeepsServing) {
  const int d = test::domain::id();
  const fs::path dir = temp_dir("bad");
  auto fast = zeta("fastdds", d);
  DaemonProcess daemon("fastdds", d, {"--max-text", "20000", "--wait-agents", "1", "--bid-timeout", "0.3", "--bid-retries", "0"});
  const std::vector<std::string> at{"--domain-id", std::to_string(d), "submit"};

  std::ofstream(dir / "broken.pddl") << "(define (domain move)\n  (:requirements :durative-actions)\n  (:action\n";
  const CtlResult broken = ctl(concat(at, {(dir / "broken.pddl").string(), bidding()[1], bidding()[2]}));
  EXPECT_EQ(broken.code, 2) << broken.out;
  EXPECT_NE(broken.out.find((dir / "broken.pddl").string() + ":3:3: error"), std::string::npos) << broken.out;

  std::ofstream(dir / "unknown.plan") << "; one step\n0.000: (teleport r home depot)  [2.000]\n";
  const CtlResult unknown = ctl(concat(at, bidding((dir / "unknown.plan").string())));
  EXPECT_EQ(unknown.code, 2) << unknown.out;
  EXPECT_NE(unknown.out.find((dir / "unknown.plan").string() + ":2:8: error: unknown action 'teleport'"), std::string::npos) << unknown.out;

  std::ofstream(dir / "invalid.plan") << "0.000: (move r depot home)  [2.000]\n";
  const CtlResult invalid = ctl(concat(at, bidding((dir / "invalid.plan").string())));
  EXPECT_EQ(invalid.code, 2) << invalid.out;
  EXPECT_NE(invalid.out.find((dir / "invalid.plan").string() + ":1: the plan is INVALID: step 0 (move r depot home)"), std::string::npos)
      << invalid.out;

  {
    std::ofstream big(dir / "big.plan");
    for (int i = 0; i < 400; ++i) big << "; padding padding padding padding padding padding padding\n";
    big << "0.000: (move r home depot)  [2.000]\n";
  }
  const CtlResult oversize = ctl(concat(at, bidding((dir / "big.plan").string())));
  EXPECT_EQ(oversize.code, 2) << oversize.out;
  EXPECT_NE(oversize.out.find("big.plan: the plan text is"), std::string::npos) << oversize.out;
  EXPECT_NE(oversize.out.find("over this daemon's limit of 20000 bytes (--max-text)"), std::string::npos) << oversize.out;

  // accepted, but no agent here can ask for orders (zeta only moves): the run fails, the daemon goes on
  const CtlResult failing = ctl(concat(at, concat(sciroc(1), {"--wait"})));
  EXPECT_EQ(failing.code, 1) << failing.out;
  EXPECT_NE(failing.out.find("FAILED"), std::string::npos) << failing.out;
  EXPECT_NE(failing.out.find("no agent bid for (ask_order robot1 table_a)"), std::string::npos) << failing.out;

  EXPECT_FALSE(daemon.process->wait_exit(0ms).has_value()) << "the daemon exited";
  const CtlResult good = ctl(concat(at, concat(bidding(), {"--wait", "--time-scale", "0.05"})));
  EXPECT_EQ(good.code, 0) << good.out;
  ASSERT_EQ(daemon.stop(), 0);
  int rejected = 0;
  for (const auto& line : daemon.log) rejected += line.rfind("rejected request", 0) == 0;
  EXPECT_EQ(rejected, 4);
  fs::remove_all(dir);
}

// Two daemons in different partitions of one domain never see each other's requests.
TEST(Daemon, DaemonsInDifferentPartitionsNeverSeeEachOthersRequests) {
  const int d = test::domain::id();
  DaemonProcess alpha("cyclonedds", d, {"--partition", "fleet-a", "--name", "alpha"});
  DaemonProcess beta("fastdds", d, {"--partition", "fleet-b", "--name", "beta"});
  const std::string id = std::to_string(d);
  const CtlResult list_a = ctl({"--domain-id", id, "--partition", "fleet-a", "list"});
  EXPECT_EQ(list_a.code, 0) << list_a.out;
  EXPECT_NE(list_a.out.find("daemon alpha"), std::string::npos) << list_a.out;
  EXPECT_EQ(list_a.out.find("beta"), std::string::npos) << list_a.out;
  const CtlResult list_b = ctl({"--dds", "cyclonedds", "--domain-id", id, "--partition", "fleet-b", "list"});
  EXPECT_NE(list_b.out.find("daemon beta"), std::string::npos) << list_b.out;
  EXPECT_EQ(list_b.out.find("alpha"), std::string::npos) << list_b.out;
  // addressed by name across the partition line: nobody answers
  const CtlResult across = ctl(concat({"--domain-id", id, "--partition", "fleet-a", "--daemon", "beta", "--timeout", "3", "submit"}, bidding()));
  EXPECT_EQ(across.code, 2) << across.out;
  EXPECT_NE(across.out.find("no daemon named 'beta' answered"), std::string::npos) << across.out;
  // a request in fleet-a reaches alpha only
  const CtlResult sent = ctl(concat({"--domain-id", id, "--partition", "fleet-a", "submit"}, bidding()));
  EXPECT_EQ(sent.code, 0) << sent.out;
  ASSERT_EQ(alpha.stop(), 0);
  ASSERT_EQ(beta.stop(), 0);
  EXPECT_GE(alpha.line_of("accepted request"), 0);
  EXPECT_EQ(beta.line_of("accepted request"), -1);
  EXPECT_EQ(beta.line_of("rejected request"), -1);
}

// `parex-ctl facts` after a run shows every goal fact true: the knowledge base as the daemon
// published it on parex/facts after the last happening.
TEST(Daemon, FactsAfterARunShowTheGoalFactsTrue) {
  const int d = test::domain::id();
  auto agents = test::sciroc_agents("cyclonedds", d, 0.05);
  DaemonProcess daemon("cyclonedds", d, {"--time-scale", "0.05", "--wait-agents", "4"});
  const std::string id = std::to_string(d);
  const CtlResult run = ctl(concat({"--domain-id", id, "submit"}, concat(sciroc(2), {"--wait"})));
  ASSERT_EQ(run.code, 0) << run.out;
  const std::string run_id = first_line(run.out);
  const CtlResult facts = ctl({"--dds", "cyclonedds", "--domain-id", id, "facts", run_id});
  ASSERT_EQ(facts.code, 0) << facts.out;
  const pddl::LoadedPlan plan = pddl::load_plan_files(sciroc(2)[0], sciroc(2)[1], sciroc(2)[2]);
  pddl::ConditionReads goal;
  pddl::collect_reads(plan.task.goal(), goal);
  ASSERT_FALSE(goal.positive.empty());
  std::set<std::string> shown;
  std::istringstream lines(facts.out);
  for (std::string line; std::getline(lines, line);) shown.insert(line);
  for (auto f : goal.positive) EXPECT_TRUE(shown.count(plan.task.fact_name(f))) << plan.task.fact_name(f) << " missing in\n" << facts.out;
  EXPECT_NE(facts.out.find("after " + std::to_string(2 * plan.ground.steps.size()) + " happening(s)"), std::string::npos) << facts.out;
  // the same state as a PDDL problem (parex-ctl problem): it reads back with the domain, and its
  // :init satisfies the goal the run reached
  const fs::path state = fs::temp_directory_path() / ("parex-state-" + std::to_string(::getpid()) + ".pddl");
  const CtlResult problem = ctl({"--dds", "cyclonedds", "--domain-id", id, "problem", run_id, sciroc(2)[0], sciroc(2)[1], "-o", state.string()});
  ASSERT_EQ(problem.code, 0) << problem.out;
  const pddl::Task now = pddl::load_task(pddl::load_source(sciroc(2)[0]), pddl::load_source(state.string()));
  const pddl::KnowledgeBase kb(now);
  EXPECT_TRUE(kb.holds(now.goal())) << problem.out;
  std::set<std::string> in_init;
  for (auto f : now.initial_facts()) in_init.insert(now.fact_name(f));
  std::set<std::string> shown_facts;
  for (const auto& line : shown) {
    if (line.rfind("(", 0) == 0 && line.rfind("(=", 0) != 0) shown_facts.insert(line);
  }
  EXPECT_EQ(in_init, shown_facts);
  fs::remove(state);
  // the spy shows the daemon, alive, with its one finished run
  ChildProcess spy(kBin + "/parex-spy", {"--once", "--json", "--dds", "cyclonedds", "--domain-id", id, "--wait", "1"});
  const auto view = nlohmann::json::parse(spy.read_all(20s));
  ASSERT_EQ(view["daemons"].size(), 1u) << view.dump();
  EXPECT_TRUE(view["daemons"][0]["alive"].get<bool>());
  EXPECT_EQ(view["daemons"][0]["finished"].get<int>(), 1);
  EXPECT_EQ(spy.wait_exit(5s).value_or(-1), 0);
  ASSERT_EQ(daemon.stop(), 0);
}

// SIGTERM with one run going and one queued: the running step is cancelled at its agent, both
// runs end CANCELLED on parex/plan, the daemon exits 0.
TEST(Daemon, SigtermCancelsTheRunningStepsAnswersQueuedRunsAndExitsZero) {
  const int d = test::domain::id();
  const fs::path traces = temp_dir("sigterm");
  auto b = bus::make_bus(bus::Vendor::fastdds, {d, "", 1000ms});
  test::Collector<bus::PlanStatus> plans;
  test::Collector<bus::ActionStatus> statuses;
  auto plan_reader = b->reader<bus::PlanStatus>(plans.handlers());
  auto status_reader = b->reader<bus::ActionStatus>(statuses.handlers());
  auto robot1 = test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "--domain-id", std::to_string(d),
                             "--time-scale", "4", "--durations", "fixed"});  // the first move takes 8 s
  DaemonProcess daemon("fastdds", d, {"--time-scale", "4", "--trace-dir", traces.string(), "--wait-agents", "1"});
  const std::vector<std::string> at{"--domain-id", std::to_string(d), "submit"};
  const CtlResult first = ctl(concat(at, sciroc(1)));
  const CtlResult second = ctl(concat(at, sciroc(1)));
  ASSERT_EQ(first.code, 0) << first.out;
  ASSERT_EQ(second.code, 0) << second.out;
  const std::string running = first_line(first.out), queued = first_line(second.out);
  ASSERT_TRUE(test::wait_for_trace_event(traces / (running + ".jsonl"), "start", 30s));
  ASSERT_EQ(daemon.stop(), 0);
  auto ended = [&](const std::string& run) {
    return [&, run](const bus::PlanStatus& p) { return p.run_id == run && p.state == bus::PlanState::cancelled; };
  };
  for (int i = 0; i < 50 && (plans.count_if(ended(running)) == 0 || plans.count_if(ended(queued)) == 0); ++i) std::this_thread::sleep_for(100ms);
  EXPECT_EQ(plans.count_if(ended(running)), 1u);
  EXPECT_EQ(plans.count_if(ended(queued)), 1u);
  for (int i = 0; i < 50 && cancelled_while_running(statuses, running, "robot1") == 0; ++i) std::this_thread::sleep_for(100ms);
  EXPECT_EQ(cancelled_while_running(statuses, running, "robot1"), 1);
  EXPECT_GE(daemon.line_of("run " + queued + " CANCELLED: the daemon stopped before it started"), 0);
  status_reader.reset();
  plan_reader.reset();
  fs::remove_all(traces);
}

// A second daemon of the same name in the same partition would accept every request too (and
// run it twice): it refuses to start, exit 2, naming the first one.
TEST(Daemon, ASecondDaemonOfTheSameNameRefusesToServe) {
  const int d = test::domain::id();
  DaemonProcess first("cyclonedds", d, {"--name", "kitchen"});
  ChildProcess second("/bin/sh", {"-c", "exec \"$0\" \"$@\" 2>&1", kBin + "/parex-executor", "--serve", "--name", "kitchen", "--domain-id",
                                  std::to_string(d)});
  const std::string out = second.read_all(30s);
  EXPECT_EQ(second.wait_exit(10s).value_or(-1), 2) << out;
  EXPECT_NE(out.find("a daemon named 'kitchen' already serves here (pid " + std::to_string(first.process->pid())), std::string::npos) << out;
  ASSERT_EQ(first.stop(), 0);
}

// A daemon SIGKILLed in the middle of a run and started again at once, under the same name,
// serves the next request (its predecessor is gone, not a namesake to refuse). Both vendors.
class DaemonRestart : public ::testing::TestWithParam<std::string> {};

TEST_P(DaemonRestart, ADaemonKilledAndStartedAgainAtOnceServesTheNextRequest) {
  const std::string vendor = GetParam();
  const int d = test::domain::id();
  const std::string id = std::to_string(d);
  auto robot1 = test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "--dds", vendor, "--domain-id", id, "--time-scale",
                             "0.02", "--durations", "fixed"});
  auto diners = test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "diners", "--dds", vendor, "--domain-id", id, "--time-scale",
                             "0.02", "--durations", "fixed"});
  auto first = std::make_unique<DaemonProcess>(vendor, d, std::vector<std::string>{"--name", "phoenix", "--time-scale", "0.02", "--wait-agents", "2"});
  const CtlResult submitted = ctl(concat({"--dds", vendor, "--domain-id", id, "submit"}, sciroc(1)));
  ASSERT_EQ(submitted.code, 0) << submitted.out;
  std::this_thread::sleep_for(300ms);  // under way
  first->process->kill_hard();
  first.reset();
  DaemonProcess second(vendor, d, {"--name", "phoenix", "--time-scale", "0.02", "--wait-agents", "2"});
  const CtlResult again = ctl(concat({"--dds", vendor, "--domain-id", id, "submit"}, concat(sciroc(1), {"--wait"})), 120s);
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("SUCCEEDED"), std::string::npos) << again.out;
  EXPECT_EQ(second.stop(), 0);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DaemonRestart, ::testing::Values("fastdds", "cyclonedds"));

// A run that has not ended by its deadline is cancelled: its running step at the agent, the
// run CANCELLED, the message naming the deadline.
TEST(Daemon, ARunPastItsDeadlineIsCancelled) {
  const int d = test::domain::id();
  auto robot1 = test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "--dds", "cyclonedds", "--domain-id",
                             std::to_string(d), "--time-scale", "2"});
  DaemonProcess daemon("cyclonedds", d, {"--time-scale", "2", "--wait-agents", "1"});
  const CtlResult r = ctl(concat({"--dds", "cyclonedds", "--domain-id", std::to_string(d), "submit"}, concat(sciroc(1), {"--deadline", "2", "--wait"})));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("CANCELLED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("deadline passed"), std::string::npos) << r.out;
  ASSERT_EQ(daemon.stop(), 0);
}

// A request with a domain and a problem and no plan: the daemon plans it first (embedded
// planner, on a checker thread) and runs the plan; an unsolvable one is rejected, saying so.
TEST(Daemon, ARequestWithoutAPlanIsPlannedFirstAndRun) {
  const int d = test::domain::id();
  auto agents = test::sciroc_agents("cyclonedds", d, 0.02, {"--durations", "fixed"});
  DaemonProcess daemon("cyclonedds", d, {"--time-scale", "0.02", "--wait-agents", "4"});
  const std::string id = std::to_string(d);
  const auto problem = sciroc(3);
  // No --timeout: without a plan, parex-ctl waits for the daemon's planning (75 s, not 10).
  const CtlResult run = ctl({"--dds", "cyclonedds", "--domain-id", id, "submit", problem[0], problem[1], "--wait"}, 150s);
  ASSERT_EQ(run.code, 0) << run.out;
  const std::string run_id = first_line(run.out);
  // The goal holds at the end: the daemon's knowledge base, read back as a problem.
  const fs::path state = fs::temp_directory_path() / ("parex-planned-" + std::to_string(::getpid()) + ".pddl");
  const CtlResult now = ctl({"--dds", "cyclonedds", "--domain-id", id, "problem", run_id, problem[0], problem[1], "-o", state.string()});
  ASSERT_EQ(now.code, 0) << now.out;
  const pddl::Task end = pddl::load_task(pddl::load_source(problem[0]), pddl::load_source(state.string()));
  EXPECT_TRUE(pddl::KnowledgeBase(end).holds(end.goal()));
  fs::remove(state);
  const fs::path planner_data = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "planner";
  const CtlResult none = ctl({"--dds", "cyclonedds", "--domain-id", id, "submit", (planner_data / "cellar-domain.pddl").string(),
                              (planner_data / "cellar-one-match.pddl").string()}, 150s);
  EXPECT_EQ(none.code, 2) << none.out;
  EXPECT_NE(none.out.find("cellar-one-match.pddl: no plan"), std::string::npos) << none.out;
  ASSERT_EQ(daemon.stop(), 0);
}

TEST(Daemon, WithReplanAFailedRunIsPlannedAgainAndTheClientFollowsIt) {
  const int d = test::domain::id();
  const std::string id = std::to_string(d);
  // The road home -> depot is closed: the daemon's own plan takes it, fails, and is planned again.
  ChildProcess agent(kBin + "/parex-agent", {"--id", "zeta", "--can", "move r * *", "--fail-on", "move r home depot", "--domain-id", id,
                                             "--time-scale", "0.05", "--durations", "fixed"});
  DaemonProcess daemon("fastdds", d, {"--time-scale", "0.05", "--wait-agents", "1", "--replan=builtin", "--max-replans", "2"});
  const fs::path data = fs::path(PAREX_SOURCE_DIR) / "tests" / "data";
  const CtlResult run = ctl({"--domain-id", id, "submit", (data / "bidding" / "domain.pddl").string(),
                             (data / "replan" / "problem.pddl").string(), "--wait"}, 150s);
  ASSERT_EQ(run.code, 0) << run.out;
  const std::string first = first_line(run.out);
  // The summary names the run that reached the goal: another one.
  const auto at = run.out.find("run ", first.size());
  ASSERT_NE(at, std::string::npos) << run.out;
  const std::string last = run.out.substr(at + 4, first.size());
  EXPECT_NE(last, first) << run.out;
  EXPECT_NE(run.out.find("run " + last + " SUCCEEDED"), std::string::npos) << run.out;
  const CtlResult status = ctl({"--domain-id", id, "status", first});
  EXPECT_NE(status.out.find("replanned as run " + last), std::string::npos) << status.out;
  ASSERT_EQ(daemon.stop(), 0);
  bool noted = false;
  for (const auto& l : daemon.log) noted = noted || l.find("planned again: it goes on as run " + last) != std::string::npos;
  EXPECT_TRUE(noted) << "the daemon's log does not say the run goes on as " << last;
}


// A fourth table's order arrives mid-run: `parex-ctl goal RUN '(and ... (paid table_d))'`. The
// daemon plans from where the world is with the steps under way still running, and the new run
// adopts them: nothing is cancelled and nothing runs twice (the agents' own tallies add up to the
// steps the chain started), the new plan serves all four tables, and the chained trace
// re-validates against the new goal. A goal that names an unknown object is rejected, located.
class DaemonGoal : public ::testing::TestWithParam<std::string> {};

TEST_P(DaemonGoal, AFourthTablesOrderMidRunIsPlannedForAndTheRobotsUnderWayGoOn) {
  const int d = test::domain::id();
  const std::string id = std::to_string(d), vendor = GetParam();
  const fs::path traces = temp_dir("goal-" + vendor);
  auto agents = test::sciroc_agents(vendor, d, 0.1, {"--durations", "fixed"});
  DaemonProcess daemon(vendor, d, {"--time-scale", "0.1", "--trace-dir", traces.string(), "--wait-agents", "4"});
  const fs::path problem = fs::path(PAREX_SOURCE_DIR) / "tests" / "data" / "goal" / "problem.pddl";
  const CtlResult submitted = ctl({"--dds", vendor, "--domain-id", id, "submit", (kSciRoc / "domain.pddl").string(), problem.string(),
                                   (kSciRoc / "plan-2.plan").string()});
  ASSERT_EQ(submitted.code, 0) << submitted.out;
  const std::string run = first_line(submitted.out);
  ASSERT_EQ(run.size(), 36u) << submitted.out;
  const fs::path trace = traces / (run + ".jsonl");
  ASSERT_TRUE(test::wait_for_trace_event(trace, "end", 30s)) << "the run never ended a step";
  const CtlResult bad = ctl({"--dds", vendor, "--domain-id", id, "goal", run, "(and (paid table_z))"});
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("goal:1:12: error"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("table_z"), std::string::npos) << bad.out;
  // A ")" that would close the goal and add a section of its own is not one formula.
  const CtlResult injected = ctl({"--dds", vendor, "--domain-id", id, "goal", run, "(paid table_a)) (:metric minimize (total-time)"});
  EXPECT_EQ(injected.code, 2) << injected.out;
  EXPECT_NE(injected.out.find("goal:1:"), std::string::npos) << injected.out;
  const std::string goal = "(and (paid table_a) (paid table_b) (paid table_c) (paid table_d))";
  const CtlResult changed = ctl({"--dds", vendor, "--domain-id", id, "goal", run, goal, "--wait"}, 120s);
  ASSERT_EQ(changed.code, 0) << changed.out;
  EXPECT_NE(changed.out.find("replanning run " + run + " for the new goal"), std::string::npos) << changed.out;
  EXPECT_EQ(changed.out.find("run " + run + " SUCCEEDED"), std::string::npos) << "the first run did not hand over:\n" << changed.out;
  EXPECT_NE(changed.out.find(" SUCCEEDED"), std::string::npos) << changed.out;

  int starts = 0, cancels = 0;
  std::vector<std::pair<int, int>> adopted;
  std::string new_goal;
  std::set<std::string> runs;
  for (const auto& r : bt::read_trace(trace.string())) {
    if (r.event == "replan") {
      adopted = r.adopted;
      new_goal = r.goal;
      continue;
    }
    runs.insert(r.run);
    starts += r.event == "start";
    cancels += r.event == "cancel";
  }
  EXPECT_EQ(runs.size(), 2u);
  EXPECT_EQ(new_goal, goal);
  EXPECT_EQ(cancels, 0);
  EXPECT_FALSE(adopted.empty()) << "nothing was under way when the goal came";
  // The chain replays as one execution and reaches the new goal, table_d paid.
  test::ChildProcess check(kBin + "/parex-plan", {"check-trace", (kSciRoc / "domain.pddl").string(), problem.string(), trace.string()});
  const std::string verdict = check.read_all(30s);
  EXPECT_EQ(check.wait_exit(10s).value_or(-1), 0) << verdict;
  EXPECT_NE(verdict.find("the goal changed during the chain"), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("OK: "), std::string::npos) << verdict;
  ASSERT_EQ(daemon.stop(), 0);
  // The agents' own tallies: every step the chain started ran once, nothing more.
  int tally = 0;
  for (auto& a : agents) {
    ::kill(a->pid(), SIGTERM);
    const std::string said = a->read_all(20s);
    const auto at = said.find("stopped after ");
    ASSERT_NE(at, std::string::npos) << said;
    tally += std::stoi(said.substr(at + 14));
  }
  EXPECT_EQ(tally, starts);
  fs::remove_all(traces);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DaemonGoal, ::testing::Values("fastdds", "cyclonedds"), [](const auto& info) { return info.param; });

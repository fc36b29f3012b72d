// parex-spy: the live fleet on a DDS domain — agents with their capabilities and state, serving
// executors, plan runs, every step's state, the latest calls and bids. Refreshes in place on a terminal;
// --once prints one snapshot after a discovery wait; --json for scripts. Works on either vendor.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "parex/bus/bus.hpp"
#include "parex/cli/signals.hpp"

namespace {

using namespace parex;

struct Snapshot {
  std::map<std::string, std::pair<bus::AgentInfo, bool>> agents;  // id -> info, alive
  std::map<std::string, std::pair<bus::DaemonInfo, bool>> daemons;  // name -> info, alive
  std::map<std::string, bus::PlanStatus> plans;
  std::map<std::pair<std::string, int>, bus::ActionStatus> steps;
  std::deque<bus::Call> calls;
  std::deque<bus::Bid> bids;
};

class Spy {
 public:
  explicit Spy(bus::Bus& b) {
    agents_ = b.reader<bus::AgentInfo>({[this](const bus::AgentInfo& a) {
                                          std::lock_guard l(m_);
                                          s_.agents[a.agent_id] = {a, true};
                                        },
                                        [this](const bus::AgentInfo& a) {
                                          std::lock_guard l(m_);
                                          s_.agents[a.agent_id].second = false;
                                        }});
    daemons_ = b.reader<bus::DaemonInfo>({[this](const bus::DaemonInfo& d) {
                                            std::lock_guard l(m_);
                                            s_.daemons[d.name] = {d, true};
                                          },
                                          [this](const bus::DaemonInfo& d) {
                                            std::lock_guard l(m_);
                                            s_.daemons[d.name].second = false;
                                          }});
    plans_ = b.reader<bus::PlanStatus>({[this](const bus::PlanStatus& p) {
                                          std::lock_guard l(m_);
                                          s_.plans[p.run_id] = p;
                                        },
                                        {}});
    steps_ = b.reader<bus::ActionStatus>({[this](const bus::ActionStatus& st) {
                                            std::lock_guard l(m_);
                                            auto [it, inserted] = s_.steps.try_emplace({st.run_id, st.step_id}, st);
                                            // states only move forward, whoever wrote them
                                            if (!inserted && bus::is_forward(it->second.state, st.state)) it->second = st;
                                          },
                                          {}});
    calls_ = b.reader<bus::Call>({[this](const bus::Call& c) {
                                    std::lock_guard l(m_);
                                    s_.calls.push_back(c);
                                    if (s_.calls.size() > 10) s_.calls.pop_front();
                                  },
                                  {}});
    bids_ = b.reader<bus::Bid>({[this](const bus::Bid& c) {
                                  std::lock_guard l(m_);
                                  s_.bids.push_back(c);
                                  if (s_.bids.size() > 10) s_.bids.pop_front();
                                },
                                {}});
  }
  ~Spy() {
    daemons_.reset();
    agents_.reset();
    plans_.reset();
    steps_.reset();
    calls_.reset();
    bids_.reset();
  }
  Snapshot snapshot() {
    std::lock_guard l(m_);
    return s_;
  }

 private:
  std::mutex m_;
  Snapshot s_;
  std::unique_ptr<bus::Reader<bus::AgentInfo>> agents_;
  std::unique_ptr<bus::Reader<bus::DaemonInfo>> daemons_;
  std::unique_ptr<bus::Reader<bus::PlanStatus>> plans_;
  std::unique_ptr<bus::Reader<bus::ActionStatus>> steps_;
  std::unique_ptr<bus::Reader<bus::Call>> calls_;
  std::unique_ptr<bus::Reader<bus::Bid>> bids_;
};

std::string caps_text(const bus::AgentInfo& a) {
  std::string s;
  for (const auto& c : a.capabilities) s += (s.empty() ? "" : ", ") + bus::to_string(c);
  return s;
}

std::string to_json(const Snapshot& s) {
  nlohmann::ordered_json j;
  j["agents"] = nlohmann::ordered_json::array();
  for (const auto& [id, a] : s.agents) {
    nlohmann::ordered_json caps = nlohmann::ordered_json::array();
    for (const auto& c : a.first.capabilities) caps.push_back(bus::to_string(c));
    j["agents"].push_back({{"id", id}, {"state", bus::to_string(a.first.state)}, {"alive", a.second}, {"run", a.first.run_id},
                           {"step", a.first.current_step}, {"capabilities", caps}});
  }
  j["daemons"] = nlohmann::ordered_json::array();
  for (const auto& [name, d] : s.daemons) {
    j["daemons"].push_back({{"name", name}, {"alive", d.second}, {"host", d.first.host}, {"pid", d.first.pid}, {"max_runs", d.first.max_runs},
                            {"running", d.first.running}, {"queued", d.first.queued}, {"finished", d.first.runs_finished}});
  }
  j["runs"] = nlohmann::ordered_json::array();
  for (const auto& [id, p] : s.plans) {
    j["runs"].push_back({{"run", id}, {"state", bus::to_string(p.state)}, {"total", p.steps_total}, {"succeeded", p.steps_succeeded},
                         {"running", p.steps_running}, {"failed", p.steps_failed}, {"message", p.message}});
  }
  j["steps"] = nlohmann::ordered_json::array();
  for (const auto& [key, st] : s.steps) {
    j["steps"].push_back({{"run", key.first}, {"step", key.second}, {"state", bus::to_string(st.state)}, {"agent", st.agent_id},
                          {"call", st.call_id}, {"progress", st.progress}});
  }
  j["calls"] = nlohmann::ordered_json::array();
  for (const auto& c : s.calls) {
    j["calls"].push_back({{"run", c.run_id}, {"step", c.step_id}, {"call", c.call_id}, {"kind", bus::to_string(c.kind)},
                          {"action", c.action}, {"args", c.args}, {"target", c.target_agent}});
  }
  j["bids"] = nlohmann::ordered_json::array();
  for (const auto& b : s.bids) j["bids"].push_back({{"run", b.run_id}, {"step", b.step_id}, {"call", b.call_id}, {"agent", b.agent_id}, {"cost", b.cost}});
  return j.dump(2);
}

std::string to_text(const Snapshot& s) {
  std::string o = fmt::format("agents ({})\n", s.agents.size());
  for (const auto& [id, a] : s.agents) {
    o += fmt::format("  {:<16} {:<8} {:<5} {}\n", id, bus::to_string(a.first.state), a.second ? "alive" : "LOST", caps_text(a.first));
  }
  if (!s.daemons.empty()) o += fmt::format("daemons ({})\n", s.daemons.size());
  for (const auto& [name, d] : s.daemons) {
    o += fmt::format("  {:<16} {:<5} {} pid {}: {} running, {} queued, {} finished\n", name, d.second ? "alive" : "LOST", d.first.host,
                     d.first.pid, d.first.running.size(), d.first.queued.size(), d.first.runs_finished);
  }
  o += fmt::format("plan runs ({})\n", s.plans.size());
  for (const auto& [id, p] : s.plans) {
    o += fmt::format("  {}  {:<9} {}/{} done, {} running, {} failed {}\n", id, bus::to_string(p.state), p.steps_succeeded, p.steps_total,
                     p.steps_running, p.steps_failed, p.message);
  }
  std::map<std::string, std::vector<const bus::ActionStatus*>> active;
  for (const auto& [key, st] : s.steps) {
    if (st.state != bus::ActionState::pending && st.state != bus::ActionState::succeeded) active[key.first].push_back(&st);
  }
  for (const auto& [run, list] : active) {
    o += fmt::format("steps in progress or ended badly, run {}\n", run);
    for (const auto* st : list) o += fmt::format("  {:>4}  {:<10} {:<16} {:.0f}%\n", st->step_id, bus::to_string(st->state), st->agent_id, 100 * st->progress);
  }
  o += "latest calls\n";
  for (const auto& c : s.calls) {
    std::string args;
    for (const auto& a : c.args) args += " " + a;
    o += fmt::format("  {:<13} step {:>3} ({}{}) {}\n", bus::to_string(c.kind), c.step_id, c.action, args, c.target_agent);
  }
  o += "latest bids\n";
  for (const auto& b : s.bids) o += fmt::format("  step {:>3} {:<16} cost {:.3f}\n", b.step_id, b.agent_id, b.cost);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parex-spy: live view of agents, plan runs, steps, calls and bids on a DDS domain"};
  std::string vendor = "fastdds", partition;
  int domain = 0;
  bool once = false, json = false;
  double wait = 2.0, period = 0.5;
  app.add_option("--dds", vendor, "DDS vendor")->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  app.add_option("--domain-id", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--partition", partition, "DDS partition (the fleet's namespace)");
  app.add_flag("--once", once, "print one snapshot and exit");
  app.add_flag("--json", json, "print JSON instead of text");
  app.add_option("--wait", wait, "seconds of discovery before the (first) snapshot")->check(CLI::Range(0.0, 600.0))->capture_default_str();
  app.add_option("--period", period, "seconds between refreshes")->check(CLI::Range(0.05, 600.0))->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    std::atomic<bool> stop{false};
    cli::SignalWaiter signals([&](int) { stop = true; });
    bus::BusOptions bo;
    bo.domain_id = domain;
    bo.partition = partition;
    auto b = bus::make_bus(bus::parse_vendor(vendor), bo);
    Spy spy(*b);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
    while (!stop && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const bool tty = isatty(STDOUT_FILENO);
    do {
      const auto s = spy.snapshot();
      const std::string out = json ? to_json(s) : to_text(s);
      if (!once && tty) fmt::print("\033[H\033[2J");
      fmt::print("{}\n", out);
      std::fflush(stdout);
      if (once) break;
      const auto next = std::chrono::steady_clock::now() + std::chrono::duration<double>(period);
      while (!stop && std::chrono::steady_clock::now() < next) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } while (!stop);
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-spy: error: {}\n", e.what());
    return 2;
  }
}

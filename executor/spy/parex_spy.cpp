// parex-spy: the live fleet on a DDS domain — agents with their capabilities and state, serving
// executors, plan runs, every step's state, the latest calls and bids. Refreshes in place on a terminal;
// --once prints one snapshot after a discovery wait; --json for scripts; --web [ADDR:]PORT serves
// it as a live page (server-sent events; read-only; loopback unless an address is given).
// Works on either vendor.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <httplib.h>

#include <algorithm>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "parex/bt/groot.hpp"
#include "parex/bus/bus.hpp"
#include "parex/bus/recent.hpp"
#include "parex/cli/domain_ports.hpp"
#include "parex/cli/signals.hpp"
#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "web_assets.hpp"

namespace {

using namespace parex;

struct Snapshot {
  std::map<std::string, std::pair<bus::AgentInfo, bool>> agents;  // id -> info, alive
  std::map<std::string, std::pair<bus::DaemonInfo, bool>> daemons;  // name -> info, alive
  std::map<std::string, bus::PlanStatus> plans;
  std::map<std::pair<std::string, int>, bus::ActionStatus> steps;
  std::deque<bus::Call> calls;
  std::deque<bus::Bid> bids;
  std::map<std::pair<std::string, int>, std::string> texts;  // (run, step) -> "(move r1 a b)", from the calls or the statuses
  std::map<std::pair<std::string, int>, double> started;     // (run, step) -> its first RUNNING sample's time
};

class Spy {
 public:
  // Shows the newest keep_runs runs (by first sight): older runs' plans, steps and texts go.
  explicit Spy(bus::Bus& b) : keep_(b.options().keep_runs) {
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
    // Per-run topics: readers made again now and then (bus::RotatingReader), or Fast DDS keeps
    // every run's instances; repeats only move states forward.
    plans_ = std::make_unique<bus::RotatingReader<bus::PlanStatus>>(b, keep_, [](const bus::PlanStatus& p) { return p.run_id; },
                                                                    bus::ReaderHandlers<bus::PlanStatus>{[this](const bus::PlanStatus& p) {
                                          std::lock_guard l(m_);
                                          if (!seen(p.run_id)) return;
                                          auto [it, inserted] = s_.plans.try_emplace(p.run_id, p);
                                          // an end is final, whatever arrives after it (a repeat, from a reader made again)
                                          if (!inserted && it->second.state <= bus::PlanState::running) it->second = p;
                                        },
                                        {}});
    steps_ = std::make_unique<bus::RotatingReader<bus::ActionStatus>>(b, keep_, [](const bus::ActionStatus& st) { return st.run_id; },
                                                                      bus::ReaderHandlers<bus::ActionStatus>{[this](const bus::ActionStatus& st) {
                                            std::lock_guard l(m_);
                                            if (!seen(st.run_id)) return;
                                            if (st.state == bus::ActionState::running) {
                                              s_.started.try_emplace({st.run_id, st.step_id}, st.start_time);
                                            }
                                            // Its action, from the status when no call for it was seen (the spy came late).
                                            if (!st.action.empty()) s_.texts.try_emplace({st.run_id, st.step_id}, st.action);
                                            auto [it, inserted] = s_.steps.try_emplace({st.run_id, st.step_id}, st);
                                            // states only move forward, whoever wrote them
                                            if (!inserted && bus::is_forward(it->second.state, st.state)) it->second = st;
                                          },
                                          {}});
    // The fleet's calls and those addressed to single agents (their channels).
    calls_ = b.call_reader_for({[this](const bus::Call& c) {
                                    std::lock_guard l(m_);
                                    on_call(c);
                                  },
                                  {}},
                                 {"*"});
    bids_ = b.reader<bus::Bid>({[this](const bus::Bid& c) {
                                  std::lock_guard l(m_);
                                  s_.bids.push_back(c);
                                  if (s_.bids.size() > 10) s_.bids.pop_front();
                                },
                                {}});
    bid_batches_ = b.reader<bus::BidBatch>({[this](const bus::BidBatch& batch) {
                                              std::lock_guard l(m_);
                                              for (const auto& i : batch.bids) s_.bids.push_back(bus::Bid{batch.run_id, i.step_id, i.call_id, batch.agent_id, i.cost});
                                              while (s_.bids.size() > 10) s_.bids.pop_front();
                                            },
                                            {}});
  }
  ~Spy() {
    daemons_.reset();
    agents_.reset();
    plans_.reset();
    steps_.reset();
    calls_.reset();
    bid_batches_.reset();
    bids_.reset();
  }
  Snapshot snapshot() {
    std::lock_guard l(m_);
    return s_;
  }

 private:
  // Under m_: notes a run; past keep_ runs the oldest is forgotten. False for a sample of a run
  // already forgotten (a late one): it is not shown again.
  bool seen(const std::string& run_id) {
    if (run_id.empty()) return true;
    if (std::find(runs_.begin(), runs_.end(), run_id) != runs_.end()) return true;
    if (forgotten_.count(run_id)) return false;
    runs_.push_back(run_id);
    if (runs_.size() > keep_) {
      const std::string old = runs_.front();
      runs_.pop_front();
      forgotten_.try_emplace(old, true);
      s_.plans.erase(old);
      bus::erase_run(s_.steps, old);
      bus::erase_run(s_.texts, old);
      bus::erase_run(s_.started, old);
    }
    return true;
  }

  std::mutex m_;
  Snapshot s_;
  std::size_t keep_;
  std::deque<std::string> runs_;                     // shown, oldest first
  bus::RecentMap<std::string, bool> forgotten_{10000};  // run ids no longer shown
  std::unique_ptr<bus::Reader<bus::AgentInfo>> agents_;
  std::unique_ptr<bus::Reader<bus::DaemonInfo>> daemons_;
  std::unique_ptr<bus::RotatingReader<bus::PlanStatus>> plans_;
  std::unique_ptr<bus::RotatingReader<bus::ActionStatus>> steps_;
  std::unique_ptr<bus::Reader<bus::Call>> calls_;
  std::unique_ptr<bus::Reader<bus::BidBatch>> bid_batches_;
  // Under m_.
  void on_call(const bus::Call& c) {
    s_.calls.push_back(c);
    if (s_.calls.size() > 10) s_.calls.pop_front();
    if (seen(c.run_id)) s_.texts[{c.run_id, c.step_id}] = bus::action_text(c);
  }
  std::unique_ptr<bus::Reader<bus::Bid>> bids_;
};

std::string caps_text(const bus::AgentInfo& a) {
  std::string s;
  for (const auto& c : a.capabilities) s += (s.empty() ? "" : ", ") + bus::to_string(c);
  return s;
}

// The tree of a plan given with --plan, with each node's state in the latest run of that many steps.
struct PlanView {
  pddl::LoadedPlan loaded;
  graph::PlanGraph graph;
  bt::GrootTree tree;
};

std::string node_label(const bt::GrootNode& n, const PlanView& p) {
  using K = bt::GrootNode::Kind;
  switch (n.kind) {
    case K::sequence: return "Sequence";
    case K::parallel: return "Parallel";
    case K::always_success: return "AlwaysSuccess";
    case K::wait: return "Wait for step " + std::to_string(n.step) + " " + bt::to_string(n.wait_for);
    case K::singleton: return "Action " + std::to_string(n.step) + " " + p.graph.steps()[static_cast<std::size_t>(n.step)].text;
    default: return "";
  }
}

nlohmann::ordered_json tree_json(const Snapshot& s, const PlanView& p) {
  // The latest run with as many steps as the plan: its steps' states as records.
  const bus::PlanStatus* run = nullptr;
  for (const auto& [id, ps] : s.plans) {
    if (static_cast<std::size_t>(ps.steps_total) == p.loaded.ground.steps.size() && (!run || ps.start_time > run->start_time)) run = &ps;
  }
  std::vector<bt::StepRecord> records(p.loaded.ground.steps.size());
  if (run) {
    for (auto it = s.steps.lower_bound({run->run_id, 0}); it != s.steps.end() && it->first.first == run->run_id; ++it) {
      if (it->first.second < 0 || static_cast<std::size_t>(it->first.second) >= records.size()) continue;
      auto& r = records[static_cast<std::size_t>(it->first.second)];
      switch (it->second.state) {
        case bus::ActionState::running: r.state = bt::StepState::running, r.start = 0; break;
        case bus::ActionState::succeeded: r.state = bt::StepState::succeeded, r.start = r.done = r.end = 0; break;
        case bus::ActionState::failed: r.state = bt::StepState::failed, r.start = 0; break;
        case bus::ActionState::cancelled: r.state = bt::StepState::cancelled, r.start = 0; break;
        default: break;
      }
    }
  }
  const auto statuses = bt::groot_statuses(p.tree, records, run != nullptr);
  // The action units shown as one node each: their insides are the runtime's business.
  nlohmann::ordered_json nodes = nlohmann::ordered_json::array();
  std::map<int, int> shown;  // tree index -> shown index
  std::vector<int> todo{0};
  std::vector<int> order;
  while (!todo.empty()) {
    const int i = todo.back();
    todo.pop_back();
    shown[i] = static_cast<int>(order.size());
    order.push_back(i);
    const auto& n = p.tree.nodes[static_cast<std::size_t>(i)];
    if (n.kind == bt::GrootNode::Kind::singleton) continue;
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) todo.push_back(*c);
  }
  for (int i : order) {
    const auto& n = p.tree.nodes[static_cast<std::size_t>(i)];
    nlohmann::ordered_json children = nlohmann::ordered_json::array();
    if (n.kind != bt::GrootNode::Kind::singleton)
      for (int c : n.children) children.push_back(shown.at(c));
    nodes.push_back({{"label", node_label(n, p)}, {"status", static_cast<int>(statuses[static_cast<std::size_t>(i)])}, {"children", children}});
  }
  return {{"run", run ? run->run_id : ""}, {"nodes", nodes}};
}

nlohmann::ordered_json snapshot_json(const Snapshot& s, const PlanView* plan) {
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
                         {"running", p.steps_running}, {"failed", p.steps_failed}, {"message", p.message}, {"start", p.start_time},
                         {"end", p.end_time}});
  }
  j["steps"] = nlohmann::ordered_json::array();
  for (const auto& [key, st] : s.steps) {
    auto text = s.texts.find(key);
    auto started = s.started.find(key);
    j["steps"].push_back({{"run", key.first}, {"step", key.second}, {"state", bus::to_string(st.state)}, {"agent", st.agent_id},
                          {"call", st.call_id}, {"progress", st.progress}, {"start", started == s.started.end() ? 0.0 : started->second},
                          {"end", st.end_time},
                          {"work", st.work_time}, {"message", st.message}, {"text", text == s.texts.end() ? "" : text->second}});
  }
  j["calls"] = nlohmann::ordered_json::array();
  for (const auto& c : s.calls) {
    j["calls"].push_back({{"run", c.run_id}, {"step", c.step_id}, {"call", c.call_id}, {"kind", bus::to_string(c.kind)},
                          {"action", c.action}, {"args", c.args}, {"target", c.target_agent}});
  }
  j["bids"] = nlohmann::ordered_json::array();
  for (const auto& b : s.bids) j["bids"].push_back({{"run", b.run_id}, {"step", b.step_id}, {"call", b.call_id}, {"agent", b.agent_id}, {"cost", b.cost}});
  j["now"] = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  if (plan) j["tree"] = tree_json(s, *plan);
  return j;
}

std::string to_json(const Snapshot& s) { return snapshot_json(s, nullptr).dump(2); }

// --web [ADDR:]PORT -> (address, port); throws std::invalid_argument.
std::pair<std::string, int> parse_listen(const std::string& spec) {
  std::string address = "127.0.0.1", port = spec;
  if (const auto colon = spec.rfind(':'); colon != std::string::npos) {
    address = spec.substr(0, colon);
    port = spec.substr(colon + 1);
  }
  int p = 0;
  try {
    std::size_t used = 0;
    p = std::stoi(port, &used);
    if (used != port.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("--web: '" + spec + "' is not [ADDRESS:]PORT");
  }
  if (p < 1 || p > 65535 || address.empty()) throw std::invalid_argument("--web: '" + spec + "' is not [ADDRESS:]PORT");
  return {address, p};
}

// The live page: GET / and /app.js (shipped in the binary), /api/snapshot (JSON), /events (a
// snapshot every period, as server-sent events). Anything else is 404; nothing is written.
int serve_web(Spy& spy, const std::string& spec, double period, const PlanView* plan, const std::atomic<bool>& stop) {
  const auto [address, port] = parse_listen(spec);
  httplib::Server web;
  web.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(spy::kIndexHtml, "text/html; charset=utf-8"); });
  web.Get("/app.js", [](const httplib::Request&, httplib::Response& res) { res.set_content(spy::kAppJs, "text/javascript; charset=utf-8"); });
  web.Get("/api/snapshot", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(snapshot_json(spy.snapshot(), plan).dump(), "application/json");
  });
  web.Get("/events", [&](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider("text/event-stream", [&](std::size_t, httplib::DataSink& sink) {
      const std::string event = "data: " + snapshot_json(spy.snapshot(), plan).dump() + "\n\n";
      if (!sink.write(event.data(), event.size())) return false;
      const auto next = std::chrono::steady_clock::now() + std::chrono::duration<double>(period);
      while (!stop && std::chrono::steady_clock::now() < next) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      return !stop.load();
    });
  });
  web.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    res.set_content(fmt::format("{} {}: HTTP {} (parex-spy serves /, /app.js, /api/snapshot and /events, read-only)\n", req.method, req.path, res.status), "text/plain");
  });
  if (!web.bind_to_port(address.c_str(), port)) {
    fmt::print(stderr, "parex-spy: error: cannot listen on {}:{}\n", address, port);
    return 2;
  }
  fmt::print("parex-spy: the live view is at http://{}:{}/\n", address, port);
  std::fflush(stdout);
  std::thread server([&] { web.listen_after_bind(); });
  while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  web.stop();
  server.join();
  return 0;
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
    for (const auto* st : list) {
      const auto text = s.texts.find({run, st->step_id});
      o += fmt::format("  {:>4}  {:<10} {:<16} {:3.0f}%  {}{}\n", st->step_id, bus::to_string(st->state), st->agent_id, 100 * st->progress,
                       text == s.texts.end() ? "(?)" : text->second,
                       st->message.empty() ? "" : "  " + st->message.substr(0, st->message.find('\n')));
    }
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
  std::string web, security;
  std::vector<std::string> plan_files;
  app.add_option("--dds", vendor, "DDS vendor")->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  app.add_option("--domain-id", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--partition", partition, "DDS partition (the fleet's namespace)");
  std::size_t keep_runs = 100;
  app.add_option("--keep-runs", keep_runs, "runs shown (the newest; older ones are forgotten)")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--security", security, "DDS Security: the credentials DIR/NAME that parex-keys made (the same files on both vendors)");
  app.add_flag("--once", once, "print one snapshot and exit");
  app.add_flag("--json", json, "print JSON instead of text");
  app.add_option("--wait", wait, "seconds of discovery before the (first) snapshot")->check(CLI::Range(0.0, 600.0))->capture_default_str();
  app.add_option("--period", period, "seconds between refreshes")->check(CLI::Range(0.05, 600.0))->capture_default_str();
  app.add_option("--web", web, "serve the live view as a web page on [ADDRESS:]PORT (default address 127.0.0.1)");
  app.add_option("--plan", plan_files, "DOMAIN PROBLEM PLAN: the web view also shows this plan's behaviour tree, node by node")
      ->expected(3)
      ->check(CLI::ExistingFile);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  cli::warn_if_ephemeral_ports("parex-spy", domain);
  try {
    std::atomic<bool> stop{false};
    cli::SignalWaiter signals([&](int) { stop = true; });
    bus::BusOptions bo;
    bo.domain_id = domain;
    bo.partition = partition;
    bo.keep_runs = keep_runs;
    bo.security = security;
    std::optional<PlanView> plan;
    if (!plan_files.empty()) {
      auto loaded = pddl::load_plan_files(plan_files[0], plan_files[1], plan_files[2]);
      auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
      auto tree = bt::groot_tree(bt::build_tree("compact", g), g);
      plan.emplace(PlanView{std::move(loaded), std::move(g), std::move(tree)});
    }
    if (!web.empty()) parse_listen(web);  // a bad address fails before DDS starts
    auto b = bus::make_bus(bus::parse_vendor(vendor), bo);
    Spy spy(*b);
    if (!web.empty()) return serve_web(spy, web, period, plan ? &*plan : nullptr, stop);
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
  } catch (const pddl::ParseError& e) {
    fmt::print(stderr, "{}\n", e.formatted());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-spy: error: {}\n", e.what());
    return 2;
  }
}

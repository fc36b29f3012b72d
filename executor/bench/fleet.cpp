// parex-bench fleet (see fleet.hpp).
#include "fleet.hpp"

#include <fmt/core.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "parex/dispatch/dds_dispatcher.hpp"
#include "parex/dispatch/plan_run.hpp"
#include "floor.hpp"
#include "parex/sim/lattice.hpp"
#include "processes.hpp"
#include "rss.hpp"

namespace parex::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Row {
  std::string vendor, kind;
  int agents = 0, width = 0, steps = 0;
  double time_scale = 0.0;
  double critical_path = 0.0, makespan = 0.0, bound = 0.0;
  double hop_p50_ms = 0.0, hop_p99_ms = 0.0;
  double cpu_us_per_step = 0.0;
  double executor_rss_mb = 0.0, agent_rss_mb = 0.0;
  double discovery_s = 0.0;
  bool ok = false;
  std::string failure;
};

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

// The agent processes of one row.
class AgentFleet {
 public:
  AgentFleet(const FleetOptions& o, const sim::Lattice& l, int agents, const std::string& vendor, int domain, double scale) {
    const std::string exe = o.bin_dir + "/parex-agent";
    // The fleet as a file: each process takes its share of the agents by id.
    const std::string fleet_file = (std::filesystem::path(o.out_dir) / "fleet-agents.yaml").string();
    {
      std::ofstream f(fleet_file);
      f << "# written by parex-bench fleet\nagents:\n";
      for (int i = 0; i < agents; ++i) {
        f << "  - id: " << sim::lattice_agent_id(i) << "\n    durations: fixed\n    can: [";
        const auto caps = sim::lattice_capabilities(l, i);
        for (std::size_t c = 0; c < caps.size(); ++c) f << (c ? ", " : "") << '"' << caps[c] << '"';
        f << "]\n";
      }
    }
    const int per = std::max(1, o.agents_per_process);
    for (int first = 0; first < agents; first += per) {
      std::vector<std::string> args{exe, "--fleet", fleet_file, "--dds", vendor, "--domain-id", std::to_string(domain), "--time-scale",
                                    fmt::format("{}", scale), "--lease", std::to_string(o.lease_ms), "--id"};
      for (int i = first; i < std::min(agents, first + per); ++i) args.push_back(sim::lattice_agent_id(i));
      processes_.start(std::move(args));  // their "ready" lines go nowhere
    }
  }
  // Resident memory of the agent processes, per agent.
  double rss_mb_per_agent(int agents) const { return agents > 0 ? processes_.rss_mb_total() / agents : 0.0; }

 private:
  Processes processes_;
};

Row run_row(const FleetOptions& o, const std::string& vendor, const std::string& kind, int agents, int steps, double scale, int domain) {
  Row row;
  row.vendor = vendor;
  row.kind = kind;
  row.agents = agents;
  row.time_scale = scale;
  sim::Lattice l;
  l.width = o.width > 0 ? o.width : agents;
  row.width = l.width;
  l.depth = std::max(1, steps / l.width);
  l.robot_bound = kind == "robot-bound";
  row.steps = l.width * l.depth;
  const auto files = sim::make_lattice(l);
  auto loaded = pddl::load_plan_texts("lattice-domain.pddl", files.domain, "lattice-problem.pddl", files.problem, "lattice.plan", files.plan);
  const auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
  row.critical_path = graph::critical_path(g, graph::planned_durations(g)).bound;

  auto b = bus::make_bus(bus::parse_vendor(vendor), {domain, "", std::chrono::milliseconds(o.lease_ms), {}});
  dispatch::DispatchOptions dopt;
  dopt.run_id = bt::new_run_id();
  dopt.time_scale = scale;
  dopt.bid_ahead = o.bid_ahead;
  dopt.direct_calls = o.direct_calls;
  dopt.max_bidders = o.max_bidders;
  dopt.ask_all_up_to = o.ask_all_up_to;
  dopt.batch_award = o.batch_award;
  dopt.batch_calls = o.batch_calls;
  dispatch::DdsDispatcher d(*b, dopt);
  const auto spawned = Clock::now();
  AgentFleet fleet(o, l, agents, vendor, domain, scale);
  if (!d.wait_for_agents(agents, std::chrono::seconds(120))) {
    int answered = 0;
    for (const auto& a : d.agents()) answered += a.alive && a.answered_ping;
    row.failure = fmt::format("{} of {} agents answered within 120 s", answered, agents);
    return row;
  }
  row.discovery_s = std::chrono::duration<double>(Clock::now() - spawned).count();
  auto plans = b->writer<bus::PlanStatus>();
  auto facts = b->writer<bus::KnowledgeState>();
  dispatch::PlanRunSettings rs;
  rs.run_id = dopt.run_id;
  rs.plans = plans.get();
  rs.facts = facts.get();
  std::ofstream trace;
  if (!o.trace_dir.empty()) {
    std::filesystem::create_directories(o.trace_dir);
    trace.open(o.trace_dir + "/" + vendor + "-" + kind + "-" + std::to_string(agents) + "-" + std::to_string(row.steps) + ".jsonl");
    rs.trace = &trace;
  }
  const double cpu0 = cpu_seconds();
  const auto out = dispatch::run_plan(d, loaded, g, rs);
  row.cpu_us_per_step = (cpu_seconds() - cpu0) * 1e6 / row.steps;
  row.executor_rss_mb = rss_mb(0);
  row.agent_rss_mb = fleet.rss_mb_per_agent(agents);
  if (!out.result.success) {
    row.failure = out.result.failure;
    return row;
  }
  row.ok = true;
  row.makespan = out.metrics.makespan;
  row.bound = out.metrics.bound;
  std::vector<double> hops;
  for (const auto& s : out.result.steps) {
    if (s.start >= 0 && s.done >= 0 && s.work >= 0) hops.push_back((s.done - s.start - s.work) * scale * 1000.0);
  }
  std::sort(hops.begin(), hops.end());
  if (!hops.empty()) {
    row.hop_p50_ms = hops[hops.size() / 2];
    row.hop_p99_ms = hops[std::min(hops.size() - 1, static_cast<std::size_t>(static_cast<double>(hops.size()) * 0.99))];
  }
  return row;
}

Row floor_row(const FleetOptions& o, const std::string& vendor, int agents, int steps, double scale, int domain) {
  Row row;
  row.vendor = vendor;
  row.kind = "floor";
  row.agents = agents;
  row.time_scale = scale;
  const int width = o.width > 0 ? o.width : agents;  // one echo agent per column
  row.width = width;
  const int depth = std::max(1, steps / width);
  row.steps = width * depth;
  row.critical_path = depth;  // one plan second per layer
  const auto f = run_floor(bus::parse_vendor(vendor), width, depth, scale, domain, o.lease_ms, o.self_exe, std::min(width, o.agents_per_process));
  row.discovery_s = f.discovery_s;
  if (!f.ok) {
    row.failure = f.failure;
    return row;
  }
  row.ok = true;
  row.makespan = row.bound = f.makespan;
  row.hop_p50_ms = f.hop_p50_ms;
  row.hop_p99_ms = f.hop_p99_ms;
  return row;
}

void write_svg(const std::string& path, const std::vector<Row>& rows) {
  const int bar = 26, gap = 8, left = 330, width = 820;
  const int height = static_cast<int>(rows.size()) * (bar + gap) + 60;
  double top = 1.05;
  for (const auto& r : rows) {
    if (r.ok) top = std::max(top, r.makespan / r.critical_path);
  }
  const auto x = [&](double ratio) { return left + (ratio - 1.0) / (top - 1.0) * (width - left - 40); };
  std::ofstream o(path);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"Helvetica\" font-size=\"11\">\n";
  o << "<text x=\"10\" y=\"18\" font-size=\"13\">makespan / plan critical path (1.0 = no overhead)</text>\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const int y = 34 + static_cast<int>(i) * (bar + gap);
    o << fmt::format("<text x=\"10\" y=\"{}\">{} {} agents, {} steps, {}, scale {}</text>\n", y + bar / 2 + 4, r.vendor, r.agents, r.steps, r.kind,
                     r.time_scale);
    if (!r.ok) {
      o << fmt::format("<text x=\"{}\" y=\"{}\" fill=\"#b00\">failed</text>\n", left, y + bar / 2 + 4);
      continue;
    }
    const double ratio = r.makespan / r.critical_path;
    o << fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.1f}\" height=\"{}\" fill=\"#4a7ab0\"/>\n", left, y, std::max(1.0, x(ratio) - left), bar);
    o << fmt::format("<text x=\"{:.1f}\" y=\"{}\">{:.4f}</text>\n", x(ratio) + 4, y + bar / 2 + 4, ratio);
  }
  o << "</svg>\n";
}

}  // namespace

int run_fleet(const FleetOptions& o) {
  std::filesystem::create_directories(o.out_dir);
  std::vector<Row> rows;
  fmt::print("fleet: lattices of fixed 1 plan s steps, {}, {} agent(s) per process, executor in this process, lease {} ms\n",
             o.width > 0 ? fmt::format("{} columns", o.width) : std::string("one column per agent"), o.agents_per_process, o.lease_ms);
  fmt::print("{:<10} {:<15} {:>6} {:>6} {:>6} {:>9} {:>9} {:>8} {:>10} {:>10} {:>9} {:>9} {:>9} {:>9}\n", "vendor", "kind", "agents", "steps", "scale",
             "critical", "makespan", "ratio", "hop p50", "hop p99", "cpu/step", "exec MB", "agent MB", "discover");
  int failures = 0;
  for (const auto& vendor : o.vendors) {
    for (double scale : o.time_scales) {
      for (int steps : o.steps) {
        for (int agents : o.agents) {
          std::vector<std::string> kinds = o.kinds;
          if (o.floor) kinds.insert(kinds.begin(), "floor");
          for (const auto& kind : kinds) {
            fmt::print(stderr, "running {} {} agents {} steps {} scale {} ...\n", vendor, agents, steps, kind, scale);
            Row r = kind == "floor" ? floor_row(o, vendor, agents, steps, scale, o.domain_id) : run_row(o, vendor, kind, agents, steps, scale, o.domain_id);
            if (!r.ok) {
              ++failures;
              fmt::print("{:<10} {:<15} {:>6} {:>6} {:>6}  FAILED: {}\n", r.vendor, r.kind, r.agents, r.steps, r.time_scale, r.failure);
            } else if (r.kind == "floor") {  // no executor: no CPU or memory of its own to show
              fmt::print("{:<10} {:<15} {:>6} {:>6} {:>6} {:>9.3f} {:>9.3f} {:>8.4f} {:>7.2f} ms {:>7.2f} ms {:>9} {:>9} {:>9} {:>7.2f} s\n", r.vendor,
                         r.kind, r.agents, r.steps, r.time_scale, r.critical_path, r.makespan, r.makespan / r.critical_path, r.hop_p50_ms,
                         r.hop_p99_ms, "-", "-", "-", r.discovery_s);
            } else {
              fmt::print("{:<10} {:<15} {:>6} {:>6} {:>6} {:>9.3f} {:>9.3f} {:>8.4f} {:>7.2f} ms {:>7.2f} ms {:>6.0f} us {:>6.1f} MB {:>6.1f} MB {:>7.2f} s\n",
                         r.vendor, r.kind, r.agents, r.steps, r.time_scale, r.critical_path, r.makespan, r.makespan / r.critical_path,
                         r.hop_p50_ms, r.hop_p99_ms, r.cpu_us_per_step, r.executor_rss_mb, r.agent_rss_mb, r.discovery_s);
            }
            std::fflush(stdout);
            rows.push_back(std::move(r));
          }
        }
      }
    }
  }
  std::ofstream csv(std::filesystem::path(o.out_dir) / "fleet.csv");
  csv << "vendor,kind,agents,steps,time_scale,critical_path,makespan,bound,ratio,hop_p50_ms,hop_p99_ms,cpu_us_per_step,executor_rss_mb,"
         "agent_rss_mb,discovery_s,agents_per_process,lease_ms,ok,width\n";
  for (const auto& r : rows) {
    csv << fmt::format("{},{},{},{},{},{:.3f},{:.3f},{:.3f},{:.5f},{:.3f},{:.3f},{:.1f},{:.1f},{:.1f},{:.3f},{},{},{},{}\n", r.vendor, r.kind, r.agents,
                       r.steps, r.time_scale, r.critical_path, r.makespan, r.bound, r.ok ? r.makespan / r.critical_path : 0.0, r.hop_p50_ms,
                       r.hop_p99_ms, r.cpu_us_per_step, r.executor_rss_mb, r.agent_rss_mb, r.discovery_s, o.agents_per_process, o.lease_ms,
                       r.ok ? 1 : 0, r.width);
  }
  write_svg((std::filesystem::path(o.out_dir) / "fleet.svg").string(), rows);
  return failures == 0 ? 0 : 1;
}

}  // namespace parex::bench

#include "policy.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "parex/dispatch/fleet_sim.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/sim/lattice.hpp"

namespace parex::bench {

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

}  // namespace

int run_policy(const PolicyOptions& o) {
  fmt::print("the dispatch policy alone (FleetSimulator, virtual time, {} plan s per message): lattices of one-second steps;\n"
             "bound = max(critical path, steps / agents able to do them); cpu = this process per step, the decisions and the runtime\n\n",
             o.latency);
  fmt::print("{:<16} {:>6} {:>6} {:>7} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8}\n", "kind", "agents", "width", "steps", "critical",
             "makespan", "ratio", "vs bound", "calls/st", "bids/st", "rounds", "cpu us/st");
  std::filesystem::create_directories(o.out_dir);
  std::ofstream csv(std::filesystem::path(o.out_dir) / "policy.csv");
  csv << "kind,agents,width,steps,latency,critical_path,makespan,ratio,bound,ratio_to_bound,calls_per_step,bids_per_step,rounds,cpu_us_per_step,"
         "twice,ok\n";
  bool all_ok = true;
  for (const auto& kind : o.kinds)
    for (const int agents : o.agents) {
      std::vector<int> widths = o.widths;
      if (widths.empty()) widths.push_back(agents);
      for (const int width : widths) {
        sim::Lattice l;
        l.width = width;
        l.depth = std::max(1, o.steps / width);
        l.robot_bound = kind == "robot-bound";
        const auto files = sim::make_lattice(l);
        auto loaded = pddl::load_plan_texts("lattice-domain.pddl", files.domain, "lattice-problem.pddl", files.problem, "lattice.plan", files.plan);
        const auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
        std::vector<dispatch::SimAgentSpec> fleet;
        for (int i = 0; i < agents; ++i) {
          dispatch::SimAgentSpec a;
          a.id = sim::lattice_agent_id(i);
          for (const auto& c : sim::lattice_capabilities(l, i)) a.capabilities.push_back(bus::parse_capability(c));
          fleet.push_back(std::move(a));
        }
        dispatch::FleetSimOptions so;
        so.latency = o.latency;
        so.dispatch.bid_ahead = o.bid_ahead;
        so.dispatch.batch_award = o.batch_award;
        so.dispatch.max_bidders = o.max_bidders;
        const double cpu0 = cpu_seconds();
        const auto r = dispatch::simulate_fleet(loaded.task, loaded.ground, g, fleet, so);
        const double cpu = cpu_seconds() - cpu0;
        const int steps = l.width * l.depth;
        // Robot-bound: each column's robot does its own steps (one a layer); interchangeable:
        // the fleet shares the work.
        const int able = l.robot_bound ? std::min(agents, width) : agents;
        const double bound = l.robot_bound ? (agents >= width ? r.critical_path : 1e300)
                                           : std::max(r.critical_path, static_cast<double>(steps) / able);
        const bool ok = r.result.success && r.steps_started_twice == 0;
        all_ok = all_ok && ok;
        const double per = static_cast<double>(steps);
        fmt::print("{:<16} {:>6} {:>6} {:>7} {:>9.3f} {:>9.3f} {:>8.4f} {:>8.4f} {:>8.2f} {:>8.2f} {:>7} {:>8.1f}{}\n", kind, agents, width, steps,
                   r.critical_path, r.makespan, r.makespan / r.critical_path, r.makespan / bound, static_cast<double>(r.counts.calls) / per,
                   static_cast<double>(r.counts.bids) / per, r.counts.rounds, cpu * 1e6 / per,
                   ok ? "" : fmt::format("  FAILED: {}{}", r.result.failure, r.steps_started_twice ? " (steps run twice)" : ""));
        csv << fmt::format("{},{},{},{},{},{:.3f},{:.3f},{:.5f},{:.3f},{:.5f},{:.2f},{:.2f},{},{:.1f},{},{}\n", kind, agents, width, steps, o.latency, r.critical_path, r.makespan,
                           r.makespan / r.critical_path, bound, r.makespan / bound, static_cast<double>(r.counts.calls) / per,
                           static_cast<double>(r.counts.bids) / per, r.counts.rounds, cpu * 1e6 / per, r.steps_started_twice, ok ? 1 : 0);
      }
    }
  fmt::print("\nwrote {}\n", (std::filesystem::path(o.out_dir) / "policy.csv").string());
  return all_ok ? 0 : 1;
}

}  // namespace parex::bench

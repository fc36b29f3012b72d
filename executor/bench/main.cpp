// parex-bench: the project's benchmarks as subcommands.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <unistd.h>

#include <iostream>
#include <vector>

#include "dds_rtt.hpp"
#include "soak.hpp"
#include "award.hpp"
#include "policy.hpp"
#include "daemon_latency.hpp"
#include "dispatch_latency.hpp"
#include "fleet.hpp"
#include "floor.hpp"
#include "keymap.hpp"
#include "solve.hpp"
#include "sciroc.hpp"

namespace {

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "parex-bench";
}

}  // namespace

// Every (first, second) vendor pair the transport benchmarks measure, same-vendor first.
const std::pair<parex::bus::Vendor, parex::bus::Vendor> kVendorPairs[] = {
    {parex::bus::Vendor::fastdds, parex::bus::Vendor::fastdds},
    {parex::bus::Vendor::cyclonedds, parex::bus::Vendor::cyclonedds},
    {parex::bus::Vendor::fastdds, parex::bus::Vendor::cyclonedds},
    {parex::bus::Vendor::cyclonedds, parex::bus::Vendor::fastdds}};

int main(int argc, char** argv) {
  using namespace parex;
  CLI::App app{"parex-bench: benchmarks of parex (SciRoc experiment, DDS round trips, BT build, plan checking)"};
  app.require_subcommand(1);

  bench::RttOptions rtt;
  auto* rtt_cmd = app.add_subcommand("dds-rtt", "ping-pong of a status sample between two processes, all vendor pairs");
  rtt_cmd->add_option("--domain-id", rtt.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  rtt_cmd->add_option("--round-trips", rtt.round_trips, "timed round trips per pair")->check(CLI::Range(1, 1000000));
  rtt_cmd->add_option("--warmup", rtt.warmup, "untimed round trips first")->check(CLI::Range(0, 1000000));
  rtt_cmd->add_option("--security", rtt.security, "DDS Security on both sides: credentials DIR/NAME of role executor (parex-keys)");

  std::string echo_vendor = "fastdds";
  int echo_domain = 82;
  auto* echo_cmd = app.add_subcommand("dds-echo", "(internal) the echo side of dds-rtt; exits when stdin closes");
  echo_cmd->group("");
  echo_cmd->add_option("--dds", echo_vendor)->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  echo_cmd->add_option("--domain-id", echo_domain)->check(CLI::Range(0, 232));
  std::string echo_security;
  echo_cmd->add_option("--security", echo_security);

  bench::SciRocOptions sciroc;
  sciroc.scenario_dir = PAREX_SOURCE_DIR "/configs/sciroc";
  auto* sciroc_cmd = app.add_subcommand("sciroc", "the paper's experiment: SciRoc 1-4 robots, bt vs timestamp vs sequential, in virtual time");
  sciroc_cmd->add_option("--runs", sciroc.runs, "runs per configuration")->check(CLI::Range(1, 100000))->capture_default_str();
  sciroc_cmd->add_option("--seed", sciroc.seed, "seed of the duration draws")->capture_default_str();
  sciroc_cmd->add_option("--out", sciroc.out_dir, "where sciroc.csv and the SVG figures go")->capture_default_str();
  sciroc_cmd->add_option("--builder", sciroc.builder, "tree builder for bt mode")->check(CLI::IsMember({"compact", "paper"}))->capture_default_str();
  sciroc_cmd->add_option("--scenario", sciroc.scenario_dir, "folder with domain.pddl, problem-N.pddl, plan-N.plan")->check(CLI::ExistingDirectory);

  int dispatch_samples = 200;
  int dispatch_domain = 83;
  auto* dispatch_cmd = app.add_subcommand("dispatch", "call for bids -> RUNNING latency through the dispatcher and an agent process, "
                                                      "all vendor pairs, beside the raw round trip");
  dispatch_cmd->add_option("--samples", dispatch_samples, "dispatches per pair")->check(CLI::Range(10, 100000))->capture_default_str();
  dispatch_cmd->add_option("--domain-id", dispatch_domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  double dispatch_action_ms = 1.0;
  dispatch_cmd->add_option("--action-ms", dispatch_action_ms,
                           "how long each dispatched action lasts; at 0 its end runs beside the start being timed")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  int dispatch_rtt_domain = 81;
  dispatch_cmd->add_option("--rtt-domain-id", dispatch_rtt_domain, "DDS domain id of the raw round trip, timed between the dispatches")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  std::vector<std::string> dispatch_performers{"sim"};
  dispatch_cmd->add_option("--performer", dispatch_performers,
                           "how the agent runs each action: sim (the simulator), exec (a program per step: fork/exec), python "
                           "(a Python performer: python3 -m parex); several: a row each")
      ->check(CLI::IsMember({"sim", "exec", "python"}))
      ->delimiter(',')
      ->capture_default_str();
  std::string dispatch_security;
  dispatch_cmd->add_option("--security", dispatch_security,
                           "DDS Security: a fleet's credentials folder (parex-keys init DIR); DIR/bench-executor and DIR/bench-agent are made if missing")
      ->check(CLI::ExistingDirectory);

  int daemon_samples = 50, daemon_domain = 87, daemon_robots = 4, daemon_behind = 10000;
  auto* daemon_cmd = app.add_subcommand("daemon", "request -> first dispatch through a serving executor (client library -> daemon -> "
                                                  "first call for bids on the wire), all vendor pairs");
  daemon_cmd->add_option("--samples", daemon_samples, "requests per pair")->check(CLI::Range(5, 100000))->capture_default_str();
  daemon_cmd->add_option("--domain-id", daemon_domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  daemon_cmd->add_option("--robots", daemon_robots, "SciRoc plan submitted: 1-4 robots")->check(CLI::Range(1, 4))->capture_default_str();
  daemon_cmd->add_option("--behind", daemon_behind, "also submit the request just after one of this many steps (0: not)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();

  std::string floor_vendor = "fastdds";
  std::vector<std::string> floor_ids;
  int floor_domain = 96, floor_lease = 1000;
  double floor_scale = 0.1;
  auto* floor_cmd = app.add_subcommand("fleet-floor-agent", "(internal) a floor agent of fleet --floor; exits on SIGTERM");
  floor_cmd->group("");
  floor_cmd->add_option("--dds", floor_vendor)->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  floor_cmd->add_option("--domain-id", floor_domain)->check(CLI::Range(0, 232));
  floor_cmd->add_option("--lease", floor_lease)->check(CLI::Range(50, 600000));
  floor_cmd->add_option("--id", floor_ids)->required();
  floor_cmd->add_option("--time-scale", floor_scale)->check(CLI::PositiveNumber);
  bench::FleetOptions fleet;
  auto* fleet_cmd = app.add_subcommand("fleet", "dispatch at fleet scale: generated lattices, N agent processes, makespan over the plan's "
                                                "critical path, overhead per step, executor CPU and memory, discovery time");
  fleet_cmd->add_option("--agents", fleet.agents, "agent processes per row (one lattice column each)")->delimiter(',')->check(CLI::Range(1, 1000))->capture_default_str();
  fleet_cmd->add_option("--steps", fleet.steps, "plan steps per row (rounded to a whole number of layers)")->delimiter(',')->check(CLI::Range(1, 1000000))->capture_default_str();
  fleet_cmd->add_option("--kinds", fleet.kinds, "interchangeable (any agent, any step) and/or robot-bound (one robot per column)")
      ->delimiter(',')
      ->check(CLI::IsMember({"interchangeable", "robot-bound"}))
      ->capture_default_str();
  fleet_cmd->add_option("--dds", fleet.vendors, "vendors (executor and agents on the same one)")->delimiter(',')->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  fleet_cmd->add_option("--time-scale", fleet.time_scales, "wall seconds per plan second")->delimiter(',')->check(CLI::PositiveNumber)->capture_default_str();
  fleet_cmd->add_option("--domain-id", fleet.domain_id, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  fleet_cmd->add_option("--lease", fleet.lease_ms, "liveliness lease of executor and agents, ms (longer: less traffic among many agents)")
      ->check(CLI::Range(50, 600000))
      ->capture_default_str();
  fleet_cmd->add_option("--agents-per-process", fleet.agents_per_process,
                        "agents in one parex-agent process (one DDS participant), e.g. 10 for 100 agents in 10 processes")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  fleet_cmd->add_option("--width", fleet.width, "lattice columns (default: one per agent); the floor drives one echo agent per column")
      ->check(CLI::Range(1, 100000));
  fleet_cmd->add_flag("!--no-bid-ahead", fleet.bid_ahead, "auction each step only when it is enabled");
  fleet_cmd->add_flag("!--no-direct-calls", fleet.direct_calls, "write every call to the whole fleet (no agent channels), to compare");
  fleet_cmd->add_option("--max-bidders", fleet.max_bidders, "agents asked for bids on a step many can do (0: every capable agent), to compare")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  fleet_cmd->add_option("--ask-all-up-to", fleet.ask_all_up_to, "a step that at most this many can do is called of all of them, to compare")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  fleet_cmd->add_flag("!--no-batch-award", fleet.batch_award, "award the windows that close together one at a time, to compare");
  fleet_cmd->add_flag("!--no-batch-calls", fleet.batch_calls, "one Call per message to every agent, no CallBatch or BidBatch, to compare");
  fleet_cmd->add_option("--trace-dir", fleet.trace_dir, "write each row's run trace there (VENDOR-KIND-AGENTS-STEPS.jsonl)");
  fleet_cmd->add_flag("--floor", fleet.floor,
                      "also run each lattice with nothing of parex's dispatch: one START to each step's agent and one SUCCEEDED back "
                      "(echo processes), the limit this host allows");
  fleet_cmd->add_option("--out", fleet.out_dir, "where fleet.csv and fleet.svg go")->capture_default_str();

  bench::SoakOptions soak;
  auto* soak_cmd = app.add_subcommand("soak", "many runs through one daemon: runs per second and the memory of the daemon, the agents and "
                                              "the client every K runs (CSV and an SVG)");
  soak_cmd->add_option("--runs", soak.runs, "runs per vendor")->check(CLI::Range(1, 10000000))->capture_default_str();
  soak_cmd->add_option("--dds", soak.vendors, "vendors (daemon, agents and client on the same one)")
      ->delimiter(',')
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}))
      ->capture_default_str();
  soak_cmd->add_option("--agents", soak.agents, "agent processes, each able to do every step")->check(CLI::Range(1, 100))->capture_default_str();
  soak_cmd->add_option("--width", soak.width, "the plan: lattice width")->check(CLI::Range(1, 100))->capture_default_str();
  soak_cmd->add_option("--depth", soak.depth, "the plan: lattice depth")->check(CLI::Range(1, 1000))->capture_default_str();
  soak_cmd->add_option("--time-scale", soak.time_scale, "wall seconds per plan second")->check(CLI::PositiveNumber)->capture_default_str();
  soak_cmd->add_option("--every", soak.every, "a row every this many runs")->check(CLI::Range(1, 10000000))->capture_default_str();
  soak_cmd->add_option("--keep-runs", soak.keep_runs, "--keep-runs of the daemon, the agents and the client (0: their default)")->check(CLI::Range(0, 1000000));
  soak_cmd->add_option("--domain-id", soak.domain_id, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  soak_cmd->add_option("--out", soak.out_dir, "where soak.csv and soak.svg go")->capture_default_str();
  soak_cmd->add_option("--trace-dir", soak.trace_dir, "the daemon writes each run's trace into DIR/VENDOR (a file per run)");
  soak_cmd->add_option("--daemon-log", soak.daemon_log, "write the daemon's log to FILE.VENDOR (a line per run: first dispatch, makespan)");

  bench::KeymapOptions keymap;
  std::string keymap_vendor = "cyclonedds";
  auto* keymap_cmd = app.add_subcommand("keymap", "a writer of per-run keyed samples alone in a process, many runs: its memory (Cyclone DDS "
                                                  "0.10.2 keeps every key it was written; --renew-every re-makes the domain)");
  keymap_cmd->add_option("--dds", keymap_vendor, "vendor")->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  keymap_cmd->add_option("--runs", keymap.runs, "runs")->check(CLI::Range(1, 10000000))->capture_default_str();
  keymap_cmd->add_option("--steps", keymap.steps, "keyed samples per run")->check(CLI::Range(1, 100000))->capture_default_str();
  keymap_cmd->add_option("--keep-runs", keymap.keep, "runs the rotating writer keeps")->check(CLI::Range(1, 1000000))->capture_default_str();
  keymap_cmd->add_option("--renew-every", keymap.renew_every, "Bus::renew() every K runs: the participant deleted and made again, readers and writers kept (0: never)")
      ->check(CLI::Range(0, 10000000))
      ->capture_default_str();
  keymap_cmd->add_option("--every", keymap.print_every, "a row every this many runs")->check(CLI::Range(1, 10000000))->capture_default_str();
  keymap_cmd->add_option("--domain-id", keymap.domain_id, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();

  bench::SolveOptions solve;
  auto* solve_cmd = app.add_subcommand("solve", "the embedded planner on every problem of the corpus: solved, states, time, makespan beside POPF's");
  solve_cmd->add_option("--corpus", solve.corpus, "folders of domain.pddl, pNN.pddl and pNN.popf.plan (default: ../shared/corpus)");
  solve_cmd->add_option("--timeout", solve.timeout_s, "seconds per problem")->check(CLI::PositiveNumber)->capture_default_str();
  solve_cmd->add_option("--only", solve.filter, "only the folders whose name contains this");
  solve_cmd->add_option("--out", solve.out_dir, "where solve.csv goes")->capture_default_str();

  bench::AwardOptions award;
  auto* award_cmd = app.add_subcommand("award", "the batch award's assignment solver alone (steps x agents), beside LEMON's network simplex");
  award_cmd->add_option("--sizes", award.sizes, "square batches: steps = agents")->check(CLI::Range(1, 5000))->capture_default_str();
  award_cmd->add_option("--repeats", award.repeats, "matrices per size and share (the median time is printed)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  award_cmd->add_flag("!--no-lemon", award.lemon, "only the award's own solver");

  bench::PolicyOptions policy;
  auto* policy_cmd = app.add_subcommand("policy", "the dispatch policy alone over simulated fleets in virtual time (no DDS): makespan over the "
                                                  "critical path and the work bound, messages and CPU per step");
  policy_cmd->add_option("--agents", policy.agents, "simulated agents per row")->delimiter(',')->check(CLI::Range(1, 100000))->capture_default_str();
  policy_cmd->add_option("--width", policy.widths, "lattice columns per row (default: as many as agents)")->delimiter(',')->check(CLI::Range(1, 100000));
  policy_cmd->add_option("--steps", policy.steps, "plan steps per row (rounded to whole layers)")->check(CLI::Range(1, 1000000))->capture_default_str();
  policy_cmd->add_option("--kinds", policy.kinds, "interchangeable and/or robot-bound")
      ->delimiter(',')
      ->check(CLI::IsMember({"interchangeable", "robot-bound"}))
      ->capture_default_str();
  policy_cmd->add_option("--latency", policy.latency, "plan seconds each message takes, either way")->check(CLI::NonNegativeNumber)->capture_default_str();
  policy_cmd->add_flag("!--no-bid-ahead", policy.bid_ahead, "auction each step only when it is enabled, to compare");
  policy_cmd->add_flag("!--no-batch-award", policy.batch_award, "award auctions that close together one at a time, to compare");
  policy_cmd->add_option("--max-bidders", policy.max_bidders, "agents asked on a step many can do (0: all)")->check(CLI::Range(0, 100000))->capture_default_str();
  policy_cmd->add_option("--out", policy.out_dir, "where policy.csv goes")->capture_default_str();

  // The core's Google Benchmarks, in parex-core-bench beside this program.
  std::vector<std::string> passthrough;
  auto* bt_cmd = app.add_subcommand("bt-build", "BT build time and size, both builders, chain/fan/lattice of 10..10,000 steps");
  auto* check_cmd = app.add_subcommand("pddl-check", "parse + ground + check of the largest corpus plans");
  for (auto* c : {bt_cmd, check_cmd}) {
    c->allow_extras();
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (*echo_cmd) return bench::run_echo(bus::parse_vendor(echo_vendor), echo_domain, echo_security);
    if (*sciroc_cmd) return bench::run_sciroc(sciroc);
    if (*solve_cmd) return bench::run_solve(solve);
    if (*award_cmd) return bench::run_award(award);
    if (*policy_cmd) return bench::run_policy(policy);
    if (*keymap_cmd) {
      keymap.vendor = bus::parse_vendor(keymap_vendor);
      return bench::run_keymap(keymap);
    }
    if (*soak_cmd) {
      const std::string exe = self_exe();
      soak.bin_dir = exe.substr(0, exe.rfind('/'));
      return bench::run_soak(soak);
    }
    if (*floor_cmd) return bench::run_floor_agent(bus::parse_vendor(floor_vendor), floor_domain, floor_lease, floor_ids, floor_scale);
    if (*fleet_cmd) {
      const std::string exe = self_exe();
      fleet.bin_dir = exe.substr(0, exe.rfind('/'));
      fleet.self_exe = exe;
      return bench::run_fleet(fleet);
    }
    if (*dispatch_cmd) {
      const std::string exe = self_exe();
      const std::string bin = exe.substr(0, exe.rfind('/'));
      rtt.self_exe = exe;
      rtt.domain_id = dispatch_rtt_domain;
      if (dispatch_rtt_domain == dispatch_domain) {
        fmt::print(stderr, "parex-bench dispatch: --rtt-domain-id must differ from --domain-id (the round trip would see the dispatch)\n");
        return 2;
      }
      if (!dispatch_security.empty()) {
        bench::ensure_credentials(dispatch_security, bin);
        rtt.security = dispatch_security + "/bench-executor";
      }
      fmt::print("dispatch latency (start -> RUNNING seen), {} dispatches per pair and way of {} ms actions, beside the status ping-pong{}:\n"
                 "auctioned at start, and won ahead (reserved before; start is one message)\n", dispatch_samples, dispatch_action_ms,
                 dispatch_security.empty() ? "" : ", DDS Security (" + dispatch_security + ")");
      fmt::print("{:<26} {:<9} {:>14} {:>14} {:>14} {:>14} {:>12} {:>12} {:>11}\n", "executor -> agent", "performer", "dispatch p50",
                 "dispatch p99", "ahead p50", "ahead p99", "rtt p50", "rtt p99", "ahead/rtt");
      for (auto [ex, ag] : kVendorPairs) {
        if (!dispatch_security.empty() && ex != ag) {
          // Fast DDS 2.9.1 and Cyclone DDS 0.10.2 authenticate each other only when Cyclone
          // begins the handshake (README, "Secure fleet"): not measured.
          fmt::print("{:<26} secure across vendors does not authenticate reliably: skipped\n",
                     fmt::format("{} -> {}", bus::to_string(ex), bus::to_string(ag)));
          continue;
        }
        for (const auto& performer : dispatch_performers) {
          fmt::print(stderr, "measuring {} -> {} ({}) ...\n", bus::to_string(ex), bus::to_string(ag), performer);
          // The reference on its own domain, kept up beside the dispatch and timed between its
          // samples: one moment of a noisy host is in both figures, or in neither.
          bench::Pinger pinger(ex, ag, rtt);
          const auto dl = bench::measure_dispatch(ex, ag, dispatch_domain, dispatch_samples, bin, dispatch_security, &pinger,
                                                  dispatch_action_ms / 1000, performer);
          fmt::print("{:<26} {:<9} {:>11.3f} ms {:>11.3f} ms {:>11.3f} ms {:>11.3f} ms {:>9.3f} ms {:>9.3f} ms {:>11.2f}\n",
                     fmt::format("{} -> {}", bus::to_string(ex), bus::to_string(ag)), performer, dl.p50_ms, dl.p99_ms, dl.ahead_p50_ms,
                     dl.ahead_p99_ms, dl.rtt_p50_ms, dl.rtt_p99_ms, dl.ahead_p50_ms / dl.rtt_p50_ms);
          std::fflush(stdout);
        }
      }
      return 0;
    }
    if (*daemon_cmd) {
      fmt::print("daemon: submit() -> first call for bids on the wire, SciRoc {} robot(s), {} requests per pair after 5 warm-up\n",
                 daemon_robots, daemon_samples);
      fmt::print("{:<26} {:>14} {:>14} {:>14} {:>16} {:>16} {:>16}\n", "client -> daemon", "dispatch p50", "dispatch p99", "accepted p50",
                 "in daemon p50", "behind: accepted", "large accepted");
      for (auto [cl, dm] : kVendorPairs) {
        fmt::print(stderr, "measuring {} -> {} ...\n", bus::to_string(cl), bus::to_string(dm));
        const auto r = bench::measure_daemon(cl, dm, daemon_domain, daemon_samples, PAREX_SOURCE_DIR "/configs/sciroc", daemon_robots,
                                             daemon_behind);
        fmt::print("{:<26} {:>11.3f} ms {:>11.3f} ms {:>11.3f} ms {:>13.3f} ms {:>13.3f} ms {:>13.3f} ms\n",
                   fmt::format("{} -> {}", bus::to_string(cl), bus::to_string(dm)), r.dispatch_p50, r.dispatch_p99, r.accept_p50, r.inside_p50,
                   r.behind_accept_p50, r.large_accept_p50);
        std::fflush(stdout);
      }
      return 0;
    }
    if (*bt_cmd || *check_cmd) {
      const std::string exe = self_exe();
      const std::string core = exe.substr(0, exe.rfind('/') + 1) + "parex-core-bench";
      std::vector<std::string> args{core, std::string("--benchmark_filter=") + (*bt_cmd ? "BtBuild" : "PddlCheck")};
      for (const auto& extra : (*bt_cmd ? bt_cmd : check_cmd)->remaining()) args.push_back(extra);
      std::vector<char*> argv2;
      for (auto& a : args) argv2.push_back(a.data());
      argv2.push_back(nullptr);
      execv(core.c_str(), argv2.data());
      std::cerr << "parex-bench: cannot run " << core << "\n";
      return 2;
    }
    if (*rtt_cmd) {
      rtt.self_exe = self_exe();
      fmt::print("dds-rtt: status sample ping-pong, {} round trips after {} warm-up, domain {}{}\n", rtt.round_trips,
                 rtt.warmup, rtt.domain_id, rtt.security.empty() ? "" : ", DDS Security (" + rtt.security + ")");
      fmt::print("{:<26} {:>12} {:>12}\n", "pinger -> echo", "median us", "p99 us");
      for (auto [ping, echo] : kVendorPairs) {
        fmt::print(stderr, "measuring {} -> {} ...\n", bus::to_string(ping), bus::to_string(echo));
        const std::string pair = fmt::format("{} -> {}", bus::to_string(ping), bus::to_string(echo));
        try {
          const auto r = bench::measure_rtt(ping, echo, rtt);
          fmt::print("{:<26} {:>12.1f} {:>12.1f}\n", pair, r.median_us, r.p99_us);
        } catch (const std::exception& e) {
          // A pair that cannot talk (secure Fast DDS 2.9 <-> Cyclone DDS 0.10, see the README) is reported, the rest measured.
          fmt::print("{:<26} {}\n", pair, e.what());
        }
        std::fflush(stdout);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "parex-bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

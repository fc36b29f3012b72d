// parex-agent: one simulated robot (or environment role) as a process on the DDS bus; or
// several (--id repeated), each on a thread of its own, sharing the process's one DDS
// participant: many simulated robots on one host without a participant (and its discovery
// and liveliness traffic with every other) per robot.
// Exit codes: 0 stopped by a signal, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "parex/agents/agent.hpp"
#include "parex/agents/command.hpp"
#include "parex/agents/fleet.hpp"
#include "parex/cli/domain_ports.hpp"
#include "parex/cli/heap.hpp"
#include "parex/cli/signals.hpp"

int main(int argc, char** argv) {
  using namespace parex;
  CLI::App app{"parex-agent: a simulated robot agent that bids for, runs and reports plan steps over DDS"};
  std::string fleet_path, vendor = "fastdds", partition, durations = "paper", security;
  std::vector<std::string> ids, can, fail_on;
  int domain = 0, concurrency = 1, crash_after = 0, lease_ms = 1000;
  double time_scale = 1.0, fail_prob = 0.0;
  std::uint64_t seed = 1;
  app.add_option("--id", ids, "agent id (with --fleet: which agent of the file); repeat it to run several agents in this process")
      ->required()
      ->take_all();
  app.add_option("--can", can, "capability pattern, repeatable: 'move robot1 * *' = action then one pattern per argument")->allow_extra_args(false);
  std::vector<std::string> exec;
  app.add_option("--exec", exec,
                 "a command runs these steps, repeatable: 'move robot1 * *=./drive.sh {1} {2}' ({0} action, {N} N-th argument, {run}, "
                 "{step}; no shell unless it says sh -c). Its stdout lines 'progress 0.4' and 'message TEXT' are reported; exit 0 "
                 "succeeds. The agent can do what it has a command for, and its --can (simulated)")
      ->allow_extra_args(false);
  double cancel_grace = 5.0;
  app.add_option("--cancel-grace", cancel_grace, "seconds between SIGTERM and SIGKILL to a cancelled command's process group")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--fleet", fleet_path, "YAML fleet file with this agent's settings (and a map)")->check(CLI::ExistingFile);
  app.add_option("--dds", vendor, "DDS vendor")->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  app.add_option("--domain-id", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--partition", partition, "DDS partition (the fleet's namespace)");
  std::size_t keep_runs = 100;
  app.add_option("--keep-runs", keep_runs, "runs remembered on every topic this process writes and in its maps (older runs are forgotten)")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--security", security, "DDS Security: the credentials DIR/NAME that parex-keys made (the same files on both vendors)");
  app.add_option("--time-scale", time_scale, "wall seconds per plan second")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--durations", durations, "paper: N(3/4 t, 1/8 t); fixed: as expected")->check(CLI::IsMember({"paper", "fixed"}))->capture_default_str();
  app.add_option("--seed", seed, "seed of the duration draws")->capture_default_str();
  app.add_option("--concurrency", concurrency, "steps run at once")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--fail-prob", fail_prob, "probability that a step fails (tests)")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--fail-on", fail_on, "steps that always fail, as capability patterns: 'move r depot home' (tests, replanning demos)")
      ->allow_extra_args(false);
  app.add_option("--crash-after", crash_after, "abort the process during its N-th action (tests)")->check(CLI::NonNegativeNumber);
  int renew_every = 1000;
  app.add_option("--renew-every", renew_every,
                 "on Cyclone DDS, with nothing to do, renew the participant once the agent worked in this many runs since the last "
                 "time (0.10.2 frees the keys a process wrote only with it); one --id only; 0: never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  int announce_every = 250;
  app.add_option("--announce-every", announce_every,
                 "busy and idle (parex/agent) announced at most once per this many milliseconds: a change within goes out at the end "
                 "of it, as the agent then is; 0: at every change")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  app.add_option("--lease", lease_ms, "liveliness lease, milliseconds")->check(CLI::Range(50, 600000))->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  cli::warn_if_ephemeral_ports("parex-agent", domain);
  try {
    std::optional<agents::Fleet> fleet;
    if (!fleet_path.empty()) fleet = agents::load_fleet(fleet_path);
    struct Planned {
      agents::AgentOptions options;
      agents::SimulatedWork work;
      std::vector<agents::CommandRule> commands;
    };
    std::vector<Planned> planned;
    for (const auto& id : ids) {
      if (id.empty() || id.size() > bus::kIdMax) {
        fmt::print(stderr, "parex-agent: error: --id '{}': an id of 1 to {} characters\n", id, bus::kIdMax);
        return 2;
      }
      for (const auto& p : planned) {
        if (p.options.id == id) {
          fmt::print(stderr, "parex-agent: error: --id '{}' given twice\n", id);
          return 2;
        }
      }
      Planned p;
      agents::AgentOptions& options = p.options;
      options.id = id;
      options.time_scale = time_scale;
      options.concurrency = concurrency;
      options.crash_after = crash_after;
      agents::SimulatedWork& work = p.work;
      work.durations = durations;
      work.seed = seed;
      work.fail_prob = fail_prob;
      for (const auto& pattern : fail_on) work.fail_on.push_back(bus::parse_capability(pattern));
      work.time_scale = time_scale;
      if (fleet) {
        const auto* fa = fleet->find(id);
        if (!fa) {
          fmt::print(stderr, "parex-agent: error: {} has no agent '{}'\n", fleet_path, id);
          return 2;
        }
        options.capabilities = fa->capabilities;
        for (const auto& spec : fa->exec) p.commands.push_back(agents::parse_command_rule(spec));
        if (!app.count("--concurrency")) options.concurrency = fa->concurrency;
        if (!app.count("--durations")) work.durations = fa->durations;
        if (!app.count("--seed")) work.seed = fa->seed;
        if (fleet->map) {
          const agents::FleetMap map = *fleet->map;
          work.estimate = [map](const bus::Call& c) -> std::optional<double> {
            if (c.action != map.move_action || c.args.size() < 3) return std::nullopt;
            return map.travel_time(c.args[1], c.args[2]);
          };
        }
      }
      for (const auto& pattern : can) options.capabilities.push_back(bus::parse_capability(pattern));
      for (const auto& spec : exec) {
        try {
          p.commands.push_back(agents::parse_command_rule(spec));
        } catch (const std::invalid_argument& e) {
          fmt::print(stderr, "parex-agent: error: {}\n", e.what());
          return 2;
        }
      }
      for (const auto& rule : p.commands) {  // a pattern said by --can too is announced once
        if (std::find(options.capabilities.begin(), options.capabilities.end(), rule.pattern) == options.capabilities.end()) {
          options.capabilities.push_back(rule.pattern);
        }
      }
      if (options.capabilities.empty()) {
        fmt::print(stderr, "parex-agent: error: agent '{}' can do nothing: give --can PATTERN, --exec 'PATTERN=COMMAND' or --fleet FILE\n", id);
        return 2;
      }
      p.options.announce_every = std::chrono::milliseconds(announce_every);
      planned.push_back(std::move(p));
    }
    // The agents of this process, stopped together by a signal.
    struct Crew {
      std::vector<std::unique_ptr<agents::Agent>> members;
      void stop() {
        for (auto& a : members) a->stop();
      }
    };
    cli::SignalTarget<Crew> active;
    cli::SignalWaiter signals([&](int) { active.with([](Crew& c) { c.stop(); }); });
    bus::BusOptions bo;
    bo.domain_id = domain;
    bo.partition = partition;
    bo.keep_runs = keep_runs;
    bo.security = security;
    bo.lease = std::chrono::milliseconds(lease_ms);
    // A renewal makes every agent of the process look lost for a moment: only one that has its
    // bus to itself renews it, when it is idle.
    const bool renews = renew_every > 0 && planned.size() == 1;
    bo.renewable = renews;
    if (renews) planned.front().options.renew_every = renew_every;
    if (renews && vendor == "cyclonedds") cli::few_malloc_arenas();
    auto b = bus::make_bus(bus::parse_vendor(vendor), bo);
    Crew crew;
    for (auto& p : planned) {
      agents::PerformerFactory performers = agents::simulated_performers(p.work);
      if (!p.commands.empty()) {
        agents::CommandOptions co;
        co.agent_id = p.options.id;
        co.time_scale = time_scale;
        co.cancel_grace = std::chrono::milliseconds(static_cast<long>(cancel_grace * 1000.0));
        performers = agents::command_performers(p.commands, co, std::move(performers));
      }
      crew.members.push_back(std::make_unique<agents::Agent>(*b, p.options, std::move(performers)));
    }
    {
      const cli::SignalTarget<Crew>::Bound bound(active, crew);
      for (const auto& p : planned) {
        fmt::print(stderr, "parex-agent {}: ready on {} domain {} ({} capabilities)\n", p.options.id, vendor, domain, p.options.capabilities.size());
      }
      std::mutex failed_mutex;
      std::string failed;
      std::vector<std::thread> threads;
      for (auto& member : crew.members) {
        threads.emplace_back([&, a = member.get()] {
          try {
            a->run();
          } catch (const std::exception& e) {
            {
              std::lock_guard lock(failed_mutex);
              if (failed.empty()) failed = a->id() + ": " + e.what();
            }
            crew.stop();  // one agent failing ends the process, as it would with one agent
          }
        });
      }
      for (auto& t : threads) t.join();
      if (!failed.empty()) throw std::runtime_error(failed);
    }
    for (const auto& a : crew.members) fmt::print("parex-agent {}: stopped after {} step(s)\n", a->id(), a->completed());
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-agent: error: {}\n", e.what());
    return 2;
  }
}

// parex-bench soak (see soak.hpp).
#include "soak.hpp"

#include <fmt/core.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <fstream>
#include <stdexcept>

#include "parex/client/client.hpp"
#include "parex/sim/lattice.hpp"
#include "processes.hpp"
#include "rss.hpp"

namespace parex::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Row {
  std::string vendor;
  int runs = 0;
  double seconds = 0, runs_per_s = 0;
  double daemon_mb = 0, client_mb = 0;
  std::vector<double> agent_mb;
  // Since the last row, median per run: submit -> the daemon's accepting reply, and accepted ->
  // the run's end seen by the client (the makespan, plus the end's way to the client).
  double submit_ms = 0, run_ms = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void write_svg(const std::string& path, const std::vector<Row>& rows) {
  const int width = 860, height = 420, left = 70, right = 200, top = 40, bottom = 50;
  double max_runs = 1, max_mb = 1;
  for (const auto& r : rows) {
    max_runs = std::max(max_runs, static_cast<double>(r.runs));
    max_mb = std::max({max_mb, r.daemon_mb, r.client_mb});
    for (double a : r.agent_mb) max_mb = std::max(max_mb, a);
  }
  max_mb *= 1.1;
  const auto x = [&](double runs) { return left + runs / max_runs * (width - left - right); };
  const auto y = [&](double mb) { return height - bottom - mb / max_mb * (height - top - bottom); };
  std::ofstream o(path);
  o << fmt::format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"Helvetica\" font-size=\"11\">\n", width,
                   height);
  o << "<text x=\"10\" y=\"20\" font-size=\"13\">resident memory (MB) against runs submitted</text>\n";
  o << fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#888\"/>\n", left, height - bottom, width - right, height - bottom);
  o << fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#888\"/>\n", left, top, left, height - bottom);
  for (int i = 0; i <= 4; ++i) {
    const double mb = max_mb * i / 4, runs = max_runs * i / 4;
    o << fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{:.0f}</text>\n", left - 6, y(mb) + 4, mb);
    o << fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{:.0f}</text>\n", x(runs), height - bottom + 16, runs);
  }
  const char* colours[] = {"#4a7ab0", "#b0574a", "#5a9a4a", "#9a6ab0", "#b09a4a", "#4ab0a8"};
  int series = 0;
  std::vector<std::string> vendors;
  for (const auto& r : rows) {
    if (std::find(vendors.begin(), vendors.end(), r.vendor) == vendors.end()) vendors.push_back(r.vendor);
  }
  for (const auto& v : vendors) {
    std::vector<const Row*> rs;
    for (const auto& r : rows) {
      if (r.vendor == v) rs.push_back(&r);
    }
    const std::size_t agents = rs.empty() ? 0 : rs.front()->agent_mb.size();
    std::vector<std::pair<std::string, std::function<double(const Row&)>>> lines{{"daemon", [](const Row& r) { return r.daemon_mb; }},
                                                                                 {"client", [](const Row& r) { return r.client_mb; }}};
    if (agents > 0) lines.push_back({"agent a1", [](const Row& r) { return r.agent_mb.empty() ? 0.0 : r.agent_mb[0]; }});
    for (const auto& [name, value] : lines) {
      const char* colour = colours[series % 6];
      std::string points;
      for (const Row* r : rs) points += fmt::format("{:.1f},{:.1f} ", x(r->runs), y(value(*r)));
      o << fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"2\" points=\"{}\"/>\n", colour, points);
      o << fmt::format("<text x=\"{}\" y=\"{}\" fill=\"{}\">{} {}</text>\n", width - right + 10, top + 16 * series, colour, v, name);
      ++series;
    }
  }
  o << "</svg>\n";
}

}  // namespace

int run_soak(const SoakOptions& o) {
  std::filesystem::create_directories(o.out_dir);
  const sim::Lattice lattice{o.width, o.depth, false};
  const sim::LatticeFiles files = sim::make_lattice(lattice);
  const auto submission = client::Submission::from_texts("soak-domain.pddl", files.domain, "soak-problem.pddl", files.problem, "soak.plan", files.plan);
  const std::string fleet_file = (std::filesystem::path(o.out_dir) / "soak-agents.yaml").string();
  {
    std::ofstream f(fleet_file);
    f << "# written by parex-bench soak\nagents:\n";
    for (int i = 0; i < o.agents; ++i) f << "  - id: " << sim::lattice_agent_id(i) << "\n    durations: fixed\n    can: [\"work * * *\"]\n";
  }
  fmt::print("soak: {} runs of a {}-step lattice ({} wide, {} deep; critical path {} ms), {} agent processes, 1 plan s = {} ms\n", o.runs,
             o.width * o.depth, o.width, o.depth, o.depth * o.time_scale * 1000, o.agents, o.time_scale * 1000);
  fmt::print("{:<11} {:>7} {:>9} {:>8} {:>11} {:>11} {:>11} {:>11} {:>10} {:>10}\n", "vendor", "runs", "seconds", "runs/s", "daemon MB", "agent MB",
             "agents max", "client MB", "submit ms", "run ms");
  std::vector<Row> rows;
  int failed = 0;
  for (const auto& vendor : o.vendors) {
    Processes processes;
    const std::string d = std::to_string(o.domain_id);
    const std::string scale = fmt::format("{}", o.time_scale);
    std::vector<std::string> daemon_args{o.bin_dir + "/parex-executor", "--serve", "--name", "soak", "--dds", vendor, "--domain-id", d,
                                         "--time-scale", scale, "--wait-agents", std::to_string(o.agents), "--agent-timeout", "30"};
    if (o.keep_runs > 0) daemon_args.insert(daemon_args.end(), {"--keep-runs", std::to_string(o.keep_runs)});
    if (!o.trace_dir.empty()) daemon_args.insert(daemon_args.end(), {"--trace-dir", o.trace_dir + "/" + vendor});
    const pid_t daemon = processes.start(daemon_args, o.daemon_log.empty() ? "" : o.daemon_log + "." + vendor);
    std::vector<pid_t> agents;
    for (int i = 0; i < o.agents; ++i) {
      std::vector<std::string> args{o.bin_dir + "/parex-agent", "--fleet", fleet_file, "--id", sim::lattice_agent_id(i), "--dds", vendor,
                                    "--domain-id", d, "--time-scale", scale};
      if (o.keep_runs > 0) args.insert(args.end(), {"--keep-runs", std::to_string(o.keep_runs)});
      agents.push_back(processes.start(args));
    }
    client::ClientOptions co;
    co.vendor = bus::parse_vendor(vendor);
    co.domain_id = o.domain_id;
    co.daemon = "soak";
    co.timeout = std::chrono::seconds(30);
    if (o.keep_runs > 0) co.keep_runs = static_cast<std::size_t>(o.keep_runs);
    client::Client c(co);
    std::vector<double> submit_ms, run_ms;
    auto row = [&](int runs, double seconds, double rate) {
      Row r{vendor, runs, seconds, rate, rss_mb(daemon), rss_mb(0), {}, median(submit_ms), median(run_ms)};
      submit_ms.clear();
      run_ms.clear();
      for (pid_t a : agents) r.agent_mb.push_back(rss_mb(a));
      const double max_agent = r.agent_mb.empty() ? 0 : *std::max_element(r.agent_mb.begin(), r.agent_mb.end());
      fmt::print("{:<11} {:>7} {:>9.1f} {:>8.1f} {:>11.1f} {:>11.1f} {:>11.1f} {:>11.1f} {:>10.2f} {:>10.2f}\n", vendor, runs, seconds, rate,
                 r.daemon_mb, r.agent_mb.empty() ? 0.0 : r.agent_mb[0], max_agent, r.client_mb, r.submit_ms, r.run_ms);
      std::fflush(stdout);
      rows.push_back(std::move(r));
    };
    const auto t0 = Clock::now();
    auto last = t0;
    int last_runs = 0;
    std::string first_failure;
    for (int i = 1; i <= o.runs; ++i) {
      try {
        const auto submitted = Clock::now();
        const std::string run = c.submit(submission);
        const auto accepted = Clock::now();
        const bus::PlanStatus end = c.wait(run, {}, std::chrono::seconds(60));
        submit_ms.push_back(std::chrono::duration<double, std::milli>(accepted - submitted).count());
        run_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - accepted).count());
        if (end.state != bus::PlanState::succeeded) {
          ++failed;
          if (first_failure.empty()) first_failure = fmt::format("run {} ({}) ended {}: {}", i, run, bus::to_string(end.state), end.message);
        }
      } catch (const std::exception& e) {
        ++failed;
        if (first_failure.empty()) first_failure = fmt::format("run {}: {}", i, e.what());
        int status = 0;
        if (processes.reaped(daemon, &status)) {
          fmt::print("{}: the daemon exited (status {}) at run {}: {}\n", vendor, WEXITSTATUS(status), i, e.what());
          break;
        }
      }
      if (int status = 0; processes.reaped(daemon, &status)) {
        // Its runs went to another daemon of that name (one left over on the domain): not a measurement.
        fmt::print("{}: the daemon exited (status {}) by run {}: is another daemon named soak on domain {}?\n", vendor, WEXITSTATUS(status), i,
                   o.domain_id);
        ++failed;
        break;
      }
      if (i == 1 || i % o.every == 0 || i == o.runs) {
        const auto now = Clock::now();
        const double rate = i == 1 ? 0.0 : (i - last_runs) / std::chrono::duration<double>(now - last).count();
        row(i, std::chrono::duration<double>(now - t0).count(), rate);
        last = now;
        last_runs = i;
      }
    }
    if (!first_failure.empty()) fmt::print("{}: {} run(s) did not succeed; the first: {}\n", vendor, failed, first_failure);
  }
  std::ofstream csv(std::filesystem::path(o.out_dir) / "soak.csv");
  csv << "vendor,runs,seconds,runs_per_s,daemon_rss_mb,client_rss_mb,submit_p50_ms,run_p50_ms";
  for (int i = 0; i < o.agents; ++i) csv << ",agent_" << sim::lattice_agent_id(i) << "_rss_mb";
  csv << "\n";
  for (const auto& r : rows) {
    csv << fmt::format("{},{},{:.3f},{:.2f},{:.2f},{:.2f},{:.3f},{:.3f}", r.vendor, r.runs, r.seconds, r.runs_per_s, r.daemon_mb, r.client_mb,
                       r.submit_ms, r.run_ms);
    for (double a : r.agent_mb) csv << fmt::format(",{:.2f}", a);
    csv << "\n";
  }
  write_svg((std::filesystem::path(o.out_dir) / "soak.svg").string(), rows);
  fmt::print("wrote {}/soak.csv and soak.svg\n", o.out_dir);
  return failed ? 1 : 0;
}

}  // namespace parex::bench

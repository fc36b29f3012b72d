// The SciRoc benchmark: runs, CSV, the two figures of the paper (SVG), and the table.
#include "sciroc.hpp"

#include <fmt/core.h>
#include <fmt/os.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/report/report.hpp"
#include "parex/sim/simulation.hpp"

namespace parex::bench {

namespace {

struct Row {
  int robots;
  std::string mode;
  int run;
  double makespan, bound;
  double share[4];
};

struct Summary {
  double mean = 0, sd = 0, ratio = 0;
  double share[4] = {0, 0, 0, 0};
};

const char* kModes[] = {"sequential", "bt", "timestamp"};
const char* kLabels[] = {"seq", "bt", "plan"};  // the paper's labels: r1_seq, r1_bt, r1_plan

void write_time_svg(const std::string& path, const std::map<std::pair<int, std::string>, Summary>& s) {
  const int bar = 22, gap = 6, group_gap = 26, height = 320, top = 30, left = 50;
  double ymax = 0;
  for (const auto& [k, v] : s) ymax = std::max(ymax, v.mean + v.sd);
  ymax = std::ceil(ymax / 10) * 10;
  const int width = left + 4 * (3 * (bar + gap) + group_gap) + 20;
  std::ofstream o(path);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height + 70 << "\" font-family=\"Helvetica\" font-size=\"11\">\n";
  o << "<text x=\"" << left << "\" y=\"16\" font-size=\"13\">Total time (plan seconds), mean and sd of the runs</text>\n";
  const char* colors[] = {"#c0504d", "#4f81bd", "#9bbb59"};
  for (int y = 0; y <= ymax; y += 10) {
    const double py = top + height - y / ymax * height;
    o << "<line x1=\"" << left << "\" x2=\"" << width - 10 << "\" y1=\"" << py << "\" y2=\"" << py << "\" stroke=\"#ddd\"/>\n";
    o << "<text x=\"" << left - 6 << "\" y=\"" << py + 4 << "\" text-anchor=\"end\">" << y << "</text>\n";
  }
  int x = left + 10;
  for (int r = 1; r <= 4; ++r) {
    for (int m = 0; m < 3; ++m) {
      const auto& v = s.at({r, kModes[m]});
      const double h = v.mean / ymax * height;
      o << "<rect x=\"" << x << "\" y=\"" << top + height - h << "\" width=\"" << bar << "\" height=\"" << h << "\" fill=\"" << colors[m] << "\"/>\n";
      const double y1 = top + height - (v.mean + v.sd) / ymax * height, y2 = top + height - (v.mean - v.sd) / ymax * height;
      o << "<line x1=\"" << x + bar / 2 << "\" x2=\"" << x + bar / 2 << "\" y1=\"" << y1 << "\" y2=\"" << y2 << "\" stroke=\"black\"/>\n";
      o << "<text x=\"" << x + bar / 2 << "\" y=\"" << top + height + 14 << "\" text-anchor=\"middle\" font-size=\"9\">r" << r << "_" << kLabels[m] << "</text>\n";
      x += bar + gap;
    }
    x += group_gap;
  }
  o << "</svg>\n";
}

void write_share_svg(const std::string& path, const std::map<std::pair<int, std::string>, Summary>& s) {
  const int bar = 22, gap = 6, group_gap = 26, height = 300, top = 30, left = 50;
  const int width = left + 4 * (3 * (bar + gap) + group_gap) + 120;
  const char* colors[] = {"#dddddd", "#9bbb59", "#4f81bd", "#c0504d"};
  const char* names[] = {"idle", "1 action", "2 actions", "3+ actions"};
  std::ofstream o(path);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height + 70 << "\" font-family=\"Helvetica\" font-size=\"11\">\n";
  o << "<text x=\"" << left << "\" y=\"16\" font-size=\"13\">Share of time with 0, 1, 2, 3+ actions running</text>\n";
  int x = left + 10;
  for (int r = 1; r <= 4; ++r) {
    for (int m = 0; m < 3; ++m) {
      const auto& v = s.at({r, kModes[m]});
      double y = top + height;
      for (int k = 0; k < 4; ++k) {
        const double h = v.share[k] * height;
        y -= h;
        o << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << bar << "\" height=\"" << h << "\" fill=\"" << colors[k] << "\"/>\n";
      }
      o << "<text x=\"" << x + bar / 2 << "\" y=\"" << top + height + 14 << "\" text-anchor=\"middle\" font-size=\"9\">r" << r << "_" << kLabels[m] << "</text>\n";
      x += bar + gap;
    }
    x += group_gap;
  }
  for (int k = 0; k < 4; ++k) {
    o << "<rect x=\"" << width - 100 << "\" y=\"" << top + 20 * k << "\" width=\"12\" height=\"12\" fill=\"" << colors[k] << "\"/>\n";
    o << "<text x=\"" << width - 82 << "\" y=\"" << top + 20 * k + 10 << "\">" << names[k] << "</text>\n";
  }
  o << "</svg>\n";
}

}  // namespace

int run_sciroc(const SciRocOptions& opt) {
  namespace fs = std::filesystem;
  fs::create_directories(opt.out_dir);
  std::vector<Row> rows;
  std::vector<std::string> reports;
  int failures = 0;
  const int total = 4 * opt.runs * 3;
  int done = 0;
  for (int robots = 1; robots <= 4; ++robots) {
    const std::string n = std::to_string(robots);
    const fs::path dir(opt.scenario_dir);
    pddl::LoadedPlan l = pddl::load_plan_files((dir / "domain.pddl").string(), (dir / ("problem-" + n + ".pddl")).string(),
                                               (dir / ("plan-" + n + ".plan")).string());
    const graph::PlanGraph g = graph::PlanGraph::build(l.task, l.ground);
    sim::DurationModel model;
    for (int run = 0; run < opt.runs; ++run) {
      const auto durations = model.draw(l.ground, opt.seed * 1000 + static_cast<std::uint64_t>(robots) * 100 + static_cast<std::uint64_t>(run));
      for (const char* mode : kModes) {
        sim::SimRunOptions so;
        so.mode = bt::parse_mode(mode);
        so.builder = opt.builder;
        so.durations = durations;
        // The first run of each configuration is kept as a trace and a page (parex-plan report's).
        const std::string name = fmt::format("{}-robots-{}", robots, mode);
        std::ofstream trace;
        if (run == 0) {
          trace.open(fs::path(opt.out_dir) / ("trace-" + name + ".jsonl"));
          so.trace = &trace;
        }
        const auto r = sim::simulate(l.task, l.ground, g, so);
        if (run == 0) {
          trace.close();
          const auto view = report::view_of((dir / "domain.pddl").string(), pddl::load_source((dir / "domain.pddl").string())->text,
                                            (dir / ("problem-" + n + ".pddl")).string(),
                                            pddl::load_source((dir / ("problem-" + n + ".pddl")).string())->text,
                                            bt::read_trace((fs::path(opt.out_dir) / ("trace-" + name + ".jsonl")).string()));
          std::ofstream(fs::path(opt.out_dir) / ("report-" + name + ".html"))
              << report::html(view, fmt::format("SciRoc, {} robot(s), {} mode, run 0", robots, mode));
          reports.push_back(name);
        }
        if (!r.result.success) {
          ++failures;
          fmt::print(stderr, "\nrun failed ({} robots, {}, run {}): {}\n", robots, mode, run, r.result.failure);
        }
        const auto& m = r.metrics;
        rows.push_back({robots, mode, run, m.makespan, m.bound, {m.share[0], m.share[1], m.share[2], m.share[3]}});
        ++done;
        if (isatty(STDERR_FILENO)) {
          fmt::print(stderr, "\rsciroc: {}/{} runs", done, total);
        } else if (done % 12 == 0) {
          fmt::print(stderr, "sciroc: {}/{} runs\n", done, total);
        }
      }
    }
  }
  if (isatty(STDERR_FILENO)) fmt::print(stderr, "\n");

  {
    std::ofstream csv(fs::path(opt.out_dir) / "sciroc.csv");
    csv << "robots,mode,run,makespan,bound,idle,one,two,three_plus\n";
    for (const auto& r : rows) {
      csv << fmt::format("{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", r.robots, r.mode, r.run, r.makespan, r.bound,
                         r.share[0], r.share[1], r.share[2], r.share[3]);
    }
  }
  std::map<std::pair<int, std::string>, Summary> summary;
  for (int robots = 1; robots <= 4; ++robots) {
    for (const char* mode : kModes) {
      Summary s;
      std::vector<const Row*> sel;
      for (const auto& r : rows) {
        if (r.robots == robots && r.mode == mode) sel.push_back(&r);
      }
      for (const auto* r : sel) {
        s.mean += r->makespan / sel.size();
        s.ratio += (r->makespan / r->bound) / sel.size();
        for (int k = 0; k < 4; ++k) s.share[k] += r->share[k] / sel.size();
      }
      for (const auto* r : sel) s.sd += (r->makespan - s.mean) * (r->makespan - s.mean);
      s.sd = sel.size() > 1 ? std::sqrt(s.sd / (sel.size() - 1)) : 0.0;
      summary[{robots, mode}] = s;
    }
  }
  {
    std::ofstream index(fs::path(opt.out_dir) / "reports.html");
    index << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>SciRoc runs</title></head><body>\n"
          << "<h1>SciRoc restaurant: the first run of each configuration</h1>\n<ul>\n";
    for (const auto& r : reports) index << "<li><a href=\"report-" << r << ".html\">" << r << "</a></li>\n";
    index << "</ul>\n<p><img src=\"sciroc-time.svg\" alt=\"makespan by mode\"> <img src=\"sciroc-share.svg\" alt=\"concurrency\"></p>\n</body></html>\n";
  }
  write_time_svg((fs::path(opt.out_dir) / "sciroc-time.svg").string(), summary);
  write_share_svg((fs::path(opt.out_dir) / "sciroc-share.svg").string(), summary);

  fmt::print("SciRoc restaurant, virtual time, {} runs per configuration, seed {}, builder {}\n", opt.runs, opt.seed, opt.builder);
  fmt::print("{:>6} {:<11} {:>9} {:>7} {:>12} {:>6} {:>6} {:>6} {:>6}\n", "robots", "mode", "mean", "sd", "ratio/bound", "idle", "1", "2", "3+");
  for (int robots = 1; robots <= 4; ++robots) {
    for (const char* mode : kModes) {
      const auto& s = summary[{robots, mode}];
      fmt::print("{:>6} {:<11} {:>9.3f} {:>7.3f} {:>12.4f} {:>5.1f}% {:>5.1f}% {:>5.1f}% {:>5.1f}%\n", robots, mode, s.mean, s.sd, s.ratio,
                 100 * s.share[0], 100 * s.share[1], 100 * s.share[2], 100 * s.share[3]);
    }
  }
  fmt::print("wrote {}/sciroc.csv, sciroc-time.svg, sciroc-share.svg, and reports.html linking a page per configuration\n", opt.out_dir);
  return failures ? 1 : 0;
}

}  // namespace parex::bench

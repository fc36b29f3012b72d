// parex-bench solve: coverage and makespan of the embedded planner against POPF's plans.
#include "solve.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "parex/pddl/loader.hpp"
#include "parex/pddl/validator.hpp"
#include "parex/planner/builtin.hpp"

namespace parex::bench {

namespace fs = std::filesystem;

namespace {

struct Row {
  std::string domain, problem, outcome;
  std::size_t expanded = 0;
  double seconds = 0, makespan = 0;
  bool popf_solved = false;    // POPF's plan is there
  std::optional<double> popf;  // its makespan, when that plan checks (tolerance 0.002)
};

std::optional<double> popf_makespan(const fs::path& domain, const fs::path& problem, const fs::path& plan) {
  if (!fs::exists(plan)) return std::nullopt;
  try {
    auto loaded = pddl::load_plan_files(domain.string(), problem.string(), plan.string());
    pddl::CheckOptions o;
    o.tolerance = 0.002;  // the corpus README: POPF's rounded times need about 1e-3
    const auto r = pddl::check_plan(loaded.task, loaded.ground, o);
    if (r.valid) return r.makespan;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

const char* outcome_name(planner::BuiltinOutcome::Kind k) {
  using K = planner::BuiltinOutcome::Kind;
  switch (k) {
    case K::plan: return "solved";
    case K::unsolvable: return "unsolvable";
    case K::timed_out: return "timeout";
    case K::out_of_memory: return "memory";
    case K::unsupported: return "unsupported";
  }
  return "?";
}

}  // namespace

int run_solve(const SolveOptions& options) {
  const fs::path corpus = options.corpus.empty() ? fs::path(PAREX_SOURCE_DIR) / ".." / "shared" / "corpus" : fs::path(options.corpus);
  if (!fs::is_directory(corpus)) {
    fmt::print(stderr, "parex-bench solve: no corpus at {} (give --corpus DIR: folders of domain.pddl and pNN.pddl)\n", corpus.string());
    return 2;
  }
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(corpus))
    if (e.is_directory() && fs::exists(e.path() / "domain.pddl") && e.path().filename().string().find(options.filter) != std::string::npos)
      dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  fmt::print("embedded planner on {} ({} s per problem); POPF's makespan from its plan where it solved the problem\n", corpus.string(),
             options.timeout_s);
  fmt::print("{:<52} {:<5} {:<11} {:>10} {:>8} {:>11} {:>11} {:>7}\n", "domain", "prob", "outcome", "expanded", "time s", "makespan",
             "popf", "ratio");
  std::vector<Row> rows;
  for (const auto& dir : dirs) {
    std::vector<fs::path> problems;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.size() > 5 && n[0] == 'p' && n.ends_with(".pddl") && n != "domain.pddl") problems.push_back(e.path());
    }
    std::sort(problems.begin(), problems.end());
    for (const auto& p : problems) {
      Row row;
      row.domain = dir.filename().string();
      row.problem = p.stem().string();
      row.popf_solved = fs::exists(dir / (row.problem + ".popf.plan"));
      row.popf = popf_makespan(dir / "domain.pddl", p, dir / (row.problem + ".popf.plan"));
      try {
        pddl::Task task = pddl::load_task(pddl::load_source((dir / "domain.pddl").string()), pddl::load_source(p.string()));
        planner::BuiltinOptions o;
        o.timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000));
        const auto r = planner::solve_builtin(task, o);
        row.outcome = outcome_name(r.kind);
        row.expanded = r.stats.expanded;
        row.seconds = r.stats.seconds;
        row.makespan = r.makespan;
      } catch (const pddl::ParseError& e) {
        row.outcome = "refused";
      }
      const bool solved = row.outcome == "solved";
      fmt::print("{:<52} {:<5} {:<11} {:>10} {:>8.2f} {:>11} {:>11} {:>7}\n", row.domain, row.problem, row.outcome, row.expanded, row.seconds,
                 solved ? fmt::format("{:.3f}", row.makespan) : "-", row.popf ? fmt::format("{:.3f}", *row.popf) : "-",
                 solved && row.popf && *row.popf > 0 ? fmt::format("{:.3f}", row.makespan / *row.popf) : "-");
      std::fflush(stdout);
      rows.push_back(row);
    }
  }
  int solved = 0, popf_solved = 0, both = 0;
  std::vector<double> ratios;
  for (const auto& r : rows) {
    const bool s = r.outcome == "solved";
    solved += s;
    popf_solved += r.popf_solved;
    both += s && r.popf_solved;
    if (s && r.popf && *r.popf > 0) ratios.push_back(r.makespan / *r.popf);
  }
  std::sort(ratios.begin(), ratios.end());
  const double median = ratios.empty() ? 0.0
                        : ratios.size() % 2 ? ratios[ratios.size() / 2]
                                            : (ratios[ratios.size() / 2 - 1] + ratios[ratios.size() / 2]) / 2;
  fmt::print("\nsolved {} of {} problems; {} of the {} that POPF solved; median makespan builtin / POPF {:.3f} over {} problems\n",
             solved, rows.size(), both, popf_solved, median, ratios.size());
  std::ofstream csv(fs::path(options.out_dir) / "solve.csv");
  csv << "domain,problem,outcome,expanded,seconds,makespan,popf_makespan\n";
  for (const auto& r : rows)
    csv << fmt::format("{},{},{},{},{:.3f},{:.3f},{}\n", r.domain, r.problem, r.outcome, r.expanded, r.seconds, r.makespan,
                       r.popf ? fmt::format("{:.3f}", *r.popf) : "");
  return 0;
}

}  // namespace parex::bench

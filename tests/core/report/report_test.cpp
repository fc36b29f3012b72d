// parex-plan report: a SciRoc run's trace (in virtual time) as one HTML page; every step in
// it, the summary the executor prints, nothing fetched from elsewhere; and, where Debian's
// chromium is installed, the page loaded headless: its script runs without an error, and a
// screenshot is kept in the build folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/report/report.hpp"
#include "parex/sim/simulation.hpp"
#include "browser.hpp"

using namespace parex;
namespace fs = std::filesystem;

namespace {

const fs::path kSciroc = fs::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";

struct ReportRun {
  report::RunView view;
  std::string page;
  sim::SimRun sim;
};

ReportRun sciroc_run(int robots, const fs::path& trace_path, std::map<int, std::string> fail = {}) {
  const auto domain = (kSciroc / "domain.pddl").string();
  const auto problem = (kSciroc / ("problem-" + std::to_string(robots) + ".pddl")).string();
  const auto loaded = pddl::load_plan_files(domain, problem, (kSciroc / ("plan-" + std::to_string(robots) + ".plan")).string());
  const auto g = graph::PlanGraph::build(loaded.task, loaded.ground);
  sim::SimRunOptions o;
  for (const auto& s : loaded.ground.steps) o.durations.push_back(s.duration);  // as planned
  o.fail_steps = std::move(fail);
  std::ofstream trace(trace_path);
  o.trace = &trace;
  ReportRun r;
  r.sim = sim::simulate(loaded.task, loaded.ground, g, o);
  trace.close();
  r.view = report::view_of(domain, pddl::load_source(domain)->text, problem, pddl::load_source(problem)->text, bt::read_trace(trace_path.string()));
  r.page = report::html(r.view, "SciRoc");
  return r;
}

fs::path temp(const std::string& name) { return fs::temp_directory_path() / ("parex-report-" + std::to_string(::getpid()) + "-" + name); }

}  // namespace

TEST(Report, EveryStepTheSummaryAndNothingFromElsewhere) {
  const auto trace = temp("sciroc3.jsonl");
  const ReportRun r = sciroc_run(3, trace);
  ASSERT_TRUE(r.sim.result.success);
  const auto& v = r.view;
  EXPECT_EQ(v.steps.size(), r.sim.result.steps.size());
  EXPECT_TRUE(v.has_metrics) << v.graph_note;
  EXPECT_NEAR(v.metrics.makespan, r.sim.metrics.makespan, 1e-6);
  EXPECT_NEAR(v.metrics.bound, r.sim.metrics.bound, 1e-6);
  EXPECT_FALSE(v.predecessors.empty());
  EXPECT_TRUE(std::any_of(v.steps.begin(), v.steps.end(), [](const auto& s) { return s.critical; }));
  EXPECT_FALSE(std::all_of(v.steps.begin(), v.steps.end(), [](const auto& s) { return s.critical; }));
  for (const auto& s : v.steps) {
    // In the Gantt chart and in the graph.
    const std::string attr = "data-step=\"" + std::to_string(s.step) + "\"";
    const auto first = r.page.find(attr);
    ASSERT_NE(first, std::string::npos) << attr;
    EXPECT_NE(r.page.find(attr, first + 1), std::string::npos) << attr;
  }
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.4f", v.metrics.ratio);
  EXPECT_NE(r.page.find(ratio), std::string::npos) << ratio;
  // Self-contained: no link, no script or style fetched.
  EXPECT_EQ(r.page.find(" src="), std::string::npos);
  EXPECT_EQ(r.page.find(" href="), std::string::npos);
  EXPECT_EQ(std::regex_search(r.page, std::regex("https?://(?!www\\.w3\\.org/2000/svg)")), false);
  fs::remove(trace);
}

TEST(Report, AFailedRunShowsTheFailureAndNoBound) {
  const auto trace = temp("failed.jsonl");
  const ReportRun r = sciroc_run(2, trace, {{3, "gripper jammed"}});
  ASSERT_FALSE(r.sim.result.success);
  EXPECT_FALSE(r.view.has_metrics);
  EXPECT_NE(r.page.find("class=\"failed\""), std::string::npos);
  EXPECT_NE(r.page.find("gripper jammed"), std::string::npos);
  EXPECT_NE(r.page.find("no bound"), std::string::npos);
  fs::remove(trace);
}

TEST(ReportInChromium, LoadsWithoutAScriptErrorAndIsKeptAsAScreenshot) {
  if (test::chromium().empty()) GTEST_SKIP() << "no chromium here (scripts/setup installs Debian's chromium): the page is not loaded in a browser";
  const auto trace = temp("browser.jsonl");
  const ReportRun r = sciroc_run(3, trace);
  const fs::path page = temp("report.html");
  std::ofstream(page) << r.page;
  const fs::path shots = fs::path(PAREX_BINARY_DIR) / "screenshots";
  fs::create_directories(shots);
  const auto b = test::browse("file://" + page.string(), shots / "report.png");
  // The script's last line ran: it counted every step of the chart.
  EXPECT_NE(b.dom.find("data-steps=\"" + std::to_string(r.view.steps.size()) + "\""), std::string::npos) << b.dom.substr(0, 400);
  EXPECT_EQ(b.console.find("Uncaught"), std::string::npos) << b.console;
  EXPECT_TRUE(fs::exists(shots / "report.png"));
  fs::remove(page);
  fs::remove(trace);
}

// --chain draws a replanned trace's runs on one clock: r's move fails at 0.5 in run A while s's
// move goes on, adopted by run B (which ends it at 3.5 of B's clock, 4.0 of the chain's); B's
// own steps start at 0.5 of the chain. The adopted step is one step, drawn once.
TEST(Report, AChainOfRunsIsDrawnOnOneClockWithAnAdoptedStepOnce) {
  auto rec = [](std::string run, std::string event, int step, std::vector<std::string> args, double t) {
    bt::TraceRecord r;
    r.run = std::move(run);
    r.event = std::move(event);
    r.step = step;
    r.action = "move";
    r.args = std::move(args);
    r.agent = "sim";
    r.t = t;
    return r;
  };
  std::vector<bt::TraceRecord> trace{
      rec("A", "start", 0, {"r", "home", "depot"}, 0.0), rec("A", "start", 1, {"s", "home", "yard"}, 0.0),
      rec("A", "fail", 0, {"r", "home", "depot"}, 0.5)};
  bt::TraceRecord replan;
  replan.run = "A";
  replan.event = "replan";
  replan.next = "B";
  replan.t = 0.5;
  replan.adopted = {{1, 0}};
  trace.push_back(replan);
  for (auto r : {rec("B", "start", 1, {"r", "home", "yard"}, 0.0), rec("B", "end", 0, {"s", "home", "yard"}, 3.5),
                 rec("B", "end", 1, {"r", "home", "yard"}, 4.0), rec("B", "start", 2, {"r", "yard", "depot"}, 4.0),
                 rec("B", "end", 2, {"r", "yard", "depot"}, 5.0)})
    trace.push_back(r);
  const report::RunView v = report::chain_view_of(trace);
  EXPECT_EQ(v.run, "A -> B");
  ASSERT_EQ(v.steps.size(), 4u);  // r's failed move, s's adopted move once, r's two moves of B
  EXPECT_EQ(v.steps[0].text, "(move r home depot)");
  EXPECT_DOUBLE_EQ(v.steps[0].failed, 0.5);
  EXPECT_EQ(v.steps[1].text, "(move s home yard)");
  EXPECT_DOUBLE_EQ(v.steps[1].start, 0.0);
  EXPECT_DOUBLE_EQ(v.steps[1].end, 4.0);
  EXPECT_DOUBLE_EQ(v.steps[2].start, 0.5);
  EXPECT_DOUBLE_EQ(v.steps[3].end, 5.5);
  EXPECT_FALSE(v.has_metrics);
  EXPECT_NE(v.graph_note.find("a chain of 2 runs"), std::string::npos) << v.graph_note;
  const std::string page = report::html(v, "parex runs " + v.run);
  EXPECT_NE(page.find("(move s home yard)"), std::string::npos);
}

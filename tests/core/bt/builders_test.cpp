// The two tree builders: every step once (compact), the graph's ordering exactly (compact) or
// never more than the graph's (paper), the budget, and Groot2 XML that BehaviorTree.CPP accepts.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "../graph/graph_fixtures.hpp"
#include "parex/bt/tree.hpp"

using namespace parex;
using bt::NodeKind;
using bt::WaitFor;
using graph::At;

namespace {

// For each step, what the tree makes it wait for before it may start: (step, succeeded?)
// pairs, intersected over its occurrences (a singleton starts at whichever occurrence runs).
std::map<int, std::set<std::pair<int, bool>>> enforced(const bt::Tree& t) {
  std::map<int, std::vector<std::set<std::pair<int, bool>>>> per_occurrence;
  std::function<void(int, std::set<std::pair<int, bool>>)> walk = [&](int n, std::set<std::pair<int, bool>> before) {
    const auto& node = t.node(n);
    if (node.kind == NodeKind::action) {
      per_occurrence[node.step].push_back(before);
      return;
    }
    if (node.kind == NodeKind::wait) return;
    for (int c : node.children) {
      walk(c, before);
      if (node.kind == NodeKind::sequence) {
        // whatever this child contains must have succeeded before the next child runs
        std::function<void(int)> collect = [&](int x) {
          const auto& xn = t.node(x);
          if (xn.kind == NodeKind::action) before.insert({xn.step, true});
          if (xn.kind == NodeKind::wait) before.insert({xn.step, xn.wait_for == WaitFor::succeeded});
          for (int y : xn.children) collect(y);
        };
        collect(c);
      }
    }
  };
  walk(t.root, {});
  std::map<int, std::set<std::pair<int, bool>>> out;
  for (auto& [step, occ] : per_occurrence) {
    std::set<std::pair<int, bool>> common = occ[0];
    for (std::size_t i = 1; i < occ.size(); ++i) {
      std::set<std::pair<int, bool>> next;
      for (const auto& c : common) {
        if (occ[i].count(c)) next.insert(c);
      }
      common = next;
    }
    out[step] = common;
  }
  return out;
}

int occurrences(const bt::Tree& t, int step) {
  int n = 0;
  for (const auto& node : t.nodes) n += node.kind == NodeKind::action && node.step == step ? 1 : 0;
  return n;
}

// The happening edges the tree and the action units enforce: waits and tree position into
// STARTs, plus the graph's own edges into ENDs (the unit holds its END) and the durations.
std::vector<std::pair<int, int>> tree_edges(const bt::Tree& t, const graph::PlanGraph& g) {
  std::vector<std::pair<int, int>> edges;
  for (auto& [step, deps] : enforced(t)) {
    for (auto [p, succeeded] : deps) {
      if (p != step) edges.emplace_back(graph::node_of(p, succeeded ? At::end : At::start), graph::node_of(step, At::start));
    }
  }
  for (const auto& e : g.edges()) {
    if (graph::at_of(e.to) == At::end) edges.emplace_back(e.from, e.to);
  }
  return edges;
}


}  // namespace

TEST(CompactBuilder, PapersThreeRobotPlanHasEveryStepOnce) {
  const std::filesystem::path dir = std::filesystem::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";
  auto l = pddl::load_plan_files((dir / "domain.pddl").string(), (dir / "problem-3.pddl").string(), (dir / "plan-3.plan").string());
  const auto g = graph::PlanGraph::build(l.task, l.ground);
  const auto t = bt::build_compact(g);
  for (int s = 0; s < g.step_count(); ++s) EXPECT_EQ(occurrences(t, s), 1) << s;
  EXPECT_EQ(t.node(t.root).kind, NodeKind::parallel);
}

TEST(CompactBuilder, WaitStartedWhereOnlyTheStartIsNeeded) {
  // 1 needs what 0 gives at its START; 2 needs 0's end product and 1's: 2 hangs under one of them.
  auto b = test::tokens("0: (quick t0 t1) [1]\n0.001: (make t1 t2) [1]\n0.5: (make t0 t3) [1]\n1.501: (join t2 t3 t4) [1]\n");
  const auto t = bt::build_compact(b.graph);
  bool wait_started = false;
  for (const auto& n : t.nodes) wait_started |= n.kind == NodeKind::wait && n.wait_for == WaitFor::started && n.step == 0;
  EXPECT_TRUE(wait_started) << bt::to_text(t, b.graph);
}

TEST(TreeProperties, CompactEnforcesExactlyTheGraphsOrderAndPaperNothingMore) {
  int checked = 0;
  for (const auto& plan : test::random_token_plans(80, 11)) {
    auto b = test::tokens(plan);
    const auto& g = b.graph;
    const auto graph_reach = test::reachability(g.node_count(), test::edge_pairs(g));

    const auto compact = bt::build_compact(g);
    for (int s = 0; s < g.step_count(); ++s) ASSERT_EQ(occurrences(compact, s), 1) << plan;
    auto tree_e = tree_edges(compact, g);
    for (int s = 0; s < g.step_count(); ++s) tree_e.emplace_back(graph::node_of(s, At::start), graph::node_of(s, At::end));
    ASSERT_EQ(test::reachability(g.node_count(), tree_e), graph_reach) << "compact tree differs from the graph for\n"
                                                                       << plan << bt::to_text(compact, g);

    const auto paper = bt::build_paper(g);
    for (auto& [step, deps] : enforced(paper)) {
      for (auto [p, succeeded] : deps) {
        (void)succeeded;
        if (p == step) continue;
        // the paper waits for p to succeed; the graph must at least order p's start before step's start
        EXPECT_TRUE(graph_reach[graph::node_of(p, At::start)][graph::node_of(step, At::start)])
            << "paper tree orders " << p << " before " << step << " without the graph\n" << plan;
      }
    }
    for (int s = 0; s < g.step_count(); ++s) EXPECT_GE(occurrences(paper, s), 1);
    ++checked;
  }
  EXPECT_EQ(checked, 80);
}

TEST(PaperBuilder, ReportsItsBudgetInsteadOfRunningOutOfMemory) {
  // A lattice: every step needs the two steps of the previous layer -> exponential paper tree.
  std::vector<graph::StepInfo> steps;
  std::vector<graph::Edge> edges;
  const int layers = 30;
  for (int l = 0; l < layers; ++l) {
    for (int k = 0; k < 2; ++k) {
      const int s = 2 * l + k;
      steps.push_back({s, "a", {}, "(a)", static_cast<double>(l), 1.0, s + 1});
      if (l > 0) {
        for (int p : {2 * (l - 1), 2 * (l - 1) + 1}) edges.push_back({graph::node_of(p, At::end), graph::node_of(s, At::start), graph::EdgeKind::causal, "x"});
      }
    }
  }
  const auto g = graph::PlanGraph::from_edges(steps, edges, true);
  try {
    bt::build_paper(g, 5000);
    FAIL() << "a 2^30 tree fit in 5000 nodes";
  } catch (const bt::BudgetExceeded& e) {
    EXPECT_EQ(e.nodes(), 5000u);
    EXPECT_NE(std::string(e.what()).find("exceeded its budget after 5000 nodes"), std::string::npos);
  }
  EXPECT_LE(bt::build_compact(g).size(), static_cast<std::size_t>(4 * g.step_count() + 2));
}

TEST(Builders, UnknownBuilderNameIsRefused) {
  auto b = test::tokens("0: (make t0 t1) [1]\n");
  EXPECT_THROW(bt::build_tree("fancy", b.graph), std::invalid_argument);
}

// --- Groot2 / BehaviorTree.CPP v4 XML, checked against what the library accepts (docs/groot.md) --

namespace {

void expect_loads_in_btcpp(const std::string& xml) {
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(xml.c_str()), tinyxml2::XML_SUCCESS);
  const auto* root = doc.RootElement();
  ASSERT_STREQ(root->Name(), "root");
  EXPECT_STREQ(root->Attribute("BTCPP_format"), "4");
  const char* main = root->Attribute("main_tree_to_execute");
  int trees = 0;
  int models = 0;
  std::map<std::string, std::pair<std::string, std::set<std::string>>> declared;  // id -> category, ports
  for (auto* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
    if (std::string(e->Name()) == "BehaviorTree") ++trees;
    if (std::string(e->Name()) == "TreeNodesModel") {
      ++models;
      for (auto* m = e->FirstChildElement(); m; m = m->NextSiblingElement()) {
        std::set<std::string> ports;
        for (auto* p = m->FirstChildElement(); p; p = p->NextSiblingElement()) ports.insert(p->Attribute("name"));
        declared[m->Attribute("ID")] = {m->Name(), ports};
      }
    }
  }
  EXPECT_EQ(trees, 1);
  EXPECT_LE(models, 1);
  if (main) {
    EXPECT_STREQ(root->FirstChildElement("BehaviorTree")->Attribute("ID"), main);
  }
  const auto* bt_el = root->FirstChildElement("BehaviorTree");
  int children = 0;
  for (auto* c = bt_el->FirstChildElement(); c; c = c->NextSiblingElement()) ++children;
  EXPECT_EQ(children, 1) << "a <BehaviorTree> has exactly one child";
  const std::set<std::string> controls{"Sequence", "Parallel", "Fallback"};
  std::function<void(const tinyxml2::XMLElement*, int)> check = [&](const tinyxml2::XMLElement* e, int depth) {
    const std::string name = e->Name();
    EXPECT_LE(depth, bt::kGrootMaxDepth);
    EXPECT_EQ(name.find_first_of(".: /"), std::string::npos) << name;
    int kids = 0;
    for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) ++kids;
    if (controls.count(name)) {
      EXPECT_GE(kids, 1) << name << " needs a child";
      if (name == "Parallel") {
        EXPECT_NE(e->Attribute("success_count"), nullptr);
        EXPECT_NE(e->Attribute("failure_count"), nullptr);
        EXPECT_EQ(e->Attribute("success_threshold"), nullptr);
        EXPECT_LE(e->IntAttribute("success_count"), kids);
      }
    } else {
      auto it = declared.find(name);
      ASSERT_NE(it, declared.end()) << "node type " << name << " is not declared in <TreeNodesModel>";
      if (it->second.first == "Decorator") {
        EXPECT_EQ(kids, 1) << name;
      } else {
        EXPECT_EQ(kids, 0) << name;
      }
      for (auto* a = e->FirstAttribute(); a; a = a->Next()) {
        const std::string attr = a->Name();
        if (attr == "name" || attr[0] == '_') continue;
        EXPECT_TRUE(it->second.second.count(attr)) << "attribute " << attr << " of " << name << " is not a declared port";
      }
    }
    for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) check(c, depth + 1);
  };
  check(bt_el->FirstChildElement(), 1);
}

}  // namespace

TEST(GrootExport, BothBuildersProduceXmlBehaviorTreeCppAccepts) {
  const std::filesystem::path dir = std::filesystem::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";
  for (int robots = 1; robots <= 4; ++robots) {
    const std::string n = std::to_string(robots);
    auto l = pddl::load_plan_files((dir / "domain.pddl").string(), (dir / ("problem-" + n + ".pddl")).string(),
                                   (dir / ("plan-" + n + ".plan")).string());
    const auto g = graph::PlanGraph::build(l.task, l.ground);
    expect_loads_in_btcpp(bt::to_groot(bt::build_compact(g), g));
    expect_loads_in_btcpp(bt::to_groot(bt::build_paper(g), g));
  }
}

TEST(GrootExport, ALongChainStaysFlatEnoughToLoad) {
  std::vector<graph::StepInfo> steps;
  std::vector<graph::Edge> edges;
  for (int s = 0; s < 1000; ++s) {
    steps.push_back({s, "a", {}, "(a)", static_cast<double>(s), 1.0, s + 1});
    if (s) edges.push_back({graph::node_of(s - 1, At::end), graph::node_of(s, At::start), graph::EdgeKind::causal, "x"});
  }
  const auto g = graph::PlanGraph::from_edges(steps, edges, true);
  const auto compact = bt::build_compact(g);
  EXPECT_LE(compact.depth(), 3);
  expect_loads_in_btcpp(bt::to_groot(compact, g));
  const auto paper = bt::build_paper(g);
  EXPECT_LE(paper.depth(), 3);  // nested Sequences flatten into one
}

namespace {

// A lattice of `width` columns and `layers` layers: step (l, j) needs steps (l-1, j) and
// (l-1, j+1 mod width), as parex-bench fleet's lattices do.
graph::PlanGraph lattice_graph(int width, int layers) {
  std::vector<graph::StepInfo> steps;
  std::vector<graph::Edge> edges;
  for (int l = 0; l < layers; ++l) {
    for (int j = 0; j < width; ++j) {
      const int s = l * width + j;
      steps.push_back({s, "a", {}, "(a)", static_cast<double>(l), 1.0, s + 1});
      if (l == 0) continue;
      for (int p : {(l - 1) * width + j, (l - 1) * width + (j + 1) % width}) {
        edges.push_back({graph::node_of(p, At::end), graph::node_of(s, At::start), graph::EdgeKind::causal, "x"});
      }
    }
  }
  return graph::PlanGraph::from_edges(steps, edges, true);
}

}  // namespace

TEST(GrootExport, TheFileGrowsWithTheNodesNotWithTheirDepth) {
  struct Export {
    std::size_t bytes = 0;
    std::size_t nodes = 0;
    int depth = 0;
    std::size_t widest_indent = 0;
    std::string xml;
  };
  auto export_lattice = [](int width, int layers) {
    const auto g = lattice_graph(width, layers);
    const auto tree = bt::build_compact(g);
    const auto groot = bt::groot_tree(tree, g);
    Export e{groot.xml.size(), groot.nodes.size(), tree.depth(), 0, groot.xml};
    std::istringstream lines(groot.xml);
    for (std::string line; std::getline(lines, line);) e.widest_indent = std::max(e.widest_indent, line.find_first_not_of(' '));
    return e;
  };
  // The small one stays within the 100 levels Debian's tinyxml2 parses (BehaviorTree.CPP's own
  // copy takes 256), so it is also loaded.
  const Export small = export_lattice(10, 20);
  const Export large = export_lattice(10, 500);  // 5,000 steps
  expect_loads_in_btcpp(small.xml);
  ASSERT_GT(large.depth, 4 * small.depth) << "the larger lattice's tree should nest much deeper";
  EXPECT_LT(large.bytes, 10u * 1000 * 1000);
  EXPECT_LE(large.widest_indent, 24u);
  // Twenty-five times the nodes at several times the depth: about the same bytes per node.
  const double small_per_node = static_cast<double>(small.bytes) / static_cast<double>(small.nodes);
  const double large_per_node = static_cast<double>(large.bytes) / static_cast<double>(large.nodes);
  EXPECT_LT(large_per_node, 1.2 * small_per_node) << small.bytes << " bytes for " << small.nodes << " nodes (depth " << small.depth
                                                   << ") against " << large.bytes << " for " << large.nodes << " (depth " << large.depth << ")";
}

TEST(TreeCorpus, EveryCorpusPlanBuildsBothTrees) {
  namespace fs = std::filesystem;
  if (!fs::exists(test::corpus_dir())) GTEST_SKIP() << "corpus not found at " << test::corpus_dir();
  int over_budget = 0;
  const int plans = test::for_each_corpus_plan([&](const fs::path&, pddl::LoadedPlan&, const graph::PlanGraph& g) {
  const auto compact = bt::build_compact(g);
  for (int s = 0; s < g.step_count(); ++s) EXPECT_EQ(occurrences(compact, s), 1);
  expect_loads_in_btcpp(bt::to_groot(compact, g));
  try {
    const auto paper = bt::build_paper(g, 200000);
    for (int s = 0; s < g.step_count(); ++s) EXPECT_GE(occurrences(paper, s), 1);
  } catch (const bt::BudgetExceeded&) {
    ++over_budget;
  }
  });
  EXPECT_EQ(plans, 47);
  std::cout << over_budget << " of " << plans << " corpus plans exceed the paper builder's budget of 200000 nodes\n";
}

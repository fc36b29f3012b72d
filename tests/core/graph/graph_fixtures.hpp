// Fixtures for the graph and tree tests: the paper's example domain and a "tokens" domain in
// which each plan shape (fan-out, fan-in, diamond, threats, numeric resources) is easy to write.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "parex/graph/plan_graph.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/pddl/validator.hpp"

namespace parex::test {

inline const char* kSimpleDomain = R"PDDL(
(define (domain simple)
(:types robot room)
(:predicates (robot_at ?r - robot ?ro - room) (connected ?ro1 ?ro2 - room))
(:durative-action move
  :parameters (?r - robot ?r1 ?r2 - room)
  :duration ( = ?duration 5)
  :condition (and (at start(connected ?r1 ?r2)) (at start(robot_at ?r ?r1)))
  :effect (and (at start(not(robot_at ?r ?r1))) (at end(robot_at ?r ?r2)))))
)PDDL";

inline const char* kSimpleProblem = R"PDDL(
(define (problem problem_1) (:domain simple)
(:objects r2d2 - robot bedroom living kitchen - room)
(:init (robot_at r2d2 bedroom) (connected living bedroom) (connected bedroom living)
       (connected living kitchen) (connected kitchen living))
(:goal (and (robot_at r2d2 kitchen))))
)PDDL";

inline const char* kTokensDomain = R"PDDL(
(define (domain tokens)
 (:types token)
 (:predicates (has ?t - token))
 (:functions (fuel))
 (:durative-action make :parameters (?a ?b - token) :duration (= ?duration 1)
   :condition (at start (has ?a)) :effect (at end (has ?b)))
 (:durative-action quick :parameters (?a ?b - token) :duration (= ?duration 1)
   :condition (at start (has ?a)) :effect (at start (has ?b)))
 (:durative-action join :parameters (?a ?b ?c - token) :duration (= ?duration 1)
   :condition (and (at start (has ?a)) (at start (has ?b))) :effect (at end (has ?c)))
 (:durative-action hold :parameters (?a - token) :duration (= ?duration 5)
   :condition (over all (has ?a)) :effect ())
 (:durative-action take :parameters (?a ?b - token) :duration (= ?duration 1)
   :condition (at start (has ?a)) :effect (and (at start (not (has ?a))) (at end (has ?b))))
 (:durative-action burn :parameters () :duration (= ?duration 1)
   :condition (at start (>= (fuel) 1)) :effect (at end (decrease (fuel) 1))))
)PDDL";

inline const char* kTokensProblem = R"PDDL(
(define (problem t) (:domain tokens)
 (:objects t0 t1 t2 t3 t4 t5 t6 t7 t8 t9 - token)
 (:init (has t0) (= (fuel) 3))
 (:goal (and)))
)PDDL";

struct Built {
  pddl::LoadedPlan loaded;
  graph::PlanGraph graph;
};

inline Built build(const char* domain, const char* problem, const std::string& plan, bool reduce = true) {
  auto loaded = pddl::load_plan_texts("d.pddl", domain, "p.pddl", problem, "x.plan", plan);
  graph::GraphOptions o;
  o.reduce = reduce;
  auto g = graph::PlanGraph::build(loaded.task, loaded.ground, o);
  return Built{std::move(loaded), std::move(g)};
}

inline Built tokens(const std::string& plan, bool reduce = true) { return build(kTokensDomain, kTokensProblem, plan, reduce); }

// Edges as (from step, from at, to step, to at, kind), sorted, without duration edges.
using EdgeRow = std::tuple<int, graph::At, int, graph::At, graph::EdgeKind>;
inline std::vector<EdgeRow> order_edges(const graph::PlanGraph& g) {
  std::vector<EdgeRow> rows;
  for (const auto& e : g.edges()) {
    if (e.kind == graph::EdgeKind::duration) continue;
    rows.emplace_back(graph::step_of(e.from), graph::at_of(e.from), graph::step_of(e.to), graph::at_of(e.to), e.kind);
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

// Reachability between happenings (for small graphs): reach[u] = nodes reachable from u.
inline std::vector<std::vector<bool>> reachability(int nodes, const std::vector<std::pair<int, int>>& edges) {
  std::vector<std::vector<int>> succ(static_cast<std::size_t>(nodes));
  for (auto [a, b] : edges) succ[static_cast<std::size_t>(a)].push_back(b);
  std::vector<std::vector<bool>> reach(static_cast<std::size_t>(nodes), std::vector<bool>(static_cast<std::size_t>(nodes), false));
  for (int u = 0; u < nodes; ++u) {
    std::vector<int> stack{u};
    while (!stack.empty()) {
      int x = stack.back();
      stack.pop_back();
      for (int y : succ[static_cast<std::size_t>(x)]) {
        if (!reach[static_cast<std::size_t>(u)][static_cast<std::size_t>(y)]) {
          reach[static_cast<std::size_t>(u)][static_cast<std::size_t>(y)] = true;
          stack.push_back(y);
        }
      }
    }
  }
  return reach;
}

inline std::vector<std::pair<int, int>> edge_pairs(const graph::PlanGraph& g) {
  std::vector<std::pair<int, int>> out;
  for (const auto& e : g.edges()) out.emplace_back(e.from, e.to);
  return out;
}

// The shared corpus (absent in a user's clone: tests skip then).
inline std::filesystem::path corpus_dir() {
  if (const char* env = std::getenv("PAREX_CORPUS")) return env;
  return std::filesystem::path(PAREX_SOURCE_DIR) / ".." / "shared" / "corpus";
}

// Loads every corpus plan with its graph and calls f(plan path, loaded plan, graph); returns
// how many plans there were.
template <class F>
int for_each_corpus_plan(F&& f) {
  namespace fs = std::filesystem;
  int plans = 0;
  for (const auto& dir : fs::directory_iterator(corpus_dir())) {
    if (!dir.is_directory()) continue;
    for (const auto& file : fs::directory_iterator(dir.path())) {
      if (file.path().extension() != ".plan") continue;
      const std::string stem = file.path().filename().string().substr(0, 3);
      auto l = pddl::load_plan_files((dir.path() / "domain.pddl").string(), (dir.path() / (stem + ".pddl")).string(), file.path().string());
      const auto g = graph::PlanGraph::build(l.task, l.ground);
      f(file.path(), l, g);
      ++plans;
    }
  }
  return plans;
}

// Random valid plans over the tokens domain: steps appended with random start offsets, kept
// only if the checker accepts them. Six tokens keep the share of valid candidates high.
inline std::vector<std::string> random_token_plans(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::string> plans;
  const char* tok[] = {"t0", "t1", "t2", "t3", "t4", "t5"};
  while (static_cast<int>(plans.size()) < count) {
    std::string plan;
    double t = 0;
    const int n = 4 + static_cast<int>(rng() % 14);
    for (int i = 0; i < n; ++i) {
      const auto a = tok[rng() % 6], b = tok[rng() % 6], c = tok[rng() % 6];
      std::string step;
      switch (rng() % 6) {
        case 0: step = std::string("(make ") + a + " " + b + ") [1]"; break;
        case 1: step = std::string("(quick ") + a + " " + b + ") [1]"; break;
        case 2: step = std::string("(join ") + a + " " + b + " " + c + ") [1]"; break;
        case 3: step = std::string("(hold ") + a + ") [5]"; break;
        case 4: step = std::string("(take ") + a + " " + b + ") [1]"; break;
        default: step = "(burn) [1]"; break;
      }
      t += static_cast<double>(rng() % 4) * 0.5 + 0.001;
      plan += std::to_string(t) + ": " + step + "\n";
    }
    auto l = pddl::load_plan_texts("d", kTokensDomain, "p", kTokensProblem, "x", plan);
    if (pddl::check_plan(l.task, l.ground).valid) plans.push_back(plan);
  }
  return plans;
}

}  // namespace parex::test

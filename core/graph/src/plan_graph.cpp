// Indexing, cycle detection, transitive reduction (visited sets, never path enumeration),
// the step-level view and critical-path analysis.
#include <algorithm>
#include <map>
#include <queue>
#include <set>
#include <utility>

#include "parex/graph/plan_graph.hpp"

namespace parex::graph {

PlanGraph PlanGraph::from_edges(std::vector<StepInfo> steps, std::vector<Edge> edges, bool reduce) {
  PlanGraph g;
  g.steps_ = std::move(steps);
  // One edge per ordered pair: the duration edge wins (it carries the weight), then causal.
  std::map<std::pair<int, int>, Edge> unique;
  for (auto& e : edges) {
    auto [it, inserted] = unique.try_emplace({e.from, e.to}, e);
    if (!inserted && static_cast<int>(e.kind) < static_cast<int>(it->second.kind)) it->second = e;
  }
  for (int s = 0; s < g.step_count(); ++s) {
    unique.try_emplace({node_of(s, At::start), node_of(s, At::end)}, Edge{node_of(s, At::start), node_of(s, At::end), EdgeKind::duration, ""});
  }
  for (auto& [key, e] : unique) g.edges_.push_back(std::move(e));
  g.release_.assign(static_cast<std::size_t>(g.node_count()), 0.0);
  g.index();
  if (reduce) {
    g.reduce();
    g.index();
  }
  return g;
}

void PlanGraph::index() {
  const auto n = static_cast<std::size_t>(node_count());
  preds_.assign(n, {});
  succs_.assign(n, {});
  for (const auto& e : edges_) {
    if (e.from < 0 || e.to < 0 || static_cast<std::size_t>(e.from) >= n || static_cast<std::size_t>(e.to) >= n) {
      throw PlanGraphError("edge refers to a happening that does not exist");
    }
    succs_[static_cast<std::size_t>(e.from)].push_back(e.to);
    preds_[static_cast<std::size_t>(e.to)].push_back(e.from);
  }
  // Kahn's algorithm; the smallest node first keeps the order deterministic.
  std::vector<int> indegree(n, 0);
  for (const auto& e : edges_) ++indegree[static_cast<std::size_t>(e.to)];
  std::priority_queue<int, std::vector<int>, std::greater<>> ready;
  for (std::size_t v = 0; v < n; ++v) {
    if (indegree[v] == 0) ready.push(static_cast<int>(v));
  }
  topo_.clear();
  while (!ready.empty()) {
    const int v = ready.top();
    ready.pop();
    topo_.push_back(v);
    for (int w : succs_[static_cast<std::size_t>(v)]) {
      if (--indegree[static_cast<std::size_t>(w)] == 0) ready.push(w);
    }
  }
  if (topo_.size() != n) {
    std::set<int> in_cycle;
    for (std::size_t v = 0; v < n; ++v) {
      if (indegree[v] > 0) in_cycle.insert(step_of(static_cast<int>(v)));
    }
    std::string names;
    for (int s : in_cycle) {
      if (names.size() > 200) {
        names += ", ...";
        break;
      }
      names += (names.empty() ? "" : ", ") + std::to_string(s) + " " + steps_[static_cast<std::size_t>(s)].text;
    }
    throw PlanGraphError("the ordering constraints form a cycle through steps " + names);
  }
}

void PlanGraph::reduce() {
  const auto n = static_cast<std::size_t>(node_count());
  std::vector<int> position(n);
  for (std::size_t i = 0; i < topo_.size(); ++i) position[static_cast<std::size_t>(topo_[i])] = static_cast<int>(i);
  std::map<std::pair<int, int>, const Edge*> by_pair;
  for (const auto& e : edges_) by_pair[{e.from, e.to}] = &e;

  std::vector<int> stamp(n, -1);
  std::vector<Edge> kept;
  std::vector<int> stack;
  for (int u : topo_) {
    auto succ = succs_[static_cast<std::size_t>(u)];
    std::sort(succ.begin(), succ.end(), [&](int a, int b) { return position[static_cast<std::size_t>(a)] < position[static_cast<std::size_t>(b)]; });
    // Nothing past the last direct successor can make an edge redundant: the search stops there.
    const int horizon = succ.empty() ? 0 : position[static_cast<std::size_t>(succ.back())];
    for (std::size_t k = 0; k < succ.size(); ++k) {
      const int v = succ[k];
      const Edge& e = *by_pair.at({u, v});
      const bool reachable = stamp[static_cast<std::size_t>(v)] == u;
      // Duration edges carry the action's time: kept even when another path orders them.
      if (!reachable || e.kind == EdgeKind::duration) kept.push_back(e);
      if (reachable || k + 1 == succ.size()) continue;
      stack.push_back(v);
      stamp[static_cast<std::size_t>(v)] = u;
      while (!stack.empty()) {
        const int x = stack.back();
        stack.pop_back();
        for (int y : succs_[static_cast<std::size_t>(x)]) {
          if (stamp[static_cast<std::size_t>(y)] != u && position[static_cast<std::size_t>(y)] <= horizon) {
            stamp[static_cast<std::size_t>(y)] = u;
            stack.push_back(y);
          }
        }
      }
    }
  }
  edges_ = std::move(kept);
}

std::vector<std::vector<int>> PlanGraph::step_predecessors() const {
  // Only what must happen before a step STARTS: edges into ENDs are held by the action unit.
  const auto steps = static_cast<std::size_t>(step_count());
  std::vector<std::set<int>> direct(steps);
  for (const auto& e : edges_) {
    if (at_of(e.to) != At::start || step_of(e.from) == step_of(e.to)) continue;
    direct[static_cast<std::size_t>(step_of(e.to))].insert(step_of(e.from));
  }
  // Reduce at step level: drop p -> s when p reaches s through another predecessor. Visit
  // predecessors from the latest START down, marking everything each one reaches backwards.
  std::vector<int> position(steps, 0);
  int pos = 0;
  for (int v : topo_) {
    if (at_of(v) == At::start) position[static_cast<std::size_t>(step_of(v))] = pos++;
  }
  std::vector<std::vector<int>> reduced(steps);
  std::vector<int> stamp(steps, -1);
  std::vector<int> stack;
  for (std::size_t s = 0; s < steps; ++s) {
    std::vector<int> preds(direct[s].begin(), direct[s].end());
    std::sort(preds.begin(), preds.end(), [&](int a, int b) { return position[static_cast<std::size_t>(a)] > position[static_cast<std::size_t>(b)]; });
    const int mark = static_cast<int>(s);
    // Ancestors earlier than the earliest predecessor cannot be one of them: prune there.
    const int horizon = preds.empty() ? 0 : position[static_cast<std::size_t>(preds.back())];
    for (std::size_t k = 0; k < preds.size(); ++k) {
      const int p = preds[k];
      if (stamp[static_cast<std::size_t>(p)] == mark) continue;  // implied by a later predecessor
      reduced[s].push_back(p);
      if (k + 1 == preds.size()) continue;
      stack.push_back(p);
      stamp[static_cast<std::size_t>(p)] = mark;
      while (!stack.empty()) {
        const int x = stack.back();
        stack.pop_back();
        for (int y : direct[static_cast<std::size_t>(x)]) {
          if (stamp[static_cast<std::size_t>(y)] != mark && position[static_cast<std::size_t>(y)] >= horizon) {
            stamp[static_cast<std::size_t>(y)] = mark;
            stack.push_back(y);
          }
        }
      }
    }
    std::sort(reduced[s].begin(), reduced[s].end());
  }
  return reduced;
}

std::vector<std::vector<int>> PlanGraph::step_successors() const {
  const auto preds = step_predecessors();
  std::vector<std::vector<int>> succ(preds.size());
  for (std::size_t s = 0; s < preds.size(); ++s) {
    for (int p : preds[s]) succ[static_cast<std::size_t>(p)].push_back(static_cast<int>(s));
  }
  return succ;
}

std::vector<double> planned_durations(const PlanGraph& g) {
  std::vector<double> d;
  for (const auto& s : g.steps()) d.push_back(s.duration);
  return d;
}

CriticalPath critical_path(const PlanGraph& g, const std::vector<double>& durations) {
  const auto n = static_cast<std::size_t>(g.node_count());
  CriticalPath cp;
  cp.earliest.assign(n, 0.0);
  auto weight = [&](int from, int to) {
    return (step_of(from) == step_of(to) && at_of(from) == At::start && at_of(to) == At::end)
               ? durations[static_cast<std::size_t>(step_of(from))]
               : 0.0;
  };
  for (int v : g.topological_order()) {
    double t = g.release(v);
    for (int p : g.preds(v)) t = std::max(t, cp.earliest[static_cast<std::size_t>(p)] + weight(p, v));
    cp.earliest[static_cast<std::size_t>(v)] = t;
    cp.bound = std::max(cp.bound, t);
  }
  cp.latest.assign(n, cp.bound);
  const auto& topo = g.topological_order();
  for (auto it = topo.rbegin(); it != topo.rend(); ++it) {
    const int v = *it;
    double t = cp.bound;
    for (int s : g.succs(v)) t = std::min(t, cp.latest[static_cast<std::size_t>(s)] - weight(v, s));
    cp.latest[static_cast<std::size_t>(v)] = t;
  }
  return cp;
}

}  // namespace parex::graph

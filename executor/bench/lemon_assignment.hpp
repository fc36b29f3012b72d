// The reference the award's own solver (parex/dispatch/assignment.hpp) is measured and tested
// against: the same problem as a min-cost flow solved by LEMON's network simplex (liblemon-dev).
// Costs in integer microseconds, as the solver's; returns the total in those ticks and fills
// `column` (row -> column or -1).
#pragma once

#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace parex::bench {

inline std::int64_t lemon_assignment(const Eigen::MatrixXd& cost, std::vector<int>& column) {
  using Graph = lemon::SmartDigraph;
  Graph g;
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  const auto s = g.addNode(), t = g.addNode();
  std::vector<Graph::Node> r, c;
  for (int i = 0; i < rows; ++i) r.push_back(g.addNode());
  for (int j = 0; j < cols; ++j) c.push_back(g.addNode());
  Graph::ArcMap<std::int64_t> cap(g), price(g);
  std::vector<std::pair<Graph::Arc, std::pair<int, int>>> pairs;
  for (int i = 0; i < rows; ++i) {
    const auto a = g.addArc(s, r[static_cast<std::size_t>(i)]);
    cap[a] = 1, price[a] = 0;
  }
  for (int j = 0; j < cols; ++j) {
    const auto a = g.addArc(c[static_cast<std::size_t>(j)], t);
    cap[a] = 1, price[a] = 0;
  }
  std::int64_t big = 1;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      if (!std::isfinite(cost(i, j))) continue;
      const auto a = g.addArc(r[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(j)]);
      cap[a] = 1, price[a] = std::llround(cost(i, j) * 1e6);
      big += std::abs(price[a]);
      pairs.push_back({a, {i, j}});
    }
  // Every unit of flow that bypasses the matching costs more than all the matching's arcs: the
  // most rows are assigned first, the least total second.
  const int k = std::min(rows, cols);
  const auto bypass = g.addArc(s, t);
  cap[bypass] = k, price[bypass] = big;
  Graph::NodeMap<std::int64_t> supply(g, 0);
  supply[s] = k, supply[t] = -k;
  lemon::NetworkSimplex<Graph, std::int64_t, std::int64_t> simplex(g);
  simplex.upperMap(cap).costMap(price).supplyMap(supply).run();
  column.assign(static_cast<std::size_t>(rows), -1);
  std::int64_t total = 0;
  for (const auto& [a, ij] : pairs)
    if (simplex.flow(a) > 0) {
      column[static_cast<std::size_t>(ij.first)] = ij.second;
      total += price[a];
    }
  return total;
}

}  // namespace parex::bench

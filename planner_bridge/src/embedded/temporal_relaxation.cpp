// The temporal relaxation: facts reached in time order (a lower bound on the makespan), and the
// relaxed plan of that pass as the search's heuristic.
#include <algorithm>
#include <cmath>

#include "search.hpp"

namespace parex::planner::embedded {

double Search::time_estimate(const State& s) {
  const double now = std::isfinite(s.last) ? s.last : 0.0;
  const double inf = std::numeric_limits<double>::infinity();
  ft_.assign(static_cast<std::size_t>(heur_.facts), inf);
  fach_.assign(static_cast<std::size_t>(heur_.facts), -1);
  ast_.assign(tpre_all_.size(), inf);
  auto& heap = heap_;
  heap = {};
  auto relax = [&](FactId f, double t, int achiever) {
    if (t < ft_[static_cast<std::size_t>(f)]) {
      ft_[static_cast<std::size_t>(f)] = t;
      fach_[static_cast<std::size_t>(f)] = achiever;
      heap.emplace(t, f);
    }
  };
  const auto& bits = s.kb.fact_bits();
  for (std::size_t f = 0; f < bits.size() && f < ft_.size(); ++f)
    if (bits[f]) relax(static_cast<FactId>(f), now, -1);
  double last_end = now;
  for (std::size_t i = 0; i < s.running.size(); ++i) {
    const auto& r = s.running[i];
    last_end = std::max(last_end, r.end());
    for (FactId f : end_adds_[static_cast<std::size_t>(r.action)]) relax(f, r.end(), -2 - static_cast<int>(i));
  }
  for (std::size_t i = s.tils_done; i < tils_.size(); ++i)
    if (tils_[i].positive) relax(tils_[i].fact, tils_[i].time, -1);
  auto fire = [&](std::size_t a) {
    double st = now;
    for (FactId p : tpre_start_[a]) st = std::max(st, ft_[static_cast<std::size_t>(p)]);
    double en = st + dur_[a];
    for (FactId p : tpre_end_[a]) en = std::max(en, ft_[static_cast<std::size_t>(p)]);
    ast_[a] = st;
    for (FactId f : tstart_add_[a]) relax(f, st, static_cast<int>(a));
    for (FactId f : end_adds_[a]) relax(f, en, static_cast<int>(a));
  };
  tunsat_.resize(tpre_all_.size());
  for (std::size_t a = 0; a < tpre_all_.size(); ++a) {
    tunsat_[a] = static_cast<int>(tpre_all_[a].size());
    if (tunsat_[a] == 0) fire(a);
  }
  while (!heap.empty()) {
    const auto [t, f] = heap.top();
    heap.pop();
    if (t > ft_[static_cast<std::size_t>(f)]) continue;
    for (int a : tby_pre_[static_cast<std::size_t>(f)])
      if (--tunsat_[static_cast<std::size_t>(a)] == 0) fire(static_cast<std::size_t>(a));
  }
  double g = last_end;
  for (FactId f : heur_.goal) g = std::max(g, ft_[static_cast<std::size_t>(f)]);
  return g;
}

Heuristic::Result Search::temporal_ff(const State& s, double* bound) {
  Heuristic::Result r;
  const double b = time_estimate(s);
  if (bound) *bound = b;
  if (!std::isfinite(b) || !heur_.goal_possible) return r;
  const double now = std::isfinite(s.last) ? s.last : 0.0;
  return extract_relaxed_plan(heur_.goal, fach_, tpre_all_.size(), actions_.size(), s.running.size(), scratch_,
                              [&](int a) -> const std::vector<FactId>& { return tpre_all_[static_cast<std::size_t>(a)]; },
                              [&](int a) { return ast_[static_cast<std::size_t>(a)] <= now + 1e-9; });
}

Heuristic::Result Search::evaluate(const State& s, double* bound) {
  if (heuristic_ == BuiltinOptions::Heuristic::temporal) return temporal_ff(s, bound);
  if (bound) *bound = time_estimate(s);
  std::vector<std::vector<FactId>> extra;
  for (const auto& r : s.running) extra.push_back(end_adds_[static_cast<std::size_t>(r.action)]);
  for (std::size_t i = s.tils_done; i < tils_.size(); ++i)
    if (tils_[i].positive) extra.push_back({tils_[i].fact});
  return heur_.evaluate(s.kb, extra);
}

}  // namespace parex::planner::embedded

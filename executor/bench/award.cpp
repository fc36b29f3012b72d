#include "award.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "lemon_assignment.hpp"
#include "parex/dispatch/assignment.hpp"

namespace parex::bench {

namespace {

using Clock = std::chrono::steady_clock;

// What a batch looks like to the award: agents free at different times (their work so far),
// each step a duration, a bid that adds the agent's travel to it; `bound` of the agents cannot
// do a step (a robot-bound fleet has most entries forbidden).
Eigen::MatrixXd batch(int n, double forbidden_share, std::mt19937& rng) {
  std::uniform_real_distribution<double> free_at(0.0, 20.0), duration(1.0, 10.0), travel(0.0, 5.0), u(0.0, 1.0);
  Eigen::VectorXd start(n);
  for (int j = 0; j < n; ++j) start(j) = free_at(rng);
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i) {
    const double d = duration(rng);
    for (int j = 0; j < n; ++j)
      c(i, j) = u(rng) < forbidden_share ? std::numeric_limits<double>::infinity() : start(j) + d + travel(rng);
  }
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

std::int64_t ticks(const Eigen::MatrixXd& c, const std::vector<int>& column) {
  std::int64_t t = 0;
  for (std::size_t i = 0; i < column.size(); ++i)
    if (column[i] >= 0) t += std::llround(c(static_cast<Eigen::Index>(i), column[i]) * 1e6);
  return t;
}

}  // namespace

int run_award(const AwardOptions& options) {
  std::mt19937 rng(20261222);
  fmt::print("the batch award's assignment (LAPJV, parex/dispatch/assignment.hpp) beside LEMON's network simplex;\n"
             "square batches of steps x agents, cost = the agent's start + the step's duration + travel; median of {} each\n\n",
             options.repeats);
  fmt::print("{:>6} {:>10} {:>12} {:>12} {:>8}  {}\n", "size", "forbidden", "lapjv ms", "lemon ms", "ratio", "totals");
  bool all_agree = true;
  for (const int n : options.sizes)
    for (const double share : {0.0, 0.9}) {
      std::vector<double> ours, theirs;
      bool agree = true;
      for (int r = 0; r < options.repeats; ++r) {
        const Eigen::MatrixXd c = batch(n, share, rng);
        auto t0 = Clock::now();
        const auto column = dispatch::min_cost_assignment(c);
        ours.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (options.lemon) {
          std::vector<int> other;
          t0 = Clock::now();
          const std::int64_t total = lemon_assignment(c, other);
          theirs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          const auto assigned = [](const std::vector<int>& v) { return std::count_if(v.begin(), v.end(), [](int j) { return j >= 0; }); };
          agree = agree && total == ticks(c, column) && assigned(other) == assigned(column);
        }
      }
      all_agree = all_agree && agree;
      const double a = median(ours), b = median(theirs);
      fmt::print("{:>6} {:>9.0f}% {:>12.2f} {:>12} {:>8} {}\n", n, share * 100.0, a, options.lemon ? fmt::format("{:.2f}", b) : "-",
                 options.lemon && a > 0 ? fmt::format("{:.1f}", b / a) : "-", options.lemon ? (agree ? "equal" : "DIFFER") : "-");
    }
  return all_agree ? 0 : 1;
}

}  // namespace parex::bench

// The batch award's assignment solver against a brute force (small batches) and LEMON's network
// simplex (large ones), and the cases the dispatcher relies on.
#include "parex/dispatch/assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "lemon_assignment.hpp"

namespace parex::dispatch {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::int64_t ticks(const Eigen::MatrixXd& c, const std::vector<int>& column) {
  std::int64_t t = 0;
  for (std::size_t i = 0; i < column.size(); ++i)
    if (column[i] >= 0) t += std::llround(c(static_cast<Eigen::Index>(i), column[i]) * 1e6);
  return t;
}

int assigned(const std::vector<int>& column) { return static_cast<int>(std::count_if(column.begin(), column.end(), [](int j) { return j >= 0; })); }

void expect_valid(const Eigen::MatrixXd& c, const std::vector<int>& column) {
  ASSERT_EQ(column.size(), static_cast<std::size_t>(c.rows()));
  std::set<int> used;
  for (std::size_t i = 0; i < column.size(); ++i) {
    if (column[i] < 0) continue;
    ASSERT_LT(column[i], c.cols());
    EXPECT_TRUE(std::isfinite(c(static_cast<Eigen::Index>(i), column[i]))) << "row " << i << " got a forbidden column";
    EXPECT_TRUE(used.insert(column[i]).second) << "column " << column[i] << " given twice";
  }
}

// Every way to give each row a distinct column or none: the most rows, then the least total.
std::pair<int, std::int64_t> brute_force(const Eigen::MatrixXd& c) {
  std::pair<int, std::int64_t> best{-1, 0};
  std::vector<char> used(static_cast<std::size_t>(c.cols()), 0);
  std::function<void(int, int, std::int64_t)> go = [&](int i, int count, std::int64_t total) {
    if (i == c.rows()) {
      if (count > best.first || (count == best.first && total < best.second)) best = {count, total};
      return;
    }
    go(i + 1, count, total);
    for (int j = 0; j < c.cols(); ++j)
      if (!used[static_cast<std::size_t>(j)] && std::isfinite(c(i, j))) {
        used[static_cast<std::size_t>(j)] = 1;
        go(i + 1, count + 1, total + std::llround(c(i, j) * 1e6));
        used[static_cast<std::size_t>(j)] = 0;
      }
  };
  go(0, 0, 0);
  return best;
}

Eigen::MatrixXd random_batch(int rows, int cols, double forbidden, std::mt19937& rng, double step = 0.0) {
  std::uniform_real_distribution<double> cost(0.0, 50.0), u(0.0, 1.0);
  Eigen::MatrixXd c(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      double v = cost(rng);
      if (step > 0) v = std::round(v / step) * step;  // coarse costs: many ties
      c(i, j) = u(rng) < forbidden ? kInf : v;
    }
  return c;
}

TEST(BatchAward, GivesTheStepToTheAgentThatLeavesTheOtherStepItsBestAgent) {
  // Step 0 is a little cheaper on agent 0, step 1 much cheaper there: one at a time in step
  // order, step 0 would take agent 0 and step 1 would wait 95 s more.
  Eigen::MatrixXd c(2, 2);
  c << 5, 6, 5, 100;
  const auto column = min_cost_assignment(c);
  EXPECT_EQ(column, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(assignment_cost(c, column), 11.0);
}

TEST(BatchAward, MatchesEveryAssignmentTriedOneByOneOnSmallBatches) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 400; ++trial) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    const double forbidden = (trial % 4) * 0.25;
    const auto c = random_batch(rows, cols, forbidden, rng, trial % 3 == 0 ? 10.0 : 0.0);
    const auto column = min_cost_assignment(c);
    expect_valid(c, column);
    const auto [count, total] = brute_force(c);
    EXPECT_EQ(assigned(column), count) << "trial " << trial << "\n" << c;
    EXPECT_EQ(ticks(c, column), total) << "trial " << trial << "\n" << c;
  }
}

TEST(BatchAward, AgreesWithLemonsNetworkSimplexOnLargeBatches) {
  std::mt19937 rng(11);
  for (const auto& [rows, cols] : std::vector<std::pair<int, int>>{{60, 60}, {40, 120}, {120, 40}, {200, 200}})
    for (const double forbidden : {0.0, 0.5, 0.95})
      for (const double step : {0.0, 5.0}) {
        const auto c = random_batch(rows, cols, forbidden, rng, step);
        const auto column = min_cost_assignment(c);
        expect_valid(c, column);
        std::vector<int> reference;
        const std::int64_t total = bench::lemon_assignment(c, reference);
        EXPECT_EQ(assigned(column), assigned(reference)) << rows << "x" << cols << " forbidden " << forbidden << " step " << step;
        EXPECT_EQ(ticks(c, column), total) << rows << "x" << cols << " forbidden " << forbidden << " step " << step;
      }
}

TEST(BatchAward, GivesEqualAgentsOneStepEachWhenAllCostTheSame) {
  const Eigen::MatrixXd c = Eigen::MatrixXd::Constant(300, 300, 4.0);
  const auto column = min_cost_assignment(c);
  expect_valid(c, column);
  EXPECT_EQ(assigned(column), 300);
}

TEST(BatchAward, LeavesAStepNoAgentCanDoUnassignedAndAssignsTheRest) {
  Eigen::MatrixXd c(3, 2);
  c << kInf, kInf, 1, 2, 3, 1;
  EXPECT_EQ(min_cost_assignment(c), (std::vector<int>{-1, 0, 1}));
  // More steps than agents: the cheapest pairs; a step left over waits for the next batch.
  Eigen::MatrixXd d(3, 1);
  d << 7, 3, 5;
  EXPECT_EQ(min_cost_assignment(d), (std::vector<int>{-1, 0, -1}));
  EXPECT_TRUE(min_cost_assignment(Eigen::MatrixXd(0, 4)).empty());
  EXPECT_EQ(min_cost_assignment(Eigen::MatrixXd(2, 0)), (std::vector<int>{-1, -1}));
}

TEST(BatchAward, PrefersMoreStepsAssignedToACheaperTotal) {
  // Step 0 on agent 0 is cheapest, but then step 1 (only agent 0 can do it) gets nobody.
  Eigen::MatrixXd c(2, 2);
  c << 1, 50, 2, kInf;
  EXPECT_EQ(min_cost_assignment(c), (std::vector<int>{1, 0}));
}

}  // namespace
}  // namespace parex::dispatch

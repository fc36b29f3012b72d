// The award of a batch of steps as one decision: a minimum-cost assignment of steps (rows) to
// agents (columns), Jonker and Volgenant's shortest augmenting path algorithm on a dense matrix.
// DDS-free: the dispatcher fills the matrix from the bids and the agents' known work.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace parex::dispatch {

// `cost(i, j)`: plan seconds for row i done by column j; +infinity (or NaN): j cannot do i.
// Returns, for each row, its column or -1: each column to at most one row, as many rows assigned
// as the finite entries allow, and of those assignments one of the least total cost. Costs are
// compared in integer ticks of a microsecond (coarser only when a matrix is so large and its costs so
// high that the totals would not fit in 64 bits), so the result is exact and the same on every run.
std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost);

// The total of an assignment's entries (those not -1).
double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& column);

}  // namespace parex::dispatch

// Jonker and Volgenant's LAPJV ("A shortest augmenting path algorithm for dense and sparse linear
// assignment problems", Computing 38, 1987): column reduction, reduction transfer, two rounds of
// augmenting row reduction, then a Dijkstra-like shortest augmenting path for each row still
// free. On integer ticks, so that its equality tests are exact and it cannot cycle on rounding.
#include "parex/dispatch/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace parex::dispatch {

namespace {

using Tick = std::int64_t;
constexpr Tick kUnreached = std::numeric_limits<Tick>::max() / 4;

// A square `n` x `n` problem, row-major `c`: x[i] the column of row i, y[j] the row of column j.
void lapjv(int n, const std::vector<Tick>& c, std::vector<int>& x, std::vector<int>& y) {
  auto cost = [&](int i, int j) { return c[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) + static_cast<std::size_t>(j)]; };
  const auto un = static_cast<std::size_t>(n);
  x.assign(un, -1);
  y.assign(un, -1);
  if (n == 1) {
    x[0] = y[0] = 0;
    return;
  }
  std::vector<Tick> v(un), d(un);
  std::vector<int> matches(un, 0), free_rows(un), collist(un), pred(un);
  // Column reduction: each column's price is its least cost; its row takes it if it has none.
  for (int j = n - 1; j >= 0; --j) {
    int imin = 0;
    Tick lowest = cost(0, j);
    for (int i = 1; i < n; ++i)
      if (cost(i, j) < lowest) lowest = cost(i, j), imin = i;
    v[static_cast<std::size_t>(j)] = lowest;
    if (++matches[static_cast<std::size_t>(imin)] == 1) {
      x[static_cast<std::size_t>(imin)] = j;
      y[static_cast<std::size_t>(j)] = imin;
    } else if (v[static_cast<std::size_t>(j)] < v[static_cast<std::size_t>(x[static_cast<std::size_t>(imin)])]) {
      const int j1 = x[static_cast<std::size_t>(imin)];
      x[static_cast<std::size_t>(imin)] = j;
      y[static_cast<std::size_t>(j)] = imin;
      y[static_cast<std::size_t>(j1)] = -1;
    }
  }
  // Reduction transfer: a row matched once hands its slack to its column.
  int nfree = 0;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (matches[ui] == 0) {
      free_rows[static_cast<std::size_t>(nfree++)] = i;
    } else if (matches[ui] == 1) {
      const int j1 = x[ui];
      Tick lowest = kUnreached;
      for (int j = 0; j < n; ++j)
        if (j != j1) lowest = std::min(lowest, cost(i, j) - v[static_cast<std::size_t>(j)]);
      v[static_cast<std::size_t>(j1)] -= lowest;
    }  // a row that was least in several columns keeps one of them (x), the others are free
  }
  // Augmenting row reduction, twice: a free row takes its cheapest column, lowering that
  // column's price to its second cheapest, and the row it displaces becomes free.
  for (int loop = 0; loop < 2; ++loop) {
    int k = 0;
    const int before = nfree;
    nfree = 0;
    while (k < before) {
      const int i = free_rows[static_cast<std::size_t>(k++)];
      Tick umin = cost(i, 0) - v[0], usubmin = kUnreached;
      int j1 = 0, j2 = 0;
      for (int j = 1; j < n; ++j) {
        const Tick h = cost(i, j) - v[static_cast<std::size_t>(j)];
        if (h < usubmin) {
          if (h >= umin) {
            usubmin = h;
            j2 = j;
          } else {
            usubmin = umin;
            umin = h;
            j2 = j1;
            j1 = j;
          }
        }
      }
      int i0 = y[static_cast<std::size_t>(j1)];
      if (umin < usubmin) {
        v[static_cast<std::size_t>(j1)] -= usubmin - umin;
      } else if (i0 >= 0) {
        j1 = j2;
        i0 = y[static_cast<std::size_t>(j2)];
      }
      if (i0 >= 0) x[static_cast<std::size_t>(i0)] = -1;
      x[static_cast<std::size_t>(i)] = j1;
      y[static_cast<std::size_t>(j1)] = i;
      if (i0 >= 0) {
        if (umin < usubmin)
          free_rows[static_cast<std::size_t>(--k)] = i0;  // at once, while its column is cheap
        else
          free_rows[static_cast<std::size_t>(nfree++)] = i0;
      }
    }
  }
  // Augmentation: for each free row, the shortest alternating path to a free column.
  for (int f = 0; f < nfree; ++f) {
    const int start = free_rows[static_cast<std::size_t>(f)];
    for (int j = 0; j < n; ++j) {
      d[static_cast<std::size_t>(j)] = cost(start, j) - v[static_cast<std::size_t>(j)];
      pred[static_cast<std::size_t>(j)] = start;
      collist[static_cast<std::size_t>(j)] = j;
    }
    int low = 0, up = 0, last = 0, end = -1;
    Tick lowest = 0;
    while (end < 0) {
      if (up == low) {
        // The columns at the least distance not scanned yet: collist[low, up).
        last = low - 1;
        lowest = d[static_cast<std::size_t>(collist[static_cast<std::size_t>(up++)])];
        for (int k = up; k < n; ++k) {
          const int j = collist[static_cast<std::size_t>(k)];
          const Tick h = d[static_cast<std::size_t>(j)];
          if (h <= lowest) {
            if (h < lowest) up = low, lowest = h;
            collist[static_cast<std::size_t>(k)] = collist[static_cast<std::size_t>(up)];
            collist[static_cast<std::size_t>(up++)] = j;
          }
        }
        for (int k = low; k < up; ++k)
          if (y[static_cast<std::size_t>(collist[static_cast<std::size_t>(k)])] < 0) {
            end = collist[static_cast<std::size_t>(k)];
            break;
          }
      }
      if (end >= 0) break;
      // Scan one of them: its row's other columns come closer through it.
      const int j1 = collist[static_cast<std::size_t>(low++)];
      const int i = y[static_cast<std::size_t>(j1)];
      const Tick h = cost(i, j1) - v[static_cast<std::size_t>(j1)] - lowest;
      for (int k = up; k < n; ++k) {
        const int j = collist[static_cast<std::size_t>(k)];
        const Tick v2 = cost(i, j) - v[static_cast<std::size_t>(j)] - h;
        if (v2 < d[static_cast<std::size_t>(j)]) {
          pred[static_cast<std::size_t>(j)] = i;
          if (v2 == lowest) {
            if (y[static_cast<std::size_t>(j)] < 0) {
              end = j;
              break;
            }
            collist[static_cast<std::size_t>(k)] = collist[static_cast<std::size_t>(up)];
            collist[static_cast<std::size_t>(up++)] = j;
          }
          d[static_cast<std::size_t>(j)] = v2;
        }
      }
    }
    // The scanned columns' prices rise by how much nearer they were than the path's end.
    for (int k = 0; k <= last; ++k) {
      const int j1 = collist[static_cast<std::size_t>(k)];
      v[static_cast<std::size_t>(j1)] += d[static_cast<std::size_t>(j1)] - lowest;
    }
    // The path flips: each row on it takes the column before it.
    for (;;) {
      const int i = pred[static_cast<std::size_t>(end)];
      y[static_cast<std::size_t>(end)] = i;
      const int next = x[static_cast<std::size_t>(i)];
      x[static_cast<std::size_t>(i)] = end;
      if (i == start) break;
      end = next;
    }
  }
}

}  // namespace

std::vector<int> min_cost_assignment(const Eigen::MatrixXd& cost) {
  const auto rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  std::vector<int> column(static_cast<std::size_t>(rows), -1);
  if (rows == 0 || cols == 0) return column;
  const int n = std::max(rows, cols);
  const auto un = static_cast<std::size_t>(n);
  // Ticks: a microsecond, unless n entries of the largest cost, and a forbidden one above them
  // all, would not fit in 2^52 (room left for the prices' sums).
  const double* data = cost.data();  // column-major: column j is contiguous
  double largest = 0.0;
  for (Eigen::Index k = 0; k < cost.size(); ++k)
    if (std::isfinite(data[k])) largest = std::max(largest, std::abs(data[k]));
  const double room = std::ldexp(1.0, 52) / (static_cast<double>(n) + 2.0);
  const double per_second = std::min(1e6, room / (largest + 1.0) / (static_cast<double>(n) + 1.0));
  const Tick forbidden = static_cast<Tick>(room);  // above any n finite entries together
  // The transposed problem, so that it is read in memory order: its row j is the agent j, its
  // column i the step i (the same assignment). Kept between calls: a batch of 1,000 is 8 MB,
  // and fresh pages cost more than the solve on a virtual machine.
  thread_local std::vector<Tick> c;
  c.assign(un * un, 0);  // padding: free
  for (int j = 0; j < cols; ++j) {
    const double* in = data + static_cast<std::size_t>(j) * static_cast<std::size_t>(rows);
    Tick* out = c.data() + static_cast<std::size_t>(j) * un;
    for (int i = 0; i < rows; ++i) out[i] = std::isfinite(in[i]) ? static_cast<Tick>(std::llround(in[i] * per_second)) : forbidden;
  }
  std::vector<int> agent_step, step_agent;
  lapjv(n, c, agent_step, step_agent);
  for (int i = 0; i < rows; ++i) {
    const int j = step_agent[static_cast<std::size_t>(i)];
    if (j >= 0 && j < cols && c[static_cast<std::size_t>(j) * un + static_cast<std::size_t>(i)] != forbidden) column[static_cast<std::size_t>(i)] = j;
  }
  return column;
}

double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& column) {
  double total = 0.0;
  for (std::size_t i = 0; i < column.size(); ++i)
    if (column[i] >= 0) total += cost(static_cast<Eigen::Index>(i), column[i]);
  return total;
}

}  // namespace parex::dispatch

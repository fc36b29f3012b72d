// Makespan improvement after the first plan: branch and bound on the temporal relaxation's bound,
// in passes of different orders.
#include <algorithm>

#include "search.hpp"

namespace parex::planner::embedded {

void Search::improve(std::size_t max_nodes) {
  if (options_.improve_states == 0 || options_.improve_weights.empty()) return;
  const std::size_t share = std::max<std::size_t>(1, options_.improve_states / options_.improve_weights.size());
  bool proven = false;
  for (double weight : options_.improve_weights) {
    // A pass that ran out of states proved the bound, unless it dropped a state it had seen
    // because it reached it later: then the same pass again, keeping the earlier one.
    reopen_ = false;
    earlier_dropped_ = 0;
    proven = improve_pass(max_nodes, share, weight);
    if (proven && earlier_dropped_ > 0) {
      reopen_ = true;
      proven = improve_pass(max_nodes, share, weight);
    }
    if (proven) break;  // later passes cannot beat it
  }
  reopen_ = false;
  proven_ = proven;
}

bool Search::improve_pass(std::size_t max_nodes, std::size_t states, double weight) {
  const auto until = t0_ + options_.timeout;
  const std::size_t stop = expanded_ + states;
  reset();
  improving_ = true;
  improve_weight_ = weight;
  State init = initial_state();
  const auto r0 = evaluate(init);
  add(std::move(init), -1, {}, r0, false, 0.0);
  auto last_report = Clock::now();
  while (!open_all_.empty() && nodes_.size() < max_nodes) {
    const auto now = Clock::now();
    if (now >= until || expanded_ >= stop) return false;
    if (options_.progress && now - last_report >= std::chrono::seconds(1)) {
      options_.progress(stats());
      last_report = now;
    }
    const QueueEntry e = open_all_.top();
    open_all_.pop();
    if (closed_[static_cast<std::size_t>(e.node)] || !(nodes_[static_cast<std::size_t>(e.node)].f < bound_ - 1e-6)) continue;
    closed_[static_cast<std::size_t>(e.node)] = 1;
    ++expanded_;
    expand(e.node);
  }
  return open_all_.empty();
}

}  // namespace parex::planner::embedded

// Makespan improvement after the first plan: branch and bound on the temporal relaxation's bound.
#include "search.hpp"

namespace parex::planner::embedded {

void Search::improve(std::size_t max_nodes) {
  const auto until = t0_ + options_.timeout;
  if (options_.improve_states == 0) return;
  const std::size_t stop = expanded_ + options_.improve_states;
  reset();
  improving_ = true;
  State init;
  init.kb = KnowledgeBase(task_);
  const auto r0 = evaluate(init);
  add(std::move(init), -1, {}, r0, false, 0.0);
  auto last_report = Clock::now();
  while (!open_all_.empty() && nodes_.size() < max_nodes) {
    const auto now = Clock::now();
    if (now >= until || expanded_ >= stop) return;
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
  proven_ = open_all_.empty();
}

}  // namespace parex::planner::embedded

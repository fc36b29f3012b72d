// When each agent could start a step, as this dispatcher knows it: what the agent runs, the
// reservations it holds (each from when its own predecessors end), and the step's predecessors.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

double DdsDispatcher::left_of(const Assignment& a) const {
  double left = a.call.expected_duration;
  if (a.running_since) left -= std::chrono::duration<double>(Clock::now() - *a.running_since).count() / options_.time_scale;
  return std::max(0.0, left);
}

double DdsDispatcher::enabled_in(int step, int depth) const {
  double left = 0.0;
  if (step < 0 || static_cast<std::size_t>(step) >= after_.size()) return left;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    auto it = assigned_.find(p);
    if (it == assigned_.end()) {
      // Called for bids and not awarded yet: it starts about now (one never called is done,
      // from an earlier run that this one resumes, or not started, and then not waited on here).
      if (static_cast<std::size_t>(p) < called_duration_.size()) left = std::max(left, called_duration_[static_cast<std::size_t>(p)]);
      continue;
    }
    if (it->second.finished) continue;
    // A reservation ends its duration after its own predecessors (one level further: enough
    // to tell a step held for the next layer from one that starts now).
    const double own = it->second.reserved && depth > 0 ? enabled_in(p, depth - 1) : 0.0;
    left = std::max(left, own + left_of(it->second));
  }
  return left;
}

DdsDispatcher::Slot DdsDispatcher::slot_for(const std::string& agent, bool ahead, double enabled, double duration) const {
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return {enabled, 0.0};
  int concurrency = 1;
  if (auto ag = agents_.find(agent); ag != agents_.end()) concurrency = std::max(1, ag->second.concurrency);
  if (concurrency > 1) {
    const double backlog = known_backlog(agent, ahead);
    return {std::max(enabled, backlog), backlog};
  }
  // One slot. What runs (or is queued) comes first; each reservation then takes the slot from
  // when its own predecessors end (or when the slot frees, if later), in the order they are
  // enabled. Held, a reservation leaves the slot free before that: the step fits in a gap that
  // it can start in and end before the next reservation starts, or after the last one.
  double t = 0.0;
  std::vector<std::pair<double, double>> held;  // enabled in, duration
  for (int step : it->second) {
    const Assignment& a = assigned_.at(step);
    if (a.reserved) {
      held.emplace_back(enabled_in(step), left_of(a));
    } else {
      t += left_of(a);
    }
  }
  std::sort(held.begin(), held.end());
  double start = std::max(enabled, t);
  double before = t;  // the end of the agent's work just before `start`
  for (const auto& [e, d] : held) {
    const double from = std::max(t, e);
    if (start + duration <= from + kSame) break;  // fits before this reservation
    t = from + d;
    before = t;
    start = std::max(start, t);
  }
  return {start, before};
}

bool DdsDispatcher::runs_one_before(const std::string& agent, int step) const {
  if (step < 0 || static_cast<std::size_t>(step) >= after_.size()) return false;
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return false;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    if (it->second.count(p)) return true;
  }
  return false;
}

std::pair<int, int> DdsDispatcher::load(const std::string& agent) const {
  std::pair<int, int> l{0, 0};
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return l;
  for (int step : it->second) (assigned_.at(step).reserved ? l.second : l.first)++;
  return l;
}

double DdsDispatcher::known_backlog(const std::string& agent, bool with_reserved) const {
  auto it = outstanding_.find(agent);
  if (it == outstanding_.end()) return 0.0;
  int concurrency = 1;
  if (auto ag = agents_.find(agent); ag != agents_.end()) concurrency = std::max(1, ag->second.concurrency);
  const auto [active, held] = load(agent);
  // While it has a free slot a new step starts at once.
  if (active + (with_reserved ? held : 0) < concurrency) return 0.0;
  double total = 0.0;
  for (int step : it->second) {
    const Assignment& a = assigned_.at(step);
    if (a.reserved && !with_reserved) continue;
    total += left_of(a);
  }
  return total / concurrency;
}

}  // namespace parex::dispatch

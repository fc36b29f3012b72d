// The award of closed bid windows: the lowest cost as this dispatcher sees each bidder (its
// bid, or when it would be free), ties broken, and further rounds of agents that were not asked.
#include "parex/dispatch/dds_dispatcher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dispatch_internal.hpp"
#include "parex/dispatch/assignment.hpp"

namespace parex::dispatch {

namespace {

// award() asks others for a step whose bidders were all taken at most this many times over.
constexpr int kMostRounds = 4;

}  // namespace

void DdsDispatcher::award_closed() {
  if (closed_.empty()) return;
  std::vector<BidWindow> batch;
  batch.swap(closed_);
  // One decision for the batch, in plan order: each award counts the ones before it.
  std::sort(batch.begin(), batch.end(), [](const BidWindow& a, const BidWindow& b) { return a.call.step < b.call.step; });
  if (options_.batch_award) award_together(batch);
  for (const auto& w : batch) award(w);
}

double DdsDispatcher::enabled_for(const BidWindow& w) const { return w.starts_now() ? 0.0 : enabled_in(w.call.step); }

double DdsDispatcher::offer_cost(const BidWindow& w, double enabled, const std::string& agent, const Offer& offer, Slot* slot) const {
  const Slot s = slot_for(agent, !w.starts_now(), enabled, w.call.expected_duration);
  if (slot) *slot = s;
  return std::max(offer.cost, s.start + w.call.expected_duration);
}

void DdsDispatcher::award_together(std::vector<BidWindow>& batch) {
  // Rounds: each gives every agent at most one step of the batch, as a minimum-cost assignment
  // over (step, bidder), the cost as award() counts it (the agent's start as this dispatcher
  // knows it, plus the duration). A round is used only when its total is lower than that of
  // giving the steps one at a time in plan order, each to its cheapest bidder not taken yet (of
  // equal totals, award() decides, with its ties); and a step keeps its agent only if no agent
  // taken in the round would, after its own step there, still be sooner for it. What a round
  // leaves goes to the next, counted after the awards before it; the rest to award().
  for (;;) {
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (!batch[i].bids.empty()) rows.push_back(i);
    if (rows.size() < 2) return;
    std::vector<std::string> agents;
    std::map<std::string, int> column;
    for (std::size_t i : rows)
      for (const auto& [id, offer] : batch[i].bids)
        if (column.emplace(id, 0).second) agents.push_back(id);
    std::sort(agents.begin(), agents.end(), natural_less);
    for (std::size_t j = 0; j < agents.size(); ++j) column[agents[j]] = static_cast<int>(j);
    Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(agents.size()),
                                                     std::numeric_limits<double>::infinity());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const double enabled = enabled_for(batch[rows[r]]);  // once: it moves with the clock
      for (const auto& [id, offer] : batch[rows[r]].bids)
        cost(static_cast<Eigen::Index>(r), column[id]) = offer_cost(batch[rows[r]], enabled, id, offer);
    }
    // One at a time in plan order, each to its cheapest bidder not taken (ties: natural id).
    std::vector<char> taken(agents.size(), 0);
    double in_order = 0.0;
    for (Eigen::Index r = 0; r < cost.rows(); ++r) {
      int best = -1;
      for (Eigen::Index j = 0; j < cost.cols(); ++j)
        if (!taken[static_cast<std::size_t>(j)] && std::isfinite(cost(r, j)) && (best < 0 || cost(r, j) < cost(r, best) - kSame))
          best = static_cast<int>(j);
      if (best < 0) continue;
      taken[static_cast<std::size_t>(best)] = 1;
      in_order += cost(r, best);
    }
    const auto chosen = min_cost_assignment(cost);
    const auto placed = std::count_if(chosen.begin(), chosen.end(), [](int j) { return j >= 0; });
    const auto placed_in_order = std::count(taken.begin(), taken.end(), 1);
    const double together = assignment_cost(cost, chosen);
    if (placed == placed_in_order && !(together < in_order - kSame * static_cast<double>(rows.size()))) return;
    // A step whose agent in this round is a worse choice than waiting for another agent's step
    // there to end waits for the next round.
    std::vector<int> row_of(agents.size(), -1);
    for (std::size_t r = 0; r < chosen.size(); ++r)
      if (chosen[r] >= 0) row_of[static_cast<std::size_t>(chosen[r])] = static_cast<int>(r);
    std::vector<std::size_t> awarded;
    for (std::size_t r = 0; r < chosen.size(); ++r) {
      if (chosen[r] < 0) continue;
      const double mine = cost(static_cast<Eigen::Index>(r), chosen[r]);
      bool wait = false;
      for (std::size_t j = 0; j < agents.size() && !wait; ++j) {
        const int other = row_of[j];
        if (other < 0 || other == static_cast<int>(r) || !std::isfinite(cost(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j))))
          continue;
        wait = cost(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j)) + batch[rows[static_cast<std::size_t>(other)]].call.expected_duration <
               mine - kSame;
      }
      if (!wait) awarded.push_back(r);
    }
    if (awarded.empty()) return;
    for (std::size_t r : awarded) award(batch[rows[r]], &agents[static_cast<std::size_t>(chosen[r])]);
    std::vector<char> gone(batch.size(), 0);
    for (std::size_t r : awarded) gone[rows[r]] = 1;
    std::vector<BidWindow> left;
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (!gone[i]) left.push_back(std::move(batch[i]));
    batch.swap(left);
  }
}

void DdsDispatcher::award(const BidWindow& w, const std::string* agent) {
  if (w.bids.empty() && !w.starts_now()) return;  // nobody yet: start() auctions it then
  if (w.bids.empty()) {
    if (w.attempt < options_.bid_retries) {
      call_for_bids(w.call, w.attempt + 1);
      return;
    }
    std::string seen;
    for (const auto& [id, a] : agents_) {
      std::string caps;
      for (const auto& c : a.capabilities) caps += (caps.empty() ? "" : ", ") + bus::to_string(c);
      seen += (seen.empty() ? "" : "; ") + id + (a.alive ? "" : " (lost)") + " can [" + caps + "]";
    }
    std::string late;
    if (auto l = late_bidders_.find(w.call.step); l != late_bidders_.end()) {
      for (const auto& id : l->second) late += (late.empty() ? "" : ", ") + id;
      late = "; bids from " + late + " came after their windows had closed (a longer --bid-timeout would have waited for them)";
    }
    write_status(w.call.step, bus::ActionState::failed, w.call_id, "", "no bids");
    emit({bt::StepEvent::Kind::failed, w.call.step, now(), "", 0,
          "no agent bid for " + describe(w.call) + " after " + std::to_string(w.attempt + 1) + " calls for bids" + late +
              "; agents seen: " + (seen.empty() ? "none" : seen)});
    return;
  }
  late_bidders_.erase(w.call.step);
  // The lowest cost wins: the bid, or when it is later, when the agent is free (what this
  // dispatcher gave it that its bid may not know of) and — won ahead — when the step's
  // predecessors end, plus the step's duration. Being free before the step can start is worth
  // no more than being free then; ties go to an agent that runs a step this one waits for, then
  // to the one free latest (it leaves those free sooner to other steps), then the least loaded,
  // then the first in natural id order.
  const std::string* best = nullptr;
  double best_cost = 0.0;
  double best_start = 0.0;
  double best_free = 0.0;
  bool best_before = false;
  std::pair<int, int> best_load{0, 0};
  const bool ahead = !w.starts_now();
  const double enabled = enabled_for(w);  // once: it moves with the clock, and the bids compare at one time
  for (const auto& [id, offer] : w.bids) {
    if (agent && id != *agent) continue;  // the batch's assignment chose
    Slot slot;
    const double cost = offer_cost(w, enabled, id, offer, &slot);
    const double free = slot.before;
    const bool before = runs_one_before(id, w.call.step);
    const auto l = load(id);
    const bool tie = best && cost <= best_cost + kSame && cost >= best_cost - kSame;
    const bool same_free = free <= best_free + kSame && free >= best_free - kSame;
    const bool better = !best || cost < best_cost - kSame ||
                        (tie && (before > best_before ||
                                 (before == best_before &&
                                  ((!same_free && free > best_free) ||
                                   (same_free && (l < best_load || (l == best_load && natural_less(id, *best))))))));
    if (better) {
      best = &id;
      best_cost = cost;
      best_start = slot.start;
      best_free = free;
      best_before = before;
      best_load = l;
    }
  }
  // The few asked (max_bidders) were all taken meanwhile, by the awards of calls that closed
  // before this one: the best would start only after work it already has, while capable agents
  // that were not asked would start it sooner, by more than the rounds of bidding this costs. A
  // few of those are asked, in a new window. (The rounds end once no agent not asked would be
  // sooner, and after kMostRounds.)
  if (w.chosen && best_start > enabled + kSame && w.round < kMostRounds) {
    if (const auto sooner = sooner_and_not_asked(w, ahead, enabled, best_start); !sooner.empty()) {
      // The bids of this window count in the next too (taken again by then, or not): the step
      // goes to the best of all those asked, and a round never asks an agent twice.
      const std::string next = call_for_bids(w.call, w.attempt, ahead, sooner, w.round + 1);
      if (auto n = windows_.find(next); n != windows_.end()) n->second.bids.insert(w.bids.begin(), w.bids.end());
      return;
    }
  }
  Assignment a;
  a.call = w.call;
  a.call_id = w.call_id;
  a.agent = *best;
  a.cost = best_cost;
  a.assigned_at = Clock::now();
  a.ack_deadline = a.assigned_at + options_.bid_timeout;
  a.reserved = ahead;
  a.next_refresh = a.assigned_at + options_.hold_refresh;
  a.direct = route_for(w.call.step, a.agent);
  write_status(w.call.step, bus::ActionState::assigned, w.call_id, a.agent, bus::kAwarded);
  send(w.call.step, a, a.reserved ? bus::CallKind::reserve : bus::CallKind::assign);
  if (on_note) on_note({"assign", w.call.step, a.agent, a.cost, now()});
  record(std::move(a));
}

}  // namespace parex::dispatch

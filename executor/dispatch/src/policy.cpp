// The dispatch policy (policy.hpp): whom to ask, what each bidder costs, what is awarded, and
// when each agent could start a step, from the work this executor gave it.
#include "parex/dispatch/policy.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "dispatch_internal.hpp"
#include "parex/bus/messages.hpp"
#include "parex/dispatch/assignment.hpp"

namespace parex::dispatch {

namespace {

constexpr std::size_t kFewestBidders = 2;  // asked on a step many can do, however busy the fleet
// decide() asks others for a step whose bidders were all taken at most this many times over.
constexpr int kMostRounds = 4;

}  // namespace

std::vector<std::vector<int>> ends_before_starts(const graph::PlanGraph& g) {
  std::vector<std::vector<int>> after(static_cast<std::size_t>(g.step_count()));
  for (const auto& e : g.edges()) {
    if (graph::at_of(e.from) == graph::At::end && graph::at_of(e.to) == graph::At::start && graph::step_of(e.from) != graph::step_of(e.to)) {
      after[static_cast<std::size_t>(graph::step_of(e.to))].push_back(graph::step_of(e.from));
    }
  }
  return after;
}

Policy::Policy(const std::map<std::string, AgentView>& agents, const DispatchOptions& options, std::function<double()> now, Ready ready)
    : agents_(agents), options_(options), now_(std::move(now)), ready_(std::move(ready)) {}

void Policy::begin(int steps, std::vector<std::vector<int>> after) {
  after_ = std::move(after);
  called_duration_.assign(static_cast<std::size_t>(std::max(0, steps)), -1.0);
}

void Policy::reset() {
  after_.clear();
  called_duration_.clear();
  work_.clear();
  loads_.clear();
  bid_round_ = 0.0;  // plan seconds: the time scale may differ
}

// --- whom to ask ---

std::vector<std::string> Policy::capable(const bt::StepCall& call) const {
  std::vector<std::string> out;
  for (const auto& [id, a] : agents_) {
    if (!a.alive || a.state == bus::AgentState::offline) continue;
    for (const auto& c : a.capabilities) {
      if (bus::matches(c, call.action, call.args)) {
        out.push_back(id);
        break;
      }
    }
  }
  return out;
}

std::vector<std::string> Policy::choose_bidders(const bt::StepCall& call, std::vector<std::string> capable, bool ahead, bool again) const {
  const auto k = static_cast<std::size_t>(std::max(0, options_.max_bidders));
  const auto all_up_to = std::max(k, static_cast<std::size_t>(std::max(0, options_.ask_all_up_to)));
  if (k == 0 || (!again && capable.size() <= all_up_to)) return capable;
  std::vector<std::string> ready;
  for (const auto& id : capable) {
    if (ready_(id)) ready.push_back(id);
  }
  if (!again && ready.size() < k) return capable;  // the others' channels are not in step yet: ask the fleet
  // An agent fits when it would be free by the time the step can start: now, or (ahead) when
  // its predecessors are expected to end.
  const double enabled = ahead ? enabled_in(call.step) : 0.0;
  struct Rank {
    const std::string* id;
    bool before;  // it fits and runs one of the step's predecessors
    bool fits;
    int asked;    // open calls it is asked in (of those that ask a few)
    double free;  // fits: when its work before the step ends; does not: when the step could start,
                  // one duration later for each open call it is asked in (each may take it first)
  };
  std::vector<Rank> rank;
  rank.reserve(ready.size());
  std::size_t fresh = 0;  // agents that fit and are asked in no other open call
  for (const auto& id : ready) {
    const Load* l = load_of(id);
    const Slot slot = slot_in(l, ahead, enabled, call.expected_duration);
    const bool fits = slot.start <= enabled + kSame;
    const int asked = l ? l->asked : 0;
    const double free = fits ? slot.before : slot.start + asked * call.expected_duration;
    rank.push_back({&id, fits && runs_one_before(l, call.step), fits, asked, free});
    fresh += fits && asked == 0;
  }
  // As many as fit and are free of other calls, between two and max_bidders: when a burst of
  // calls opens at once (a layer of a hundred interchangeable steps), each asks a few agents of
  // its own, not eight that every other call asks too. An award whose bidders were all taken
  // asks others (decide()).
  const std::size_t n = std::min({rank.size(), k, std::max<std::size_t>(fresh, kFewestBidders)});
  std::partial_sort(rank.begin(), rank.begin() + static_cast<std::ptrdiff_t>(n), rank.end(), [](const Rank& ra, const Rank& rb) {
    if (ra.before != rb.before) return ra.before;
    if (ra.fits != rb.fits) return ra.fits;
    // Of those that fit, the one asked in fewer open calls, then the one free latest (it leaves
    // the ones free sooner to other steps); of the others, the one that could start first,
    // counting a duration for each open call it is asked in.
    // (Times compared exactly: a tolerance here would not be a strict weak order.)
    if (ra.fits && ra.asked != rb.asked) return ra.asked < rb.asked;
    if (ra.free != rb.free) return ra.fits ? ra.free > rb.free : ra.free < rb.free;
    if (ra.asked != rb.asked) return ra.asked < rb.asked;
    return natural_less(*ra.id, *rb.id);
  });
  std::vector<std::string> chosen;
  chosen.reserve(n);
  for (std::size_t i = 0; i < n; ++i) chosen.push_back(*rank[i].id);
  return chosen;
}

void Policy::count_asked(const Auction& a) {
  for (const auto& id : a.asked) ++loads_[id].asked;
}

void Policy::uncount_asked(const Auction& a) {
  for (const auto& id : a.asked) {
    if (auto n = loads_.find(id); n != loads_.end()) {
      n->second.asked = std::max(0, n->second.asked - 1);
      drop_if_idle(n);
    }
  }
}

void Policy::called(const bt::StepCall& call) {
  if (call.step >= 0 && static_cast<std::size_t>(call.step) < called_duration_.size()) {
    called_duration_[static_cast<std::size_t>(call.step)] = call.expected_duration;
  }
}

bool Policy::was_called(int step) const {
  return step >= 0 && static_cast<std::size_t>(step) < called_duration_.size() && called_duration_[static_cast<std::size_t>(step)] >= 0.0;
}

void Policy::heard_after(double plan_seconds) {
  bid_round_ = bid_round_ == 0.0 ? plan_seconds : bid_round_ + (plan_seconds - bid_round_) / 8.0;
}

std::vector<std::string> Policy::sooner_and_not_asked(const Auction& a, bool ahead, double enabled, double start) const {
  const double by = std::max(kSame, 2.0 * bid_round_);
  std::vector<std::string> out;
  for (const auto& id : capable(a.call)) {
    if (a.expected.count(id) || a.bids.count(id)) continue;
    if (ready_(id) && slot_for(id, ahead, enabled, a.call.expected_duration).start < start - by) out.push_back(id);
  }
  return out;
}

// --- what to award ---

double Policy::offer_cost(const Auction& a, double enabled, const Load* load, const Offer& offer, Slot* slot) const {
  const Slot s = slot_in(load, !a.starts_now(), enabled, a.call.expected_duration);
  if (slot) *slot = s;
  return std::max(offer.cost, s.start + a.call.expected_duration);
}

Decision Policy::decide(const Auction& w, const std::string* agent) const {
  if (w.bids.empty()) return {w.starts_now() ? Decision::Kind::nobody : Decision::Kind::wait, "", 0.0, {}};
  const std::string* best = nullptr;
  double best_cost = 0.0;
  double best_start = 0.0;
  double best_free = 0.0;
  bool best_before = false;
  std::pair<int, int> best_load{0, 0};
  const bool ahead = !w.starts_now();
  const double enabled = enabled_for(w);  // once: it moves with the clock, and the bids compare at one time
  for (const auto& [id, offer] : w.bids) {
    if (agent && id != *agent) continue;
    const Load* load = load_of(id);
    Slot slot;
    const double cost = offer_cost(w, enabled, load, offer, &slot);
    const double free = slot.before;
    const bool before = runs_one_before(load, w.call.step);
    const auto l = count(load);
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
  if (!best) return {w.starts_now() ? Decision::Kind::nobody : Decision::Kind::wait, "", 0.0, {}};
  // The few asked (max_bidders) were all taken meanwhile, by the awards of auctions that closed
  // before this one: the best would start only after work it already has, while capable agents
  // that were not asked would start it sooner, by more than the rounds of bidding this costs. A
  // few of those are asked. (The rounds end once no agent not asked would be sooner, and after
  // kMostRounds.)
  if (w.chosen && best_start > enabled + kSame && w.round < kMostRounds) {
    if (auto sooner = sooner_and_not_asked(w, ahead, enabled, best_start); !sooner.empty()) {
      return {Decision::Kind::ask_others, "", 0.0, std::move(sooner)};
    }
  }
  return {Decision::Kind::award, *best, best_cost, {}};
}

std::vector<std::pair<std::size_t, std::string>> Policy::batch_round(const std::vector<const Auction*>& batch) const {
  std::vector<std::pair<std::size_t, std::string>> out;
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < batch.size(); ++i)
    if (!batch[i]->bids.empty()) rows.push_back(i);
  if (rows.size() < 2) return out;
  std::vector<std::string> agents;
  std::map<std::string, int> column;
  for (std::size_t i : rows)
    for (const auto& [id, offer] : batch[i]->bids)
      if (column.emplace(id, 0).second) agents.push_back(id);
  std::sort(agents.begin(), agents.end(), natural_less);
  for (std::size_t j = 0; j < agents.size(); ++j) column[agents[j]] = static_cast<int>(j);
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(agents.size()),
                                                   std::numeric_limits<double>::infinity());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Auction& a = *batch[rows[r]];
    const double enabled = enabled_for(a);  // once: it moves with the clock
    for (const auto& [id, offer] : a.bids) cost(static_cast<Eigen::Index>(r), column[id]) = offer_cost(a, enabled, load_of(id), offer);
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
  // Of equal totals, decide() awards, with its ties.
  if (placed == placed_in_order && !(together < in_order - kSame * static_cast<double>(rows.size()))) return out;
  // A step whose agent in this round is a worse choice than waiting for another agent's step
  // there to end waits for the next round.
  std::vector<int> row_of(agents.size(), -1);
  for (std::size_t r = 0; r < chosen.size(); ++r)
    if (chosen[r] >= 0) row_of[static_cast<std::size_t>(chosen[r])] = static_cast<int>(r);
  for (std::size_t r = 0; r < chosen.size(); ++r) {
    if (chosen[r] < 0) continue;
    const auto ri = static_cast<Eigen::Index>(r);
    const double mine = cost(ri, chosen[r]);
    bool wait = false;
    for (std::size_t j = 0; j < agents.size() && !wait; ++j) {
      const int other = row_of[j];
      const auto cj = static_cast<Eigen::Index>(j);
      if (other < 0 || other == static_cast<int>(r) || !std::isfinite(cost(ri, cj))) continue;
      wait = cost(ri, cj) + batch[rows[static_cast<std::size_t>(other)]]->call.expected_duration < mine - kSame;
    }
    if (!wait) out.emplace_back(rows[r], agents[static_cast<std::size_t>(chosen[r])]);
  }
  return out;
}

// --- the work each agent has ---

void Policy::assigned(const bt::StepCall& call, const std::string& agent, bool reserved) {
  if (auto old = work_.find(call.step); old != work_.end() && !old->second.finished) finished(call.step);
  Work w;
  w.call = call;
  w.agent = agent;
  w.reserved = reserved;
  work_[call.step] = std::move(w);
  Load& l = loads_[agent];
  l.steps.insert(call.step);
  auto ag = agents_.find(agent);
  l.slots = ag == agents_.end() ? 1 : std::max(1, ag->second.concurrency);
}

void Policy::released(int step) {
  if (auto it = work_.find(step); it != work_.end()) it->second.reserved = false;
}

void Policy::running(int step) {
  if (auto it = work_.find(step); it != work_.end() && !it->second.running) {
    it->second.running = true;
    it->second.since = now_();
  }
}

void Policy::finished(int step) {
  auto it = work_.find(step);
  if (it == work_.end() || it->second.finished) return;
  it->second.finished = true;
  if (auto o = loads_.find(it->second.agent); o != loads_.end()) {
    o->second.steps.erase(step);
    drop_if_idle(o);
  }
}

void Policy::forget(int step) {
  finished(step);
  work_.erase(step);
}

const std::set<int>* Policy::work_of(const std::string& agent) const {
  const Load* l = load_of(agent);
  return l && !l->steps.empty() ? &l->steps : nullptr;
}

const Policy::Load* Policy::load_of(const std::string& agent) const {
  auto it = loads_.find(agent);
  return it == loads_.end() ? nullptr : &it->second;
}

void Policy::drop_if_idle(std::unordered_map<std::string, Load>::iterator it) {
  if (it->second.steps.empty() && it->second.asked == 0) loads_.erase(it);
}

double Policy::left_of(const Work& w) const {
  double left = w.call.expected_duration;
  if (w.running) left -= now_() - w.since;
  return std::max(0.0, left);
}

double Policy::enabled_in(int step, int depth) const {
  double left = 0.0;
  if (step < 0 || static_cast<std::size_t>(step) >= after_.size()) return left;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    auto it = work_.find(p);
    if (it == work_.end()) {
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

Policy::Slot Policy::slot_for(const std::string& agent, bool ahead, double enabled, double duration) const {
  return slot_in(load_of(agent), ahead, enabled, duration);
}

Policy::Slot Policy::slot_in(const Load* load, bool ahead, double enabled, double duration) const {
  if (!load || load->steps.empty()) return {enabled, 0.0};
  if (load->slots > 1) {
    const double backlog = known_backlog(*load, ahead);
    return {std::max(enabled, backlog), backlog};
  }
  // One slot. What runs (or is queued) comes first; each reservation then takes the slot from
  // when its own predecessors end (or when the slot frees, if later), in the order they are
  // enabled. Held, a reservation leaves the slot free before that: the step fits in a gap that
  // it can start in and end before the next reservation starts, or after the last one.
  double t = 0.0;
  std::vector<std::pair<double, double>> held;  // enabled in, duration
  for (int step : load->steps) {
    const Work& w = work_.at(step);
    if (w.reserved) {
      held.emplace_back(enabled_in(step), left_of(w));
    } else {
      t += left_of(w);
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

bool Policy::runs_one_before(const Load* load, int step) const {
  if (!load || step < 0 || static_cast<std::size_t>(step) >= after_.size()) return false;
  for (int p : after_[static_cast<std::size_t>(step)]) {
    if (load->steps.count(p)) return true;
  }
  return false;
}

std::pair<int, int> Policy::count(const Load* load) const {
  std::pair<int, int> l{0, 0};
  if (!load) return l;
  for (int step : load->steps) (work_.at(step).reserved ? l.second : l.first)++;
  return l;
}

double Policy::known_backlog(const Load& load, bool with_reserved) const {
  const auto [active, held] = count(&load);
  // While it has a free slot a new step starts at once.
  if (active + (with_reserved ? held : 0) < load.slots) return 0.0;
  double total = 0.0;
  for (int step : load.steps) {
    const Work& w = work_.at(step);
    if (w.reserved && !with_reserved) continue;
    total += left_of(w);
  }
  return total / load.slots;
}

}  // namespace parex::dispatch

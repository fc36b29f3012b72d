// Plan-space improvement: steps left out, and runs of one object's steps given to another.
#include "polish.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "grounding.hpp"
#include "schedule.hpp"

namespace parex::planner::embedded {
namespace {

class Polisher {
 public:
  Polisher(pddl::Task& task, const std::vector<GroundAction>& actions, double eps) : task_(task), actions_(actions), eps_(eps) {
    for (std::size_t a = 0; a < actions_.size(); ++a) {
      const GroundAction& g = actions_[a];
      by_args_[{g.schema, g.args}] = static_cast<int>(a);
      std::vector<FactId> adds;
      effect_adds(g.start_effects, adds);
      effect_adds(g.end_effects, adds);
      std::sort(adds.begin(), adds.end());
      adds.erase(std::unique(adds.begin(), adds.end()), adds.end());
      for (FactId f : adds) achievers_[f].push_back(static_cast<int>(a));
      same_effects_[{g.schema, adds}].push_back(static_cast<int>(a));
      adds_.push_back(std::move(adds));
      std::vector<FactId> req;
      required_facts(g.at_start, req);
      start_req_.push_back(std::move(req));
    }
  }

  // The sequence replayed one step after another from the initial state, each step that does
  // not fit repaired (a variant with the same effects, or one step before it); nullopt when a
  // step cannot be repaired.
  std::optional<std::vector<int>> repair(const std::vector<int>& sequence) const {
    KnowledgeBase kb(task_);
    std::vector<int> out;
    out.reserve(sequence.size() + 4);
    for (int a : sequence) {
      if (apply(a, kb)) {
        out.push_back(a);
        continue;
      }
      if (const int v = variant(a, kb); v >= 0) {
        apply(v, kb);
        out.push_back(v);
        continue;
      }
      // One step before it that makes its START's missing facts hold.
      bool fixed = false;
      for (FactId f : start_req_[static_cast<std::size_t>(a)]) {
        if (kb.fact_bits()[static_cast<std::size_t>(f)]) continue;
        auto it = achievers_.find(f);
        if (it == achievers_.end()) break;
        for (int c : it->second) {
          KnowledgeBase trial = kb;
          if (!apply(c, trial)) continue;
          int then = apply(a, trial) ? a : -1;
          if (then < 0 && (then = variant(a, trial)) >= 0) apply(then, trial);
          if (then < 0) continue;
          out.push_back(c);
          out.push_back(then);
          kb = std::move(trial);
          fixed = true;
          break;
        }
        break;  // the first missing fact decides
      }
      if (!fixed) return std::nullopt;
    }
    if (!kb.holds(task_.goal())) return std::nullopt;
    return out;
  }

  // Checked, then scheduled on its planning graph and checked again: the makespan (infinity
  // when it does not check).
  double evaluate(const std::vector<int>& sequence, std::vector<Search::Step>* scheduled) {
    std::vector<Search::Step> steps;
    KnowledgeBase kb(task_);
    double t = 0.0;
    for (int a : sequence) {
      const double d = action_duration(actions_[static_cast<std::size_t>(a)], kb, eps_);
      if (std::isnan(d)) return kInf;
      steps.push_back({a, t, d});
      apply(a, kb);
      t += d + eps_;
    }
    const Checked first = check_text(task_, plan_text(task_, actions_, steps));
    if (!first.valid) return kInf;
    auto early = reschedule_checked(task_, actions_, first, steps, eps_);
    if (!early) return kInf;
    if (scheduled) *scheduled = std::move(early->steps);
    return early->makespan;
  }

  // A different ground action of the same schema with the same additions to the state (a move
  // to the same place from elsewhere) that fits now; -1 when there is none.
  int variant(int a, const KnowledgeBase& kb) const {
    const GroundAction& g = actions_[static_cast<std::size_t>(a)];
    auto it = same_effects_.find({g.schema, adds_[static_cast<std::size_t>(a)]});
    if (it == same_effects_.end()) return -1;
    for (int v : it->second) {
      if (v == a) continue;
      KnowledgeBase trial = kb;
      if (apply(v, trial)) return v;
    }
    return -1;
  }

  // `a` with object `from` replaced by `to` in its arguments; -1 when no such ground action is
  // reachable.
  int substituted(int a, pddl::ObjectId from, pddl::ObjectId to) const {
    const GroundAction& g = actions_[static_cast<std::size_t>(a)];
    std::vector<pddl::ObjectId> args = g.args;
    for (auto& o : args) {
      if (o == from) o = to;
    }
    auto it = by_args_.find({g.schema, args});
    return it == by_args_.end() ? -1 : it->second;
  }

  static constexpr double kInf = std::numeric_limits<double>::infinity();

 private:
  // The whole step (START, then END) on `kb` when it fits: its conditions hold at its start,
  // over its run and at its end, replayed alone.
  bool apply(int a, KnowledgeBase& kb) const {
    const GroundAction& g = actions_[static_cast<std::size_t>(a)];
    const double d = action_duration(g, kb, eps_);
    if (std::isnan(d) || !kb.holds(g.at_start, d)) return false;
    KnowledgeBase next = kb;
    next.apply(g.start_effects, d);
    if (!g.duration.empty() && !next.holds(g.over_all, d)) return false;
    if (!next.holds(g.at_end, d)) return false;
    next.apply(g.end_effects, d);
    kb = std::move(next);
    return true;
  }

  pddl::Task& task_;
  const std::vector<GroundAction>& actions_;
  double eps_;
  std::map<std::pair<const pddl::Action*, std::vector<pddl::ObjectId>>, int> by_args_;
  std::map<std::pair<const pddl::Action*, std::vector<FactId>>, std::vector<int>> same_effects_;
  std::map<FactId, std::vector<int>> achievers_;
  std::vector<std::vector<FactId>> adds_, start_req_;
};

}  // namespace

PolishOutcome polish(pddl::Task& task, const std::vector<GroundAction>& actions, const std::vector<Search::Step>& plan, double eps,
                     std::size_t max_evaluations, Clock::time_point until) {
  PolishOutcome out;
  out.steps = plan;
  std::stable_sort(out.steps.begin(), out.steps.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
  if (!task.timed_facts().empty() || plan.empty() || max_evaluations == 0) return out;
  Polisher p(task, actions, eps);
  std::vector<int> best;
  for (const auto& s : out.steps) best.push_back(s.action);
  std::vector<Search::Step> scheduled;
  double best_makespan = p.evaluate(best, &scheduled);
  if (!std::isfinite(best_makespan)) return out;  // not valid one step after another (required concurrency): left as found
  double given = 0.0;
  for (const auto& s : out.steps) given = std::max(given, s.start + s.duration);
  if (best_makespan < given - 1e-9) {
    out.steps = scheduled;
  } else {
    best_makespan = given;
  }
  out.makespan = best_makespan;

  // Objects by type, for the runs given to another object.
  std::map<std::string, std::vector<pddl::ObjectId>> by_type;
  for (pddl::ObjectId o = 0; o < task.object_count(); ++o) by_type[task.object_type(o)].push_back(o);

  std::size_t tried = 0;  // neighbours tried (repaired, and checked when the repair worked)
  auto out_of_budget = [&] { return tried >= max_evaluations || Clock::now() >= until; };
  // Keeps `candidate` when it is shorter, or as long with fewer steps.
  auto try_keep = [&](const std::vector<int>& candidate) {
    ++tried;
    auto repaired = p.repair(candidate);
    if (!repaired) return false;
    std::vector<Search::Step> s;
    const double m = p.evaluate(*repaired, &s);
    const bool better = m < best_makespan - 1e-6 || (m < best_makespan + 1e-9 && repaired->size() < best.size());
    if (!better) return false;
    best = std::move(*repaired);
    best_makespan = m;
    out.steps = std::move(s);
    out.makespan = m;
    ++out.improvements;
    return true;
  };

  for (bool improved = true; improved && !out_of_budget();) {
    improved = false;
    // A step left out.
    for (std::size_t i = 0; i < best.size() && !improved && !out_of_budget(); ++i) {
      std::vector<int> c = best;
      c.erase(c.begin() + static_cast<std::ptrdiff_t>(i));
      improved = try_keep(c);
    }
    // A run of one object's consecutive steps given to another object of its type.
    std::vector<pddl::ObjectId> used;
    for (int a : best)
      for (auto o : actions[static_cast<std::size_t>(a)].args) used.push_back(o);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    for (std::size_t ui = 0; ui < used.size() && !improved && !out_of_budget(); ++ui) {
      const pddl::ObjectId from = used[ui];
      const auto& peers = by_type[task.object_type(from)];
      if (peers.size() < 2) continue;
      std::vector<std::size_t> chain;  // positions of its steps
      for (std::size_t i = 0; i < best.size(); ++i) {
        const auto& args = actions[static_cast<std::size_t>(best[i])].args;
        if (std::find(args.begin(), args.end(), from) != args.end()) chain.push_back(i);
      }
      for (pddl::ObjectId to : peers) {
        if (to == from || improved || out_of_budget()) continue;
        for (std::size_t first = 0; first < chain.size() && !improved && !out_of_budget(); ++first) {
          for (std::size_t last = first; last < chain.size() && !improved && !out_of_budget(); ++last) {
            std::vector<int> c = best;
            bool ok = true;
            for (std::size_t k = first; k <= last && ok; ++k) {
              const int s = p.substituted(c[chain[k]], from, to);
              ok = s >= 0;
              if (ok) c[chain[k]] = s;
            }
            if (ok) improved = try_keep(c);
          }
        }
      }
    }
    // A step moved elsewhere in the order (the threats between steps follow the order: which
    // order the kitchen takes first), repaired where it then does not fit.
    for (std::size_t i = 0; i < best.size() && !improved && !out_of_budget(); ++i) {
      for (std::size_t j = 0; j < best.size() && !improved && !out_of_budget(); ++j) {
        if (j == i || j + 1 == i) continue;  // (j + 1 == i: the same order as moving it to i)
        std::vector<int> c = best;
        const int moved = c[i];
        c.erase(c.begin() + static_cast<std::ptrdiff_t>(i));
        c.insert(c.begin() + static_cast<std::ptrdiff_t>(j < i ? j + 1 : j), moved);
        improved = try_keep(c);
      }
    }
  }
  out.evaluations = tried;
  return out;
}

}  // namespace parex::planner::embedded

// The embedded temporal planner: grounding (embedded/grounding), the search for a first plan and
// its makespan improvement (embedded/search, temporal_relaxation, improve), then every plan found
// checked and rescheduled on its planning graph (embedded/schedule). See builtin.hpp.
#include "parex/planner/builtin.hpp"

#include <algorithm>
#include <stdexcept>

#include "embedded/grounding.hpp"
#include "embedded/polish.hpp"
#include "embedded/schedule.hpp"
#include "embedded/search.hpp"

namespace parex::planner {

using embedded::check_text;
using embedded::Checked;
using embedded::ground_all;
using embedded::GroundAction;
using embedded::plan_text;
using embedded::polish;
using embedded::reachable_actions;
using embedded::reschedule_checked;
using embedded::Search;

BuiltinOutcome solve_builtin(pddl::Task& task, const BuiltinOptions& options) {
  BuiltinOutcome out;
  std::vector<GroundAction> ground;
  try {
    ground = ground_all(task, 2'000'000);
  } catch (const pddl::ParseError& e) {  // a construct grounding refuses, with its location
    out.kind = BuiltinOutcome::Kind::unsupported;
    out.message = e.formatted();
    return out;
  } catch (const std::length_error& e) {
    out.kind = BuiltinOutcome::Kind::out_of_memory;
    out.message = std::string("grounding stopped at ") + e.what();
    return out;
  }
  // The actions under way are taken as they are: found among the ground actions (added when
  // pruning dropped them), never left out.
  std::vector<GroundAction> under_way;
  for (const auto& u : options.under_way) {
    const auto it = std::find_if(ground.begin(), ground.end(), [&](const GroundAction& g) { return task.describe_action(*g.schema, g.args) == u.action; });
    if (it == ground.end()) {
      out.kind = BuiltinOutcome::Kind::unsupported;
      out.message = "the action under way " + u.action + " is not an action of this problem";
      return out;
    }
    under_way.push_back(*it);
  }
  if (!options.avoid.empty() || options.can_run) {
    std::vector<GroundAction> kept;
    std::vector<std::string> names;
    for (auto& g : ground) {
      if (std::find(options.avoid.begin(), options.avoid.end(), task.describe_action(*g.schema, g.args)) != options.avoid.end()) continue;
      if (options.can_run) {
        names.clear();
        for (auto o : g.args) names.push_back(task.object_name(o));
        if (!options.can_run(g.schema->name, names)) continue;
      }
      kept.push_back(std::move(g));
    }
    ground = std::move(kept);
  }
  std::vector<GroundAction> actions = reachable_actions(task, std::move(ground));
  std::vector<Search::Step> adopted;
  for (std::size_t i = 0; i < options.under_way.size(); ++i) {
    const auto& u = options.under_way[i];
    auto it = std::find_if(actions.begin(), actions.end(), [&](const GroundAction& g) { return task.describe_action(*g.schema, g.args) == u.action; });
    if (it == actions.end()) it = actions.insert(actions.end(), under_way[i]);
    adopted.push_back({static_cast<int>(it - actions.begin()), u.start, u.duration, true});
  }
  Search search(task, std::move(actions), options);
  search.under_way_ = std::move(adopted);
  out = search.run();
  if (out.kind != BuiltinOutcome::Kind::plan || search.candidates_.empty()) return out;  // (empty: the goal holds already)
  out.plans_found = static_cast<int>(search.candidates_.size());
  out.proven_best = search.proven_;
  out.lower_bound = search.lower_bound_;
  out.first_seconds = search.found_at_.empty() ? 0.0 : search.found_at_.front();
  // Every plan found, checked, then scheduled as early as its planning graph allows (kept when
  // that checks too): the shortest wins; the search's own makespan is reported beside it.
  bool any = false;
  std::string first_failure;
  std::vector<Search::Step> chosen;
  for (std::size_t i = 0; i < search.candidates_.size(); ++i) {
    auto steps = search.candidates_[i];
    std::stable_sort(steps.begin(), steps.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
    const std::string found = plan_text(task, search.actions(), steps);
    Checked first = check_text(task, found);
    if (!first.valid) {
      if (first_failure.empty()) first_failure = first.why;
      continue;
    }
    std::string best_text = found;
    double best = first.makespan;
    std::vector<Search::Step> best_steps = steps;
    if (options.reschedule && !steps.empty()) {
      // (when the earliest schedule does not check, the search's, which did, is kept)
      auto early = reschedule_checked(task, search.actions(), first, steps, options.separation);
      if (early && early->makespan <= first.makespan + 1e-9) {
        best_text = std::move(early->text);
        best = early->makespan;
        best_steps = std::move(early->steps);
      }
    }
    if (i == 0) out.first_makespan = best;
    if (!any || best < out.makespan - 1e-9) {
      out.plan = best_text;
      out.makespan = best;
      chosen = best_steps;
      out.best_seconds = i < search.found_at_.size() ? search.found_at_[i] : 0.0;
      double sm = 0.0;
      for (const auto& st : steps) sm = std::max(sm, st.start + st.duration);
      out.search_makespan = sm;
      any = true;
    }
  }
  if (!any) {
    // A bug of this planner, never a plan to print.
    out.kind = BuiltinOutcome::Kind::unsolvable;
    out.message = "internal error: the plan the search found does not check (" + first_failure + "); please report it";
    out.plan.clear();
    return out;
  }
  // Then the plan itself improved: steps left out, runs of one object's steps given to another.
  // (Not with actions under way: its moves would drop them or give them to another robot.)
  if (options.polish_evaluations > 0 && options.reschedule && options.under_way.empty()) {
    const auto polished = polish(task, search.actions(), chosen, options.separation, options.polish_evaluations,
                                 search.started() + options.timeout);
    out.polish_evaluations = polished.evaluations;
    out.polish_improvements = polished.improvements;
    if (polished.improvements > 0) {
      const std::string text = plan_text(task, search.actions(), polished.steps);
      const Checked c = check_text(task, text);
      if (c.valid && c.makespan <= out.makespan + 1e-9) {  // (it checked them all; and once more here)
        out.plan = text;
        out.makespan = c.makespan;
        out.best_seconds = search.seconds();
      }
    }
    out.stats.seconds = search.seconds();  // the whole of it
  }
  return out;
}

}  // namespace parex::planner

// A found plan as text, checked as `parex-plan check` does, and rescheduled as early as its
// planning graph allows.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "parex/pddl/grounded_plan.hpp"
#include "search.hpp"

namespace parex::planner::embedded {

std::string plan_text(const pddl::Task& task, const std::vector<GroundAction>& actions, std::vector<Search::Step> steps);

struct Checked {
  bool valid = false;
  double makespan = 0.0;
  std::string why;
  std::optional<pddl::GroundPlan> ground;
};
Checked check_text(pddl::Task& task, const std::string& text);

// The least schedule that keeps every edge of the plan's graph (0.001 apart), every timed
// literal release, and every step's duration.
std::vector<Search::Step> reschedule(const pddl::Task& task, const pddl::GroundPlan& ground, const std::vector<Search::Step>& sorted,
                                     double eps);

// A plan that checked (`checked`: its check, `sorted`: its steps by start) scheduled as early as
// its planning graph allows and checked again; nullopt when that schedule cannot be made or does
// not check.
struct Rescheduled {
  std::vector<Search::Step> steps;
  std::string text;
  double makespan = 0.0;
};
std::optional<Rescheduled> reschedule_checked(pddl::Task& task, const std::vector<GroundAction>& actions, const Checked& checked,
                                              const std::vector<Search::Step>& sorted, double eps);

}  // namespace parex::planner::embedded

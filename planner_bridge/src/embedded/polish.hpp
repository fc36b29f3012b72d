// Plan-space improvement of a found plan (after the search): local search over its sequence of
// steps, each neighbour checked and scheduled as early as its planning graph allows, the
// shortest kept. Two kinds of change:
//   - a step left out (a move from a place to itself, work another step already did);
//   - a run of one object's consecutive steps given to another object of its type (a chain of
//     a busy robot's work to an idle one), repaired where the other object does not fit: a step
//     whose conditions no longer hold becomes the same action with the same effects and other
//     arguments (the move from where the robot now is), or gets one step before it that makes
//     them hold (the move back to the kitchen);
//   - a step moved elsewhere in the order (which order the kitchen takes first), repaired so.
// Every plan it returns has passed the checker; it never returns a longer one.
#pragma once

#include <cstddef>
#include <vector>

#include "search.hpp"

namespace parex::planner::embedded {

struct PolishOutcome {
  std::vector<Search::Step> steps;  // the best plan, scheduled
  double makespan = 0.0;
  std::size_t evaluations = 0;      // neighbours tried
  int improvements = 0;             // changes kept
};

// `plan`: a valid plan's steps (any order; scheduled by start). At most `max_evaluations`
// neighbours tried (each repaired, and checked when it could be), and not past `until`. A task with timed literals is left as it is (the repair
// replays steps one after another, which timed literals do not allow).
PolishOutcome polish(pddl::Task& task, const std::vector<GroundAction>& actions, const std::vector<Search::Step>& plan, double eps,
                     std::size_t max_evaluations, Clock::time_point until);

}  // namespace parex::planner::embedded

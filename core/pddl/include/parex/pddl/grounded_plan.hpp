// A plan checked against its task: every step's action, arity and argument types resolved,
// grounded, with a start time and a duration (the plan's, or the domain's when not printed).
#pragma once

#include <string>
#include <vector>

#include "parex/pddl/plan.hpp"
#include "parex/pddl/task.hpp"

namespace parex::pddl {

struct GroundStep {
  int index = 0;          // the plan step's index (the step id)
  int line = 0;           // its line in the plan file
  double start = 0.0;
  double duration = 0.0;
  bool duration_printed = false;
  std::string text;       // "(move robot1 kitchen table_a)"
  GroundAction action;
  SourceLoc loc;
  // Order of the START and END among happenings at equal times (traces: the order they were
  // applied); -1 when the plan does not say.
  int start_seq = -1;
  int end_seq = -1;
  double end() const { return start + duration; }
};

struct GroundPlan {
  std::vector<GroundStep> steps;
  PlanFormat format = PlanFormat::timed;
};

// Throws ParseError at the step's position for an unknown action, wrong arity, unknown object
// or wrong type. Sequential plans are scheduled one step after another, 0.001 apart.
GroundPlan ground_plan(Task& task, const Plan& plan);

}  // namespace parex::pddl

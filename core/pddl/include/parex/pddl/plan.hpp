// Plan files in the formats planners print, detected automatically:
//   timed     (POPF, OPTIC, TFD, LPG):  0.000: (move r a b)  [5.000]
//   sequential (Fast Downward):          (move r a b)        with "; cost = N" lines
//   plansys2  (PlanSys2 terminal):       0.001 (charge leia room) 5
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "parex/pddl/source.hpp"

namespace parex::pddl {

enum class PlanFormat { timed, sequential, plansys2 };
const char* to_string(PlanFormat f);

struct PlanStep {
  int index = 0;            // position in the file, from 0: the step id everywhere
  double start = 0.0;       // as printed (sequential plans: scheduled by ground_plan)
  std::string action;
  std::vector<std::string> args;
  std::optional<double> duration;  // as printed, if printed
  SourceLoc loc;            // of the '(' of the action
  std::string text() const; // "(move r a b)"
};

struct Plan {
  PlanFormat format = PlanFormat::timed;
  std::vector<PlanStep> steps;
  std::optional<double> cost;
  std::shared_ptr<const SourceFile> file;
};

// Throws ParseError naming the line and column of anything that is not a plan step.
Plan parse_plan(const std::shared_ptr<const SourceFile>& file);

}  // namespace parex::pddl

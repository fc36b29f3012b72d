// Loading the three inputs every command takes: domain, problem and plan files.
#pragma once

#include <string>
#include <vector>

#include "parex/pddl/grounded_plan.hpp"
#include "parex/pddl/plan.hpp"
#include "parex/pddl/task.hpp"

namespace parex::pddl {

struct LoadedPlan {
  Task task;
  Plan plan;
  GroundPlan ground;
  std::vector<Diagnostic> warnings;
};

// Parses, checks and grounds; throws ParseError (file:line:col) on any bad input.
LoadedPlan load_plan_files(const std::string& domain_path, const std::string& problem_path, const std::string& plan_path);
// The same from texts (the daemon receives them over the wire); names are used in messages.
LoadedPlan load_plan_texts(const std::string& domain_name, std::string domain_text, const std::string& problem_name,
                           std::string problem_text, const std::string& plan_name, std::string plan_text);
// Only domain and problem.
Task load_task(const std::shared_ptr<const SourceFile>& domain, const std::shared_ptr<const SourceFile>& problem);

}  // namespace parex::pddl

// What the embedded planner's files share: its clock and the PDDL names it uses.
#pragma once

#include <chrono>
#include <limits>

#include "parex/pddl/knowledge_base.hpp"
#include "parex/pddl/task.hpp"

namespace parex::planner::embedded {

using Clock = std::chrono::steady_clock;
using pddl::FactId;
using pddl::GroundAction;
using pddl::GroundCondition;
using pddl::GroundEffect;
using pddl::KnowledgeBase;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace parex::planner::embedded

// Grounding: every type-consistent binding of each action, pruned by the static atoms of its
// condition, then by relaxed reachability; and the facts a ground condition requires.
#pragma once

#include <cstddef>
#include <vector>

#include "common.hpp"

namespace parex::planner::embedded {

// Every ground action of the task, at most `max_actions` (std::length_error beyond); a construct
// grounding refuses throws pddl::ParseError with its location.
std::vector<GroundAction> ground_all(pddl::Task& task, std::size_t max_actions);
// The actions whose required facts can all become true when deletes are ignored.
std::vector<GroundAction> reachable_actions(const pddl::Task& task, std::vector<GroundAction> actions);
// Facts a condition requires in every way it can hold (the top-level conjunction); false when it
// can never hold.
bool required_facts(const GroundCondition& c, std::vector<FactId>& out);
// The facts the effects add (conditional ones too: optimistic).
void effect_adds(const std::vector<GroundEffect>& effects, std::vector<FactId>& out);

}  // namespace parex::planner::embedded

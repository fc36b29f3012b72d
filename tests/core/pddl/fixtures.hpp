// Small PDDL fixtures written for these tests, and helpers to load them from strings.
#pragma once

#include <string>

#include "parex/pddl/loader.hpp"
#include "parex/pddl/parser.hpp"
#include "parex/pddl/validator.hpp"

namespace parex::test {

// Robots move between connected rooms (the paper's example domain) and carry a battery.
inline const char* kRoomsDomain = R"(
; The paper's "simple" domain, with a battery and a charger added.
(define (domain Rooms)
  (:requirements :typing :durative-actions :numeric-fluents)
  (:types robot room - object charger)
  (:constants dock - room)
  (:predicates (robot_at ?r - robot ?ro - room)
               (connected ?ro1 ?ro2 - room)
               (charging ?r - robot)
               (lamp_on ?ro - room))
  (:functions (battery ?r - robot) (distance ?a ?b - room) - number)
  (:durative-action move
    :parameters (?r - robot ?r1 ?r2 - room)
    :duration (= ?duration (distance ?r1 ?r2))
    :condition (and (at start (connected ?r1 ?r2))
                    (at start (robot_at ?r ?r1))
                    (at start (>= (battery ?r) 10))
                    (over all (not (charging ?r))))
    :effect (and (at start (not (robot_at ?r ?r1)))
                 (at end (robot_at ?r ?r2))
                 (at end (decrease (battery ?r) 10))))
  (:durative-action charge
    :parameters (?r - robot)
    :duration (and (>= ?duration 1) (<= ?duration 10))
    :condition (and (over all (robot_at ?r dock)) (at end (robot_at ?r dock)))
    :effect (and (at start (charging ?r)) (at end (not (charging ?r)))
                 (at end (assign (battery ?r) 100))))
  (:action switch_on
    :parameters (?ro - room)
    :precondition (not (lamp_on ?ro))
    :effect (lamp_on ?ro))
)
)";

inline const char* kRoomsProblem = R"(
(define (problem rooms1)
  (:domain rooms)
  (:objects r2d2 - robot bedroom living kitchen - room)
  (:init (robot_at r2d2 bedroom)
         (connected living bedroom) (connected bedroom living)
         (connected living kitchen) (connected kitchen living)
         (connected living dock) (connected dock living)
         (= (battery r2d2) 25)
         (= (distance bedroom living) 5) (= (distance living bedroom) 5)
         (= (distance living kitchen) 5) (= (distance kitchen living) 5)
         (= (distance living dock) 2) (= (distance dock living) 2))
  (:goal (and (robot_at r2d2 kitchen)))
  (:metric minimize (total-time)))
)";

inline pddl::LoadedPlan load_rooms(const std::string& plan) {
  return pddl::load_plan_texts("rooms-domain.pddl", kRoomsDomain, "rooms-problem.pddl", kRoomsProblem, "test.plan", plan);
}

inline pddl::CheckResult check_rooms(const std::string& plan, pddl::CheckOptions options = {}) {
  auto loaded = load_rooms(plan);
  return pddl::check_plan(loaded.task, loaded.ground, options);
}

}  // namespace parex::test

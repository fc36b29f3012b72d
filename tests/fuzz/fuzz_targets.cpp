// libFuzzer targets for the three readers: the domain, the problem and the plan. Bad input
// must end in a ParseError (a located message); anything else — a crash, a hang, another
// exception — is a finding. Built with clang by tests/fuzz/CMakeLists.txt, one binary per target.
#include <cstddef>
#include <cstdint>
#include <string>

#include "parex/pddl/loader.hpp"
#include "parex/pddl/parser.hpp"
#include "parex/pddl/validator.hpp"

namespace {

using namespace parex::pddl;

const char* kDomain = R"PDDL((define (domain rooms) (:requirements :typing :durative-actions :numeric-fluents)
  (:types robot room) (:constants dock - room)
  (:predicates (robot_at ?r - robot ?ro - room) (connected ?a ?b - room) (charging ?r - robot))
  (:functions (battery ?r - robot) (distance ?a ?b - room))
  (:durative-action move :parameters (?r - robot ?a ?b - room) :duration (= ?duration (distance ?a ?b))
    :condition (and (at start (connected ?a ?b)) (at start (robot_at ?r ?a)) (at start (>= (battery ?r) 10))
                    (over all (not (charging ?r))))
    :effect (and (at start (not (robot_at ?r ?a))) (at end (robot_at ?r ?b)) (at end (decrease (battery ?r) 10))))
  (:durative-action charge :parameters (?r - robot) :duration (and (>= ?duration 1) (<= ?duration 10))
    :condition (over all (robot_at ?r dock))
    :effect (and (at start (charging ?r)) (at end (not (charging ?r))) (at end (assign (battery ?r) 100))))))PDDL";

const char* kProblem = R"PDDL((define (problem p) (:domain rooms) (:objects r - robot a b - room)
  (:init (robot_at r a) (connected a b) (connected b a) (connected b dock) (= (battery r) 50)
         (= (distance a b) 2) (= (distance b a) 2) (= (distance b dock) 1) (at 5 (connected a dock)))
  (:goal (robot_at r b))))PDDL";

void exercise(const std::string& domain, const std::string& problem, const std::string& plan) {
  try {
    LoadedPlan l = load_plan_texts("d", domain, "p", problem, "x", plan);
    (void)check_plan(l.task, l.ground);
    CheckOptions strict;
    strict.strict = true;
    (void)check_plan(l.task, l.ground, strict);
  } catch (const ParseError& e) {
    (void)e.formatted();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
#if defined(PAREX_FUZZ_DOMAIN)
  exercise(input, kProblem, "0: (move r a b) [2]\n");
#elif defined(PAREX_FUZZ_PROBLEM)
  exercise(kDomain, input, "0: (move r a b) [2]\n");
#elif defined(PAREX_FUZZ_PLAN)
  exercise(kDomain, kProblem, input);
#else
#error "define one of PAREX_FUZZ_DOMAIN, PAREX_FUZZ_PROBLEM, PAREX_FUZZ_PLAN"
#endif
  return 0;
}

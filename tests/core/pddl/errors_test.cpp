// Every bad input gets one located message: file:line:col: error: what was expected.
#include <gtest/gtest.h>

#include "fixtures.hpp"

using namespace parex;
using namespace parex::pddl;

namespace {

struct BadInput {
  const char* name;
  const char* domain;   // nullptr: the rooms domain
  const char* problem;  // nullptr: the rooms problem
  const char* plan;     // nullptr: a valid plan
  const char* where;    // expected "file:line:col"
  const char* says;     // expected part of the message
};

const char* kGoodPlan = "0.000: (move r2d2 bedroom living) [5.000]\n5.001: (move r2d2 living kitchen) [5.000]\n";

class Errors : public ::testing::TestWithParam<BadInput> {};

}  // namespace

TEST_P(Errors, NameFileLineColumnAndWhatWasExpected) {
  const BadInput& b = GetParam();
  try {
    load_plan_texts("d.pddl", b.domain ? b.domain : test::kRoomsDomain, "p.pddl", b.problem ? b.problem : test::kRoomsProblem,
                    "x.plan", b.plan ? b.plan : kGoodPlan);
    FAIL() << "accepted bad input";
  } catch (const ParseError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(std::string(b.where) + ": error: ", 0), 0u) << what;
    EXPECT_NE(what.find(b.says), std::string::npos) << what;
    EXPECT_EQ(e.formatted().rfind(what, 0), 0u) << e.formatted();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Pddl, Errors,
    ::testing::Values(
        BadInput{"empty_domain", "", nullptr, nullptr, "d.pddl:1:1", "empty file"},
        BadInput{"not_define", "(domain x)", nullptr, nullptr, "d.pddl:1:1", "expected (define (domain name)"},
        BadInput{"unclosed", "(define (domain x)\n  (:predicates (p)", nullptr, nullptr, "d.pddl:2:3", "never closed"},
        BadInput{"stray_paren", "(define (domain x)))", nullptr, nullptr, "d.pddl:1:20", "unexpected ')'"},
        BadInput{"bad_char", "(define (domain x) \x01)", nullptr, nullptr, "d.pddl:1:20", "unexpected character"},
        BadInput{"unknown_section", "(define (domain x)\n (:predicate (p)))", nullptr, nullptr, "d.pddl:2:2",
                 "unknown domain section ':predicate'"},
        BadInput{"unknown_keyword", "(define (domain x) (:action a :pre (p)))", nullptr, nullptr, "d.pddl:1:31",
                 "unknown keyword ':pre'"},
        BadInput{"no_duration", "(define (domain x) (:durative-action a :parameters ()))", nullptr, nullptr, "d.pddl:1:20",
                 "has no :duration"},
        BadInput{"untimed_durative", "(define (domain x) (:predicates (p))\n(:durative-action a :parameters () :duration (= ?duration 1)\n :condition (and (p)) :effect (at end (p))))",
                 nullptr, nullptr, "d.pddl:3:18", "must be inside (at start"},
        BadInput{"unknown_predicate", "(define (domain x) (:predicates (p))\n (:action a :parameters () :precondition (q) :effect (p)))",
                 nullptr, nullptr, "d.pddl:2:42", "unknown predicate 'q'"},
        BadInput{"wrong_arity", "(define (domain x) (:predicates (p ?a))\n (:action a :parameters (?a) :precondition (p ?a ?a) :effect (p ?a)))",
                 nullptr, nullptr, "d.pddl:2:44", "takes 1 argument(s), given 2"},
        BadInput{"unbound_variable", "(define (domain x) (:predicates (p ?a))\n (:action a :parameters (?a) :precondition (p ?b) :effect (p ?a)))",
                 nullptr, nullptr, "d.pddl:2:47", "variable '?b'"},
        BadInput{"unknown_constant", "(define (domain x) (:predicates (p ?a))\n (:action a :parameters () :precondition (p k) :effect ()))",
                 nullptr, nullptr, "d.pddl:2:45", "'k' is not a constant"},
        BadInput{"unknown_type", "(define (domain x) (:types a) (:predicates (p ?x - b)))", nullptr, nullptr, "d.pddl:1:47",
                 "unknown type 'b'"},
        BadInput{"unknown_function", "(define (domain x) (:predicates (p))\n (:action a :parameters () :precondition (> (f) 1) :effect (p)))",
                 nullptr, nullptr, "d.pddl:2:45", "unknown function 'f'"},
        BadInput{"continuous", "(define (domain x) (:functions (f))\n (:durative-action a :parameters () :duration (= ?duration 1) :condition () :effect (increase (f) (* #t 2))))",
                 nullptr, nullptr, "d.pddl:2:102", "continuous effects"},
        BadInput{"bad_number", nullptr, "(define (problem p) (:domain rooms) (:objects r - robot)\n (:init (= (battery r) lots)) (:goal (and)))",
                 nullptr, "p.pddl:2:24", "expected the initial value"},
        BadInput{"unknown_object_in_init", nullptr, "(define (problem p) (:domain rooms)\n (:init (robot_at r2d2 moon)) (:goal (and)))",
                 nullptr, "p.pddl:2:19", "unknown object 'r2d2'"},
        BadInput{"unknown_object_in_goal", nullptr, "(define (problem p) (:domain rooms) (:objects r - robot)\n (:goal (robot_at r moon)))",
                 nullptr, "p.pddl:2:21", "unknown object 'moon'"},
        BadInput{"til_negative_time", nullptr, "(define (problem p) (:domain rooms) (:objects k - room)\n (:init (at -1 (lamp_on k))) (:goal (and)))",
                 nullptr, "p.pddl:2:13", "before time 0"},
        BadInput{"problem_section_twice", nullptr, "(define (problem p) (:domain rooms) (:goal (and))\n (:goal (and)))", nullptr,
                 "p.pddl:2:2", "appears twice"},
        BadInput{"plan_garbage", nullptr, nullptr, "0.000: (move r2d2 bedroom living) [5.000]\nhello\n", "x.plan:2:1",
                 "expected a plan step"},
        BadInput{"plan_unclosed", nullptr, nullptr, "0.000: (move r2d2 bedroom living [5.000]\n", "x.plan:1:34", "expected"},
        BadInput{"plan_trailing", nullptr, nullptr, "0.000: (move r2d2 bedroom living) [5.000] extra\n", "x.plan:1:43",
                 "unexpected text after the step"},
        BadInput{"plan_mixed_formats", nullptr, nullptr, "0.000: (move r2d2 bedroom living) [5.000]\n(move r2d2 living kitchen)\n",
                 "x.plan:2:1", "first step (line 1)"},
        BadInput{"plan_negative_duration", nullptr, nullptr, "0.000: (move r2d2 bedroom living) [-5.000]\n", "x.plan:1:36",
                 "cannot be negative"},
        BadInput{"plan_unknown_action", nullptr, nullptr, "0.000: (fly r2d2 bedroom living) [5.000]\n", "x.plan:1:8",
                 "unknown action 'fly'"},
        BadInput{"plan_wrong_arity", nullptr, nullptr, "0.000: (move r2d2 bedroom) [5.000]\n", "x.plan:1:8",
                 "takes 3 argument(s), the plan gives 2"},
        BadInput{"plan_unknown_object", nullptr, nullptr, "0.000: (move r2d2 bedroom moon) [5.000]\n", "x.plan:1:8",
                 "unknown object 'moon'"},
        BadInput{"plan_wrong_type", nullptr, nullptr, "0.000: (move kitchen bedroom living) [5.000]\n", "x.plan:1:8",
                 "must be a robot, but 'kitchen' is a room"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Errors, DeepNestingIsAnErrorNotACrash) {
  std::string deep = "(define (domain x) (:predicates (p)) (:action a :parameters () :precondition ";
  for (int i = 0; i < 10000; ++i) deep += "(not ";
  try {
    parse_domain(make_source("deep.pddl", deep));
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("nest deeper"), std::string::npos) << e.what();
  }
}

TEST(Errors, MissingFileNamesThePath) {
  try {
    load_source("/nonexistent/domain.pddl");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/domain.pddl: error: cannot open file");
  }
}

TEST(Errors, FormattedShowsTheSourceLineAndACaret) {
  try {
    parse_domain(make_source("d.pddl", "(define (domain x)\n  (:predicate (p)))"));
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.formatted(), "d.pddl:2:3: error: unknown domain section ':predicate'\n    (:predicate (p)))\n    ^");
  }
}

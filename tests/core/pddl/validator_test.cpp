// The checker finds each kind of violation at the right step, line and time, as VAL would.
#include <gtest/gtest.h>

#include "fixtures.hpp"

using namespace parex;
using namespace parex::pddl;

namespace {

Violation violation_of(const std::string& plan, CheckOptions options = {}) {
  const CheckResult r = test::check_rooms(plan, options);
  EXPECT_FALSE(r.valid) << plan;
  return r.violation.value_or(Violation{});
}

}  // namespace

TEST(Checker, ValidPlanReachesTheGoal) {
  const CheckResult r = test::check_rooms("0.000: (move r2d2 bedroom living) [5.000]\n5.001: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_TRUE(r.valid) << r.violation->message;
  EXPECT_DOUBLE_EQ(r.makespan, 10.001);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Checker, UnmetAtStartNamesStepLineConditionAndTime) {
  const Violation v = violation_of("0.000: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::at_start);
  EXPECT_EQ(v.step, 0);
  EXPECT_EQ(v.line, 1);
  EXPECT_EQ(v.condition, "(robot_at r2d2 living)");
  EXPECT_DOUBLE_EQ(v.time, 0.0);
}

TEST(Checker, BrokenOverAllIsCaught) {
  // charge starts (charging) while the move is running: the move needs (not (charging r2d2)) over all.
  const Violation v = violation_of(
      "0.000: (move r2d2 bedroom living) [5.000]\n1.000: (charge r2d2) [2.000]\n5.001: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::over_all);
  EXPECT_EQ(v.step, 0);
  EXPECT_EQ(v.condition, "(not (charging r2d2))");
  EXPECT_DOUBLE_EQ(v.time, 1.0);
}

TEST(Checker, UnmetAtEndIsCaught) {
  const char* domain = R"((define (domain gate) (:predicates (open) (passed))
    (:durative-action pass :parameters () :duration (= ?duration 2) :condition (at end (open)) :effect (at end (passed)))
    (:action open_gate :parameters () :precondition () :effect (open))))";
  const char* problem = "(define (problem p) (:domain gate) (:goal (passed)))";
  auto check = [&](const std::string& plan) {
    auto l = load_plan_texts("d", domain, "p", problem, "x", plan);
    return check_plan(l.task, l.ground);
  };
  const CheckResult bad = check("0.000: (pass) [2.000]\n");
  ASSERT_FALSE(bad.valid);
  EXPECT_EQ(bad.violation->kind, Violation::Kind::at_end);
  EXPECT_EQ(bad.violation->condition, "(open)");
  EXPECT_DOUBLE_EQ(bad.violation->time, 2.0);
  EXPECT_TRUE(check("0.000: (pass) [2.000]\n1.000: (open_gate)\n").valid);
}

TEST(Checker, OverAllFailsRightAfterTheStart) {
  const Violation v = violation_of("0.000: (charge r2d2) [2.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::over_all);
  EXPECT_NE(v.message.find("right after its start"), std::string::npos) << v.message;
}

TEST(Checker, GoalNotReached) {
  const Violation v = violation_of("0.000: (move r2d2 bedroom living) [5.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::goal);
  EXPECT_EQ(v.condition, "(robot_at r2d2 kitchen)");
}

TEST(Checker, WrongDurationAgainstTheDomain) {
  const Violation v = violation_of("0.000: (move r2d2 bedroom living) [4.000]\n4.001: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::duration);
  EXPECT_NE(v.message.find("requires 5.000"), std::string::npos) << v.message;
  // Inside the bounds of (and (>= ?duration 1) (<= ?duration 10)) is fine, outside is not.
  const Violation c = violation_of("0.000: (charge r2d2) [11.000]\n");
  EXPECT_EQ(c.kind, Violation::Kind::duration);
}

TEST(Checker, NumericConditionsAndEffects) {
  // battery 25: two moves (10 each) fine, the third lacks battery.
  const Violation v = violation_of(
      "0.000: (move r2d2 bedroom living) [5.000]\n5.001: (move r2d2 living bedroom) [5.000]\n10.002: (move r2d2 bedroom living) [5.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::at_start);
  EXPECT_EQ(v.step, 2);
  EXPECT_EQ(v.condition, "(>= (battery r2d2) 10)");
}

TEST(Checker, InstantaneousActionsInATimedPlan) {
  const CheckResult r = test::check_rooms(
      "0.000: (switch_on kitchen)\n0.000: (move r2d2 bedroom living) [5.000]\n5.001: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_TRUE(r.valid) << (r.violation ? r.violation->message : "");
  const Violation v = violation_of(
      "0.000: (switch_on kitchen)\n0.001: (switch_on kitchen)\n0.002: (move r2d2 bedroom living) [5.000]\n5.003: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_EQ(v.step, 1);
  EXPECT_EQ(v.condition, "(not (lamp_on kitchen))");
}

TEST(Checker, RoundingToleranceDefaultAcceptsStrictRejects) {
  // The second move starts exactly when the first ends: VAL rejects (simultaneous), the default
  // mode takes the plan's order and says so.
  const std::string plan = "0.000: (move r2d2 bedroom living) [5.000]\n5.000: (move r2d2 living kitchen) [5.000]\n";
  const CheckResult lenient = test::check_rooms(plan);
  EXPECT_TRUE(lenient.valid);
  ASSERT_FALSE(lenient.warnings.empty());
  EXPECT_NE(lenient.warnings.back().find("VAL (--strict) rejects it"), std::string::npos);
  CheckOptions strict;
  strict.strict = true;
  const Violation v = violation_of(plan, strict);
  EXPECT_EQ(v.kind, Violation::Kind::at_start);
  EXPECT_EQ(v.step, 1);
  // An end rounded just after the start it enables.
  const CheckResult rounded = test::check_rooms("0.000: (move r2d2 bedroom living) [5.0004]\n5.000: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_TRUE(rounded.valid);
  EXPECT_NE(rounded.warnings.front().find("within the tolerance"), std::string::npos) << rounded.warnings.front();
  // Beyond the tolerance it is a real error.
  EXPECT_EQ(violation_of("0.000: (move r2d2 bedroom living) [5.000]\n4.990: (move r2d2 living kitchen) [5.000]\n").step, 1);
}

TEST(Checker, TimedInitialLiteralsHappenAtTheirTimes) {
  const char* problem = R"((define (problem til) (:domain rooms) (:objects r2d2 - robot a b - room)
    (:init (robot_at r2d2 a) (= (battery r2d2) 50) (= (distance a b) 1) (at 3 (connected a b)) (at 10 (not (connected a b))))
    (:goal (robot_at r2d2 b))))";
  auto check = [&](const std::string& plan) {
    auto l = load_plan_texts("d", test::kRoomsDomain, "p", problem, "x", plan);
    return check_plan(l.task, l.ground);
  };
  EXPECT_FALSE(check("1.000: (move r2d2 a b) [1.000]\n").valid);
  EXPECT_TRUE(check("3.001: (move r2d2 a b) [1.000]\n").valid);
  EXPECT_FALSE(check("10.001: (move r2d2 a b) [1.000]\n").valid);
}

TEST(Checker, ConditionalAndUniversalEffects) {
  const char* domain = R"((define (domain lights) (:types room)
    (:predicates (on ?r - room) (wired ?r - room) (switched))
    (:action flip :parameters () :precondition (not (switched))
      :effect (and (switched) (forall (?r - room) (when (wired ?r) (on ?r)))))))";
  const char* problem = R"((define (problem p) (:domain lights) (:objects a b c - room)
    (:init (wired a) (wired c)) (:goal (and (on a) (on c) (not (on b))))))";
  auto l = load_plan_texts("d", domain, "p", problem, "x", "(flip)\n");
  EXPECT_TRUE(check_plan(l.task, l.ground).valid);
}

TEST(Checker, ExistsAndImplyInAtStartConditions) {
  const char* domain = R"((define (domain stacks) (:types order product)
    (:predicates (includes ?o - order ?p - product) (started ?o - order) (made ?p - product))
    (:durative-action make :parameters (?p - product) :duration (= ?duration 1)
      :condition (and (at start (not (made ?p))) (at start (forall (?o - order) (imply (includes ?o ?p) (started ?o)))))
      :effect (at end (made ?p)))
    (:durative-action start :parameters (?o - order) :duration (= ?duration 1)
      :condition (at start (not (started ?o))) :effect (at end (started ?o)))))";
  const char* problem = R"((define (problem p) (:domain stacks) (:objects o1 o2 - order p1 - product)
    (:init (includes o1 p1) (includes o2 p1)) (:goal (made p1))))";
  auto check = [&](const std::string& plan) {
    auto l = load_plan_texts("d", domain, "p", problem, "x", plan);
    return check_plan(l.task, l.ground);
  };
  EXPECT_TRUE(check("0: (start o1) [1]\n0: (start o2) [1]\n1.001: (make p1) [1]\n").valid);
  const CheckResult r = check("0: (start o1) [1]\n1.001: (make p1) [1]\n");
  ASSERT_FALSE(r.valid);
  EXPECT_EQ(r.violation->condition, "(or (not (includes o2 p1)) (started o2))");
}

// A step that starts before 0 was under way when the plan began (a replan's adopted step): its
// START's effects are replayed, its at-start conditions are not (they held when it started, in
// the run before), and its over-all and at-end conditions are checked as any step's.
TEST(Checker, AStepUnderWayAtTheStartIsCheckedFromItsEffectsOn) {
  // r2d2 is in the bedroom, as it was before it set off from the living room 2 s ago.
  const CheckResult r = test::check_rooms("-2.000: (move r2d2 living kitchen) [5.000]\n");
  EXPECT_TRUE(r.valid) << r.violation->message;
  EXPECT_DOUBLE_EQ(r.makespan, 3.0);
  ASSERT_EQ(r.warnings.size(), 1u);  // said, since a hand-written plan may mean something else
  EXPECT_NE(r.warnings[0].find("taken as under way when the plan begins"), std::string::npos) << r.warnings[0];
  const Violation v = violation_of("-2.000: (move r2d2 living kitchen) [5.000]\n1.000: (charge r2d2) [2.000]\n");
  EXPECT_EQ(v.kind, Violation::Kind::over_all);
  EXPECT_EQ(v.step, 0);
  EXPECT_DOUBLE_EQ(v.time, 1.0);
  // Only the timed format says when a step started.
  EXPECT_THROW(parse_plan(make_source("x.plan", "-2.000 (move r2d2 living kitchen) 5\n")), ParseError);
}

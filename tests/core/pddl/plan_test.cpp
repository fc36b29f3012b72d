// The plan reader detects the three formats planners print and grounds every step.
#include <gtest/gtest.h>

#include "fixtures.hpp"

using namespace parex;
using namespace parex::pddl;

TEST(PlanFormats, PopfOpticTfdLpgTimedForm) {
  const Plan p = parse_plan(make_source("p", "; Plan found\n\n0.000: (MOVE r2d2 bedroom living)  [5.000] ; first\n5.001: (move r2d2 living kitchen) [5.000]\n"));
  EXPECT_EQ(p.format, PlanFormat::timed);
  ASSERT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(p.steps[0].action, "move");
  EXPECT_EQ(p.steps[0].args, (std::vector<std::string>{"r2d2", "bedroom", "living"}));
  EXPECT_EQ(p.steps[1].start, 5.001);
  EXPECT_EQ(*p.steps[1].duration, 5.0);
  EXPECT_EQ(p.steps[1].loc.line, 4);
  EXPECT_EQ(p.steps[1].index, 1);
}

TEST(PlanFormats, FastDownwardSequentialWithCost) {
  const Plan p = parse_plan(make_source("p", "(switch_on bedroom)\n(switch_on kitchen)\n; cost = 2 (unit cost)\n"));
  EXPECT_EQ(p.format, PlanFormat::sequential);
  EXPECT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(*p.cost, 2.0);
}

TEST(PlanFormats, PlanSys2TerminalForm) {
  const Plan p = parse_plan(make_source("p", "0.001 (move r2d2 bedroom living) 5\n5.002\t(move r2d2 living kitchen)\t5\n"));
  EXPECT_EQ(p.format, PlanFormat::plansys2);
  ASSERT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(p.steps[1].start, 5.002);
  EXPECT_EQ(*p.steps[1].duration, 5.0);
}

TEST(PlanFormats, SequentialPlansAreScheduledOneAfterAnother) {
  auto loaded = test::load_rooms("(move r2d2 bedroom living)\n(move r2d2 living kitchen)\n");
  ASSERT_EQ(loaded.ground.steps.size(), 2u);
  EXPECT_DOUBLE_EQ(loaded.ground.steps[0].duration, 5.0);  // from the domain's (distance ...)
  EXPECT_DOUBLE_EQ(loaded.ground.steps[1].start, 5.001);
  EXPECT_TRUE(check_plan(loaded.task, loaded.ground).valid);
}

TEST(PlanFormats, MissingDurationIsTakenFromTheDomain) {
  auto loaded = test::load_rooms("0.000: (move r2d2 bedroom living)\n");
  EXPECT_DOUBLE_EQ(loaded.ground.steps[0].duration, 5.0);
  EXPECT_FALSE(loaded.ground.steps[0].duration_printed);
}

TEST(PlanFormats, EmptyPlanIsEmpty) {
  const Plan p = parse_plan(make_source("p", "; nothing to do\n"));
  EXPECT_TRUE(p.steps.empty());
}

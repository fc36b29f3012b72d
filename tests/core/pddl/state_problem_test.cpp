// A knowledge base written as a PDDL problem reads back as the same state, goal and metric; the
// timed literals still to come are shifted to the state's time; text atoms of another task are
// refused by name.
#include <gtest/gtest.h>

#include <set>

#include "fixtures.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/pddl/state_problem.hpp"

using namespace parex;
using namespace parex::pddl;

namespace {

const char* kRoomsWithTils = R"(
(define (problem rooms-tils)
  (:domain rooms)
  (:objects r2d2 - robot bedroom living kitchen - room)
  (:init (robot_at r2d2 bedroom) (connected living bedroom) (connected bedroom living)
         (= (battery r2d2) 25) (= (distance bedroom living) 5) (= (distance living bedroom) 5.25)
         (at 5 (connected living kitchen)) (at 12.5 (not (connected bedroom living))))
  (:goal (and (robot_at r2d2 kitchen) (>= (battery r2d2) 1)))
  (:metric minimize (total-time)))
)";

Task task_of(const std::string& problem) {
  return load_task(make_source("rooms-domain.pddl", test::kRoomsDomain), make_source("rooms-problem.pddl", problem));
}

std::set<std::string> fact_names(const Task& t, const std::vector<FactId>& facts) {
  std::set<std::string> out;
  for (FactId f : facts) out.insert(t.fact_name(f));
  return out;
}

}  // namespace

TEST(StateProblem, AStateReadsBackAsTheSameFactsFluentsGoalAndMetric) {
  Task t = task_of(kRoomsWithTils);
  // the robot has moved to the living room and used some battery; a TIL at 5 has happened
  KnowledgeBase kb = knowledge_from_text(t, {"(robot_at r2d2 living)", "(connected living bedroom)", "(connected bedroom living)", "(connected living kitchen)"},
                                         {{"(battery r2d2)", 17.5}, {"(distance bedroom living)", 5}, {"(distance living bedroom)", 5.25}});
  const std::string text = state_problem(t, kb, "rooms-now", 7.0);
  Task back = task_of(text);
  EXPECT_EQ(back.problem().name, "rooms-now");
  EXPECT_EQ(fact_names(back, back.initial_facts()), fact_names(t, kb.true_facts())) << text;
  std::map<std::string, double> fluents;
  for (const auto& [f, v] : back.initial_fluents()) fluents[back.fluent_name(f)] = v;
  EXPECT_EQ(fluents, (std::map<std::string, double>{{"(battery r2d2)", 17.5}, {"(distance bedroom living)", 5}, {"(distance living bedroom)", 5.25}}))
      << text;
  // only the literal after plan time 7 remains, 5.5 after the new origin
  ASSERT_EQ(back.timed_facts().size(), 1u) << text;
  EXPECT_DOUBLE_EQ(back.timed_facts()[0].time, 5.5);
  EXPECT_FALSE(back.timed_facts()[0].positive);
  EXPECT_EQ(back.fact_name(back.timed_facts()[0].fact), "(connected bedroom living)");
  EXPECT_EQ(back.describe(back.goal()), t.describe(t.goal()));
  EXPECT_EQ(back.problem().metric, t.problem().metric);
}

TEST(StateProblem, TheInitialStateIsTheProblemItself) {
  Task t = task_of(test::kRoomsProblem);
  const KnowledgeBase kb(t);
  Task back = task_of(state_problem(t, kb, "rooms1"));
  EXPECT_EQ(fact_names(back, back.initial_facts()), fact_names(t, t.initial_facts()));
  EXPECT_EQ(back.initial_fluents().size(), t.initial_fluents().size());
}

TEST(StateProblem, AtomsOfAnotherTaskAreRefusedByName) {
  Task t = task_of(test::kRoomsProblem);
  const auto refused = [&](const std::vector<std::string>& facts, const std::vector<FluentText>& fluents) -> std::string {
    try {
      knowledge_from_text(t, facts, fluents);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(refused({"(robot_at c3po kitchen)"}, {}).find("unknown object 'c3po'"), std::string::npos);
  EXPECT_NE(refused({"(flying r2d2)"}, {}).find("no predicate 'flying'"), std::string::npos);
  EXPECT_NE(refused({"(robot_at r2d2)"}, {}).find("takes 2 argument(s)"), std::string::npos);
  EXPECT_NE(refused({}, {{"(fuel r2d2)", 1}}).find("no function 'fuel'"), std::string::npos);
  EXPECT_NE(refused({"robot_at r2d2 kitchen"}, {}).find("is not an atom"), std::string::npos);
}

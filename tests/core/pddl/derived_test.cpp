// Derived predicates: evaluated by stratum in the knowledge base (recursion, and negation one
// stratum up), read by the checker, refused where they cannot be (a cycle through a negation,
// a derived fact in :init), left out of a state written as a problem.
#include <gtest/gtest.h>

#include <filesystem>

#include "parex/pddl/knowledge_base.hpp"
#include "parex/pddl/loader.hpp"
#include "parex/pddl/state_problem.hpp"
#include "parex/pddl/validator.hpp"

using namespace parex;
using namespace parex::pddl;

namespace {

const std::filesystem::path kData = std::filesystem::path(PAREX_SOURCE_DIR) / "tests/data/derived";

Task doors(const std::string& problem = "doors-problem.pddl") {
  return load_task(load_source((kData / "doors-domain.pddl").string()), load_source((kData / problem).string()));
}

bool holds(Task& t, const KnowledgeBase& kb, const std::string& predicate, const std::vector<std::string>& args) {
  std::vector<ObjectId> ids;
  for (const auto& a : args) ids.push_back(*t.find_object(a));
  return kb.holds(t.fact_id(predicate, ids));
}

FactId fact(Task& t, const std::string& predicate, const std::vector<std::string>& args) {
  std::vector<ObjectId> ids;
  for (const auto& a : args) ids.push_back(*t.find_object(a));
  return t.fact_id(predicate, ids);
}

GroundEffect effect(GroundEffect::Kind kind, FactId f) {
  GroundEffect e;
  e.kind = kind;
  e.fact = f;
  return e;
}

}  // namespace

TEST(DerivedPredicates, FollowTheBasicFactsThroughRecursionAndNegation) {
  Task t = doors();
  KnowledgeBase kb(t);
  EXPECT_TRUE(holds(t, kb, "reachable", {"r1", "hall"}));
  EXPECT_FALSE(holds(t, kb, "reachable", {"r1", "lab"}));
  EXPECT_TRUE(holds(t, kb, "cut-off", {"lab"}));
  EXPECT_FALSE(holds(t, kb, "cut-off", {"hall"}));

  // Two doors open: the recursion reaches two rooms further; the negation follows.
  kb.apply({effect(GroundEffect::Kind::add, fact(t, "open", {"hall", "lab"})),
            effect(GroundEffect::Kind::add, fact(t, "open", {"lab", "store"}))});
  EXPECT_TRUE(holds(t, kb, "reachable", {"r1", "store"}));
  EXPECT_FALSE(holds(t, kb, "reachable", {"r1", "vault"}));
  EXPECT_FALSE(holds(t, kb, "cut-off", {"store"}));
  EXPECT_TRUE(holds(t, kb, "cut-off", {"vault"}));

  // The robot leaves the hall: it stands nowhere, so every room is cut off again.
  kb.apply({effect(GroundEffect::Kind::del, fact(t, "at", {"r1", "hall"}))});
  EXPECT_FALSE(holds(t, kb, "reachable", {"r1", "hall"}));
  EXPECT_TRUE(holds(t, kb, "cut-off", {"hall"}));
  EXPECT_TRUE(holds(t, kb, "cut-off", {"store"}));

  // set() leaves them until derive(). The doors opened one way only: from the lab, the store.
  kb.set(fact(t, "at", {"r1", "lab"}), true);
  EXPECT_FALSE(holds(t, kb, "reachable", {"r1", "store"}));
  kb.derive();
  EXPECT_TRUE(holds(t, kb, "reachable", {"r1", "store"}));
  EXPECT_FALSE(holds(t, kb, "reachable", {"r1", "hall"}));
  EXPECT_FALSE(holds(t, kb, "cut-off", {"store"}));
  EXPECT_TRUE(holds(t, kb, "cut-off", {"hall"}));
}

TEST(DerivedPredicates, TheCheckerReadsThemInConditionsAndTheGoal) {
  const auto ok = load_plan_files((kData / "doors-domain.pddl").string(), (kData / "doors-problem.pddl").string(),
                                  (kData / "doors.plan").string());
  CheckOptions strict;
  strict.strict = true;
  const CheckResult r = check_plan(ok.task, ok.ground, strict);
  EXPECT_TRUE(r.valid) << (r.violation ? r.violation->message : "");

  const auto early = load_plan_files((kData / "doors-domain.pddl").string(), (kData / "doors-problem.pddl").string(),
                                     (kData / "doors-too-early.plan").string());
  const CheckResult bad = check_plan(early.task, early.ground, {});
  ASSERT_FALSE(bad.valid);
  EXPECT_NE(bad.violation->message.find("(reachable r1 vault)"), std::string::npos) << bad.violation->message;
  EXPECT_EQ(bad.violation->step, 2);
}

TEST(DerivedPredicates, ACycleThroughANegationIsRefusedWhereTheRuleIs) {
  try {
    load_task(load_source((kData / "unstratified-domain.pddl").string()), load_source((kData / "unstratified-problem.pddl").string()));
    FAIL() << "an unstratifiable domain was accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(e.formatted().find("unstratified-domain.pddl:4:3"), std::string::npos) << e.formatted();
    EXPECT_NE(e.formatted().find("no stratification"), std::string::npos) << e.formatted();
  }
}

TEST(DerivedPredicates, ADerivedFactInTheInitialStateIsRefusedWhereItIs) {
  try {
    doors("init-derived-problem.pddl");
    FAIL() << "a derived fact in :init was accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(e.formatted().find("init-derived-problem.pddl:4:23"), std::string::npos) << e.formatted();
  }
}

TEST(DerivedPredicates, AStateWrittenAsAProblemLeavesThemOutAndReadingItBackDerivesThem) {
  Task t = doors();
  KnowledgeBase kb(t);
  kb.apply({effect(GroundEffect::Kind::add, fact(t, "open", {"hall", "lab"}))});
  const std::string text = state_problem(t, kb, "doors-now", 0.0);
  const std::string init = text.substr(text.find("(:init"), text.find("(:goal") - text.find("(:init"));
  EXPECT_EQ(init.find("(reachable"), std::string::npos) << text;
  EXPECT_EQ(init.find("(cut-off"), std::string::npos) << text;
  EXPECT_NE(init.find("(open hall lab)"), std::string::npos) << text;
  Task again = load_task(load_source((kData / "doors-domain.pddl").string()), make_source("doors-now.pddl", text));
  EXPECT_TRUE(holds(again, KnowledgeBase(again), "reachable", {"r1", "lab"}));

  // From text, a derived fact given is recomputed, not taken.
  const KnowledgeBase read = knowledge_from_text(t, {"(at r1 vault)", "(reachable r1 hall)"}, {});
  EXPECT_FALSE(holds(t, read, "reachable", {"r1", "hall"}));
  EXPECT_TRUE(holds(t, read, "reachable", {"r1", "vault"}));
}

// Every IPC temporal domain and problem of ../shared/corpus parses, and every POPF plan gets
// VAL's verdict in --strict mode and VALID in the default mode. Skipped where the corpus is
// absent (a user's clone has no ../shared).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "parex/pddl/loader.hpp"
#include "parex/pddl/validator.hpp"

namespace fs = std::filesystem;
using namespace parex::pddl;

namespace {

fs::path corpus_dir() {
  if (const char* env = std::getenv("PAREX_CORPUS")) return env;
  return fs::path(PAREX_SOURCE_DIR) / ".." / "shared" / "corpus";
}

struct Verdict {
  std::string domain;
  std::string plan;
  bool valid;
};

std::vector<Verdict> verdicts() {
  std::vector<Verdict> out;
  std::ifstream in(corpus_dir() / "README.md");
  const std::regex row(R"(^\| (\S+) \| (\S+\.plan) \| (VALID|INVALID) \|)");
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, row)) out.push_back({m[1], m[2], m[3] == "VALID"});
  }
  return out;
}

#define SKIP_WITHOUT_CORPUS()                                                                  \
  if (!fs::exists(corpus_dir() / "README.md"))                                                 \
  GTEST_SKIP() << "corpus not found at " << corpus_dir() << " (set PAREX_CORPUS to run these)"

}  // namespace

TEST(Corpus, EveryDomainAndProblemParsesAndChecks) {
  SKIP_WITHOUT_CORPUS();
  int problems = 0;
  for (const auto& dir : fs::directory_iterator(corpus_dir())) {
    if (!dir.is_directory()) continue;
    const auto domain = load_source((dir.path() / "domain.pddl").string());
    for (const auto& f : fs::directory_iterator(dir.path())) {
      const std::string name = f.path().filename().string();
      if (name == "domain.pddl" || f.path().extension() != ".pddl") continue;
      try {
        Task t = load_task(domain, load_source(f.path().string()));
        EXPECT_GT(t.object_count(), 0) << f.path();
        ++problems;
      } catch (const ParseError& e) {
        ADD_FAILURE() << e.formatted();
      }
    }
  }
  EXPECT_GE(problems, 80);
}

TEST(Corpus, StrictGivesValsVerdictAndDefaultAcceptsAll) {
  SKIP_WITHOUT_CORPUS();
  const auto rows = verdicts();
  ASSERT_EQ(rows.size(), 47u);
  int invalid = 0;
  for (const auto& v : rows) {
    const fs::path dir = corpus_dir() / v.domain;
    const std::string problem = v.plan.substr(0, v.plan.find('.')) + ".pddl";
    try {
      LoadedPlan l = load_plan_files((dir / "domain.pddl").string(), (dir / problem).string(), (dir / v.plan).string());
      CheckOptions strict;
      strict.strict = true;
      const CheckResult s = check_plan(l.task, l.ground, strict);
      EXPECT_EQ(s.valid, v.valid) << v.domain << "/" << v.plan << ": " << (s.violation ? s.violation->message : "valid");
      const CheckResult d = check_plan(l.task, l.ground);
      EXPECT_TRUE(d.valid) << v.domain << "/" << v.plan << ": " << (d.violation ? d.violation->message : "");
      if (!v.valid) {
        ++invalid;
        EXPECT_FALSE(d.warnings.empty()) << "the default mode must say it relied on the tolerance";
      }
    } catch (const ParseError& e) {
      ADD_FAILURE() << e.formatted();
    }
  }
  EXPECT_EQ(invalid, 3);
}

TEST(SciRoc, EveryScenarioPlanIsValidStrictly) {
  const fs::path dir = fs::path(PAREX_SOURCE_DIR) / "configs" / "sciroc";
  for (int robots = 1; robots <= 4; ++robots) {
    const std::string n = std::to_string(robots);
    LoadedPlan l = load_plan_files((dir / "domain.pddl").string(), (dir / ("problem-" + n + ".pddl")).string(),
                                   (dir / ("plan-" + n + ".plan")).string());
    CheckOptions strict;
    strict.strict = true;
    const CheckResult r = check_plan(l.task, l.ground, strict);
    EXPECT_TRUE(r.valid) << robots << " robots: " << (r.violation ? r.violation->message : "");
    EXPECT_TRUE(l.warnings.empty());
  }
}

// Bad flags and bad fleet files, every command: exit 2 and one clear line naming the flag or
// the file:line:col. No process here waits on the network.
#include <gtest/gtest.h>

#include <filesystem>

#include "child_process.hpp"
#include "domains.hpp"
#include "parex/cli/domain_ports.hpp"

using namespace std::chrono_literals;
using namespace parex;
namespace fs = std::filesystem;

namespace {

const std::string kBin = PAREX_BIN_DIR;
const std::string kSciRoc = std::string(PAREX_SOURCE_DIR) + "/configs/sciroc";
const std::string kFleets = std::string(PAREX_SOURCE_DIR) + "/tests/data/fleets";

struct BadCall {
  const char* name;
  const char* program;
  std::vector<std::string> args;
  const char* says;  // expected in the output (stdout and stderr, merged)
};

// ctest lists the cases by name, not by the parameter's bytes.
void PrintTo(const BadCall& c, std::ostream* os) { *os << c.name; }

class BadInput : public ::testing::TestWithParam<BadCall> {};

}  // namespace

TEST_P(BadInput, ExitsTwoWithOneClearLine) {
  const BadCall& c = GetParam();
  std::string cmd = kBin + "/" + c.program;
  for (const auto& a : c.args) cmd += " '" + a + "'";
  test::ChildProcess p("/bin/sh", {"-c", cmd + " 2>&1"});
  std::string out;
  while (auto line = p.read_line(30s)) out += *line + "\n";
  EXPECT_EQ(p.wait_exit(10s).value_or(-1), 2) << out;
  EXPECT_NE(out.find(c.says), std::string::npos) << out;
}

INSTANTIATE_TEST_SUITE_P(
    Commands, BadInput,
    ::testing::Values(
        BadCall{"executor_unknown_flag", "parex-executor", {"--frobnicate", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--frobnicate"},
        BadCall{"executor_bad_number", "parex-executor", {"--time-scale", "fast", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--time-scale"},
        BadCall{"executor_missing_file", "parex-executor", {kSciRoc + "/domain.pddl", "/nonexistent.pddl", kSciRoc + "/plan-3.plan"}, "/nonexistent.pddl"},
        BadCall{"executor_unknown_vendor", "parex-executor", {"--dds", "opendds", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "opendds"},
        BadCall{"executor_domain_out_of_range", "parex-executor", {"--domain-id", "300", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--domain-id"},
        BadCall{"executor_bad_loss_policy", "parex-executor", {"--on-agent-loss", "pray", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--on-agent-loss"},
        BadCall{"executor_bad_plan", "parex-executor", {"--sim", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/problem-3.pddl"}, "problem-3.pddl:2:9: error: unexpected '(' inside an action"},
        BadCall{"executor_serve_with_files", "parex-executor", {"--serve", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--serve takes no DOMAIN PROBLEM PLAN"},
        BadCall{"executor_no_files", "parex-executor", {}, "expected DOMAIN PROBLEM PLAN (or --serve)"},
        BadCall{"executor_serve_sim", "parex-executor", {"--serve", "--sim"}, "--sim is for one plan"},
        BadCall{"executor_serve_bad_max_runs", "parex-executor", {"--serve", "--max-runs", "0"}, "--max-runs"},
        BadCall{"ctl_no_subcommand", "parex-ctl", {}, "subcommand"},
        BadCall{"ctl_submit_missing_file", "parex-ctl", {"submit", kSciRoc + "/domain.pddl", "/nonexistent.pddl", kSciRoc + "/plan-3.plan"}, "/nonexistent.pddl"},
        BadCall{"ctl_bad_deadline", "parex-ctl", {"submit", "--deadline", "-3", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--deadline"},
        BadCall{"ctl_cancel_without_run", "parex-ctl", {"cancel"}, "RUN"},
        BadCall{"ctl_no_daemon_answers", "parex-ctl", {"--dds", "cyclonedds", "--domain-id", std::to_string(test::domain::id()), "--timeout", "1", "list"}, "no parex-executor --serve answered on cyclonedds domain "},
        BadCall{"agent_no_id", "parex-agent", {"--can", "move * * *"}, "--id"},
        BadCall{"agent_no_capability", "parex-agent", {"--id", "r"}, "can do nothing"},
        BadCall{"agent_bad_probability", "parex-agent", {"--id", "r", "--can", "x", "--fail-prob", "2"}, "--fail-prob"},
        BadCall{"agent_unknown_vendor", "parex-agent", {"--id", "r", "--can", "x", "--dds", "rti"}, "rti"},
        BadCall{"agent_not_in_fleet", "parex-agent", {"--id", "robot9", "--fleet", kSciRoc + "/fleet.yaml"}, "has no agent 'robot9'"},
        BadCall{"fleet_bad_number", "parex-agent", {"--id", "robot1", "--fleet", kFleets + "/bad-number.yaml"}, "bad-number.yaml:4:18: error: 'zero' is not a valid concurrency"},
        BadCall{"fleet_can_not_a_list", "parex-agent", {"--id", "robot1", "--fleet", kFleets + "/can-not-list.yaml"}, "can-not-list.yaml:3:10: error: 'can' must be a list"},
        BadCall{"fleet_unknown_key", "parex-agent", {"--id", "robot1", "--fleet", kFleets + "/unknown-key.yaml"}, "unknown-key.yaml:4:5: error: unknown agent key 'speed'"},
        BadCall{"fleet_unbalanced", "parex-agent", {"--id", "robot1", "--fleet", kFleets + "/unbalanced.yaml"}, "unbalanced.yaml:"},
        BadCall{"fleet_duplicate_agent", "parex-agent", {"--id", "robot1", "--fleet", kFleets + "/duplicate.yaml"}, "duplicate.yaml:4:5: error: agent 'robot1' is listed twice"},
        BadCall{"spy_unknown_flag", "parex-spy", {"--everything"}, "--everything"},
        BadCall{"spy_bad_wait", "parex-spy", {"--wait", "-1"}, "--wait"},
        BadCall{"plan_no_subcommand", "parex-plan", {}, "subcommand"},
        BadCall{"plan_bad_format", "parex-plan", {"graph", "--format", "png", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--format"},
        BadCall{"plan_bad_tolerance", "parex-plan", {"check", "--tolerance", "abc", kSciRoc + "/domain.pddl", kSciRoc + "/problem-3.pddl", kSciRoc + "/plan-3.plan"}, "--tolerance"},
        BadCall{"bench_unknown_subcommand", "parex-bench", {"everything"}, "A subcommand is required"},
        BadCall{"bench_bad_runs", "parex-bench", {"sciroc", "--runs", "0"}, "--runs"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Help, EveryCommandHasHelp) {
  for (const char* program : {"parex-executor", "parex-agent", "parex-spy", "parex-plan", "parex-bench", "parex-ctl"}) {
    test::ChildProcess p(kBin + "/" + program, {"--help"});
    std::string out;
    while (auto line = p.read_line(10s)) out += *line + "\n";
    EXPECT_EQ(p.wait_exit(5s).value_or(-1), 0) << program;
    EXPECT_NE(out.find("Usage"), std::string::npos) << program << ": " << out;
  }
}

// Domain ids whose ports (7400 + 250 D and the 249 after) reach Linux's ephemeral ports are
// warned of at start: 100 is the last clear one of the default range, 101 the first not.
TEST(DomainPorts, AnIdWhosePortsAreEphemeralIsWarnedOf) {
  EXPECT_EQ(cli::ephemeral_ports_warning(0, 32768, 60999), "");
  EXPECT_EQ(cli::ephemeral_ports_warning(100, 32768, 60999), "");
  EXPECT_EQ(cli::ephemeral_ports_warning(test::domain::kLastPooled, 32768, 60999), "");
  EXPECT_NE(cli::ephemeral_ports_warning(101, 32768, 60999).find("ports 32650-32899"), std::string::npos);
  EXPECT_NE(cli::ephemeral_ports_warning(110, 32768, 60999).find("ids up to 100 avoid it"), std::string::npos);
  EXPECT_EQ(cli::ephemeral_ports_warning(215, 32768, 60999), "");  // above the range (from 61150)
  EXPECT_NE(cli::ephemeral_ports_warning(214, 32768, 60999), "");
  EXPECT_EQ(cli::ephemeral_ports_warning(110, 40000, 60999), "");  // a host with another range
  EXPECT_NE(cli::ephemeral_ports_warning(131, 40000, 60999).find("ids up to 129 avoid it"), std::string::npos);
}

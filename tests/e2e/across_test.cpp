// Across machines: a Fast DDS discovery server, with the client profile of configs/dds/ as it
// is (a server on 127.0.0.1:11811). Without the server nobody meets; with it a SciRoc run
// completes; killing it mid-run does not stop the run already matched; restarted, it lets a
// new agent join. And docker/compose.yaml is valid (docker-compose config, no engine needed).
#include <gtest/gtest.h>

#include <cstdlib>

#include "domains.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kSciRoc;

const std::string kClientProfile = std::string(PAREX_SOURCE_DIR) + "/configs/dds/fastdds-discovery-client.xml";

// `program args` with the discovery-client profile instead of the tests' loopback one.
std::unique_ptr<test::ChildProcess> client(const std::string& program, std::vector<std::string> args) {
  args.insert(args.begin(), {"-u", "CYCLONEDDS_URI", "FASTRTPS_DEFAULT_PROFILES_FILE=" + kClientProfile, program});
  return std::make_unique<test::ChildProcess>("/usr/bin/env", args);
}

std::unique_ptr<test::ChildProcess> server() {
  auto s = std::make_unique<test::ChildProcess>("/usr/bin/fast-discovery-server", std::vector<std::string>{"-i", "0", "-l", "127.0.0.1", "-p", "11811"});
  EXPECT_TRUE(s->wait_for_line("### Server is running ###", 20s));
  return s;
}

std::vector<std::string> executor_args(int d, const fs::path& trace, double agent_timeout) {
  return {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(), "--domain-id",
          std::to_string(d), "--time-scale", "0.1", "--wait-agents", "4", "--agent-timeout", std::to_string(agent_timeout), "--trace",
          trace.string(), "-q"};
}

}  // namespace

TEST(DiscoveryServer, ParticipantsMeetOnlyThroughTheServerAndARunOutlivesIt) {
  if (!fs::exists("/usr/bin/fast-discovery-server")) GTEST_SKIP() << "no fast-discovery-server (Debian: fastdds-tools, which scripts/setup installs)";
  const int d = test::domain::kDiscoveryServer;
  const fs::path trace = fs::temp_directory_path() / ("parex-ds-" + std::to_string(::getpid()) + ".jsonl");
  std::vector<std::unique_ptr<test::ChildProcess>> agents;
  for (const char* id : {"robot1", "robot2", "robot3", "diners"}) {
    agents.push_back(client(kBin + "/parex-agent", {"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--domain-id", std::to_string(d),
                                                    "--time-scale", "0.1", "--durations", "fixed"}));
  }
  {
    // No server: no multicast, no peers, nobody is found.
    auto exec = client(kBin + "/parex-executor", executor_args(d, trace, 4));
    const std::string out = exec->read_all(30s);
    EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 1) << out;
  }
  auto ds = server();
  auto exec = client(kBin + "/parex-executor", executor_args(d, trace, 30));
  ASSERT_TRUE(test::wait_for_trace_event(trace, "end", 60s));
  ds->kill_hard();  // mid-run: what is matched stays matched
  const std::string out = exec->read_all(60s);
  EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("ratio"), std::string::npos) << out;
  // Back again: a new agent joins, and the spy (a client too) sees it.
  ds = server();
  auto extra = client(kBin + "/parex-agent", {"--id", "newcomer", "--can", "wait_table *", "--domain-id", std::to_string(d)});
  bool seen = false;
  for (int attempt = 0; attempt < 5 && !seen; ++attempt) {
    auto spy = client(kBin + "/parex-spy", {"--domain-id", std::to_string(d), "--once", "--json", "--wait", "3"});
    const std::string json = spy->read_all(30s);
    spy->wait_exit(10s);
    seen = json.find("\"newcomer\"") != std::string::npos && json.find("\"robot1\"") != std::string::npos;
  }
  EXPECT_TRUE(seen);
  fs::remove(trace);
}

TEST(Compose, TheComposeFileIsValid) {
  const char* compose = "/usr/bin/docker-compose";
  if (!fs::exists(compose)) GTEST_SKIP() << "no docker-compose (Debian's; scripts/setup installs it): the compose file is not checked";
  const std::string file = std::string(PAREX_SOURCE_DIR) + "/docker/compose.yaml";
  for (const char* profile : {"", "--profile discovery-server"}) {
    const std::string cmd = std::string(compose) + " -f " + file + " " + profile + " config -q 2>&1";
    std::string out;
    FILE* p = ::popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    EXPECT_EQ(::pclose(p), 0) << cmd << "\n" << out;
  }
}

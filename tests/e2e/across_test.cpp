// Across machines: a Fast DDS discovery server, with the client profile of configs/dds/ as it
// is (a server on 127.0.0.1:11811). Without the server nobody meets; with it a SciRoc run
// completes; killing it mid-run does not stop the run already matched; restarted, it lets a
// new agent join; the same on four network namespaces (executor, two robot hosts, the server's
// host). The LAN profiles of configs/dds/, with only their addresses edited, on three network
// namespaces with no multicast route (the executor's host and two robot hosts), on both vendors
// and across them. And docker/compose.yaml is valid (docker-compose config, no engine).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "domains.hpp"
#include "netns.hpp"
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
  const int d = test::domain::id();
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

namespace {

std::string read_text(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

// configs/dds/*-lan.xml with the example addresses replaced: `self` for this machine (one or
// more), `peers` for the others (the template's two peer entries; a single peer fills both).
fs::path lan_profile(const std::string& vendor, const std::vector<std::string>& self, const std::vector<std::string>& peers, const std::string& tag) {
  std::string text = read_text(std::string(PAREX_SOURCE_DIR) + "/configs/dds/" + vendor + "-lan.xml");
  const std::string p1 = peers.at(0), p2 = peers.size() > 1 ? peers[1] : peers[0];
  text = std::regex_replace(text, std::regex("192\\.168\\.1\\.20"), p1);
  text = std::regex_replace(text, std::regex("192\\.168\\.1\\.21"), p2);
  if (vendor == "fastdds") {
    std::string whitelist, locators;
    for (const auto& a : self) {
      whitelist += "<address>" + a + "</address>";
      locators += "<locator><udpv4><address>" + a + "</address></udpv4></locator>";
    }
    text = std::regex_replace(text, std::regex("<address>192\\.168\\.1\\.10</address>\\s*</interfaceWhiteList>"), whitelist + "</interfaceWhiteList>");
    text = std::regex_replace(text, std::regex("<locator><udpv4><address>192\\.168\\.1\\.10</address></udpv4></locator>"), locators);
  } else {
    std::string interfaces;
    for (const auto& a : self) interfaces += "<NetworkInterface address=\"" + a + "\"/>";
    text = std::regex_replace(text, std::regex("<NetworkInterface address=\"192\\.168\\.1\\.10\"/>"), interfaces);
  }
  const fs::path out = fs::temp_directory_path() / ("parex-lan-" + std::to_string(::getpid()) + "-" + tag + "-" + vendor + ".xml");
  std::ofstream(out) << text;
  return out;
}

}  // namespace

class Lan : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(Lan, ASciRocRunAcrossThreeHostsWithTheLanProfilesAndNoMulticast) {
  const auto [exec_vendor, agent_vendor] = GetParam();
  const int subnet = 210 + (exec_vendor == "fastdds" ? 0 : 1) + (agent_vendor == "fastdds" ? 0 : 2);
  std::string why;
  auto rig = test::NetnsRig::create(3, subnet, why);
  if (!rig) GTEST_SKIP() << why;
  const std::string net = "10." + std::to_string(subnet) + ".";
  for (int h = 0; h < 3; ++h) std::system(("ip -n " + rig->ns(h) + " route flush 224.0.0.0/4 2>/dev/null").c_str());  // no multicast anywhere
  // A routed LAN: the executor's host is 10.S.1.1 to everyone (host 2 reaches it through its link).
  std::system(("ip -n " + rig->ns(2) + " route add " + net + "1.0/24 via " + net + "2.1").c_str());
  // Host h's profile for a vendor: its address and its peers, as a user would edit them.
  auto profile = [&](int h, const std::string& vendor) {
    if (h == 0) return lan_profile(vendor, {net + "1.1"}, {net + "1.2", net + "2.2"}, "h0");
    return lan_profile(vendor, {net + std::to_string(h) + ".2"}, {net + "1.1"}, "h" + std::to_string(h));
  };
  auto in_host = [&](int h, const std::string& vendor, std::vector<std::string> argv) {
    const fs::path p = profile(h, vendor);
    std::vector<std::string> args{"netns", "exec", rig->ns(h), "/usr/bin/env", "FASTRTPS_DEFAULT_PROFILES_FILE=" + p.string(),
                                  "CYCLONEDDS_URI=file://" + p.string()};
    args.insert(args.end(), argv.begin(), argv.end());
    return std::make_unique<test::ChildProcess>("/usr/sbin/ip", args);
  };
  std::vector<std::unique_ptr<test::ChildProcess>> agents;
  const std::vector<std::pair<int, const char*>> placement{{1, "robot1"}, {1, "robot2"}, {2, "robot3"}, {2, "diners"}};
  for (const auto& [h, id] : placement) {
    agents.push_back(in_host(h, agent_vendor, {kBin + "/parex-agent", "--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--dds", agent_vendor,
                                               "--domain-id", "10", "--time-scale", "0.1", "--durations", "fixed"}));
  }
  const fs::path trace = fs::temp_directory_path() / ("parex-lan-" + std::to_string(::getpid()) + ".jsonl");
  auto exec = in_host(0, exec_vendor, {kBin + "/parex-executor", (kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(),
                                       (kSciRoc / "plan-3.plan").string(), "--dds", exec_vendor, "--domain-id", "10", "--time-scale", "0.1",
                                       "--wait-agents", "4", "--agent-timeout", "40", "--trace", trace.string(), "-q"});
  const std::string out = exec->read_all(90s);
  EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("ratio"), std::string::npos) << out;
  EXPECT_TRUE(test::sciroc_trace_revalidates(trace));
  fs::remove(trace);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Lan,
                         ::testing::Values(std::make_pair(std::string("fastdds"), std::string("fastdds")),
                                           std::make_pair(std::string("cyclonedds"), std::string("cyclonedds")),
                                           std::make_pair(std::string("fastdds"), std::string("cyclonedds"))),
                         [](const auto& info) { return info.param.first + "_to_" + info.param.second; });

// Four hosts, multicast off on every link: the executor's (host 0), two robot hosts (1, 2) and
// the discovery server's (3), which the robot hosts reach through host 0 (it routes). The
// fleet meets only through the server; the server killed mid-run does not stop the run; back
// again, it lets a new agent join, and a spy on the executor's host sees it.
TEST(DiscoveryServer, OnFourHostsTheFleetMeetsThroughTheServerAndOutlivesIt) {
  if (!fs::exists("/usr/bin/fast-discovery-server")) GTEST_SKIP() << "no fast-discovery-server (Debian: fastdds-tools, which scripts/setup installs)";
  std::string why;
  auto rig = test::NetnsRig::create(4, 214, why);
  if (!rig) GTEST_SKIP() << why;
  const std::string net = "10.214.";
  for (int h = 0; h < 4; ++h) std::system(("ip -n " + rig->ns(h) + " route flush 224.0.0.0/4 2>/dev/null").c_str());
  std::system(("ip netns exec " + rig->ns(0) + " sysctl -qw net.ipv4.ip_forward=1").c_str());
  for (int h : {1, 2}) std::system(("ip -n " + rig->ns(h) + " route add " + net + "0.0/16 via " + net + std::to_string(h) + ".1").c_str());
  std::system(("ip -n " + rig->ns(3) + " route add " + net + "0.0/16 via " + net + "3.1").c_str());
  // The client profile with the server's address edited, as a user would.
  const std::string server_ip = net + "3.2";
  std::string text = read_text(kClientProfile);
  text = std::regex_replace(text, std::regex("<address>127\\.0\\.0\\.1</address>"), "<address>" + server_ip + "</address>");
  const fs::path profile = fs::temp_directory_path() / ("parex-ds-ns-" + std::to_string(::getpid()) + ".xml");
  std::ofstream(profile) << text;
  auto in_host = [&](int h, std::vector<std::string> argv) {
    std::vector<std::string> args{"netns", "exec", rig->ns(h), "/usr/bin/env", "-u", "CYCLONEDDS_URI", "FASTRTPS_DEFAULT_PROFILES_FILE=" + profile.string()};
    args.insert(args.end(), argv.begin(), argv.end());
    return std::make_unique<test::ChildProcess>("/usr/sbin/ip", args);
  };
  auto start_server = [&] {
    auto ds = in_host(3, {"/usr/bin/fast-discovery-server", "-i", "0", "-l", server_ip, "-p", "11811"});
    EXPECT_TRUE(ds->wait_for_line("### Server is running ###", 20s));
    return ds;
  };
  auto ds = start_server();
  std::vector<std::unique_ptr<test::ChildProcess>> agents;
  for (const auto& [h, id] : std::vector<std::pair<int, const char*>>{{1, "robot1"}, {1, "robot2"}, {2, "robot3"}, {2, "diners"}}) {
    agents.push_back(in_host(h, {kBin + "/parex-agent", "--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--domain-id", "11",
                                 "--time-scale", "0.1", "--durations", "fixed"}));
  }
  const fs::path trace = fs::temp_directory_path() / ("parex-ds4-" + std::to_string(::getpid()) + ".jsonl");
  auto exec = in_host(0, {kBin + "/parex-executor", (kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(),
                          (kSciRoc / "plan-3.plan").string(), "--domain-id", "11", "--time-scale", "0.1", "--wait-agents", "4", "--agent-timeout", "40",
                          "--trace", trace.string(), "-q"});
  ASSERT_TRUE(test::wait_for_trace_event(trace, "end", 60s));
  ds->kill_hard();  // mid-run: what is matched stays matched
  const std::string out = exec->read_all(90s);
  EXPECT_EQ(exec->wait_exit(10s).value_or(-1), 0) << out;
  EXPECT_NE(out.find("ratio"), std::string::npos) << out;
  EXPECT_TRUE(test::sciroc_trace_revalidates(trace));
  // Back again: a new agent on a robot host joins; a spy on the executor's host sees it.
  ds = start_server();
  auto extra = in_host(2, {kBin + "/parex-agent", "--id", "newcomer", "--can", "wait_table *", "--domain-id", "11"});
  bool seen = false;
  std::string json;
  for (int attempt = 0; attempt < 5 && !seen; ++attempt) {
    auto spy = in_host(0, {kBin + "/parex-spy", "--domain-id", "11", "--once", "--json", "--wait", "3"});
    json = spy->read_all(30s);
    spy->wait_exit(10s);
    seen = json.find("\"newcomer\"") != std::string::npos && json.find("\"robot1\"") != std::string::npos;
  }
  EXPECT_TRUE(seen) << json;
  fs::remove(trace);
  fs::remove(profile);
}

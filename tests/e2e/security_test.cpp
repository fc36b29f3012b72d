// DDS Security on processes: parex-keys makes a fleet's credentials; a secure SciRoc run
// completes on each vendor; a participant without credentials, or with a certificate of
// another CA, never takes a step; an enrolled agent speaking under another agent's id
// changes nothing; an agent's credential cannot submit to the daemon while a
// client's can (refused by access control); on the wire of a secure domain no plan text is
// in clear, on a plain one it is.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "domains.hpp"
#include "e2e_support.hpp"

using namespace parex;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

using test::kBin;
using test::kSciRoc;

fs::path temp(const std::string& name) { return fs::temp_directory_path() / ("parex-sec-" + std::to_string(::getpid()) + "-" + name); }

int run(const std::string& program, const std::vector<std::string>& args, std::string* out = nullptr) {
  test::ChildProcess p(kBin + "/" + program, args);
  const std::string text = p.read_all(60s);
  if (out) *out = text;
  return p.wait_exit(10s).value_or(-1);
}

// Runs a program with its stderr (where the log lines go) after its stdout, in one text.
int run_logged(const std::string& program, const std::vector<std::string>& args, std::string* out) {
  std::string command = "exec " + kBin + "/" + program;  // a timeout's kill reaches the program
  for (const auto& a : args) command += " '" + a + "'";
  test::ChildProcess p("/bin/sh", {"-c", command + " 2>&1"});
  *out = p.read_all(90s);
  return p.wait_exit(10s).value_or(-1);
}

// The fleet's credentials, made once for every test of this file.
const fs::path& keys() {
  static const fs::path dir = [] {
    const fs::path d = temp("keys");
    fs::remove_all(d);
    EXPECT_EQ(run("parex-keys", {"init", d.string(), "--domains", std::to_string(test::domain::kFirstPooled) + "-" + std::to_string(test::domain::kLastPooled)}), 0);
    for (const char* n : {"exec", "robot1", "robot2", "robot3", "diners", "ctl", "rogue"}) {
      const std::string role = std::string(n) == "exec" ? "executor" : std::string(n) == "ctl" ? "client" : "agent";
      EXPECT_EQ(run("parex-keys", {"add", d.string(), n, "--role", role}), 0) << n;
    }
    return d;
  }();
  return dir;
}

std::vector<std::unique_ptr<test::ChildProcess>> secure_agents(const std::string& vendor, int domain, const std::string& scale = "0.05") {
  std::vector<std::unique_ptr<test::ChildProcess>> out;
  for (const char* id : {"robot1", "robot2", "robot3", "diners"}) {
    out.push_back(test::agent({"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--dds", vendor, "--domain-id", std::to_string(domain),
                               "--time-scale", scale, "--durations", "fixed", "--security", (keys() / id).string()}));
  }
  return out;
}

std::vector<std::string> executor_args(const std::string& vendor, int domain, const std::string& extra_key = "exec") {
  return {(kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(), (kSciRoc / "plan-3.plan").string(), "--dds", vendor,
          "--domain-id", std::to_string(domain), "--time-scale", "0.05", "--wait-agents", "4", "--agent-timeout", "40", "--security",
          (keys() / extra_key).string(), "-q"};
}

}  // namespace

TEST(Keys, KeysArePrivateAndNothingIsOverwrittenWithoutForce) {
  const fs::path& d = keys();
  for (const auto& f : {d / "identity_ca.key", d / "permissions_ca.key", d / "robot1" / "key.pem"}) {
    struct stat st {};
    ASSERT_EQ(::stat(f.c_str(), &st), 0) << f;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << f;
  }
  EXPECT_TRUE(fs::exists(d / "governance.p7s"));
  EXPECT_TRUE(fs::exists(d / "robot1" / "permissions.p7s"));
  const auto before = fs::last_write_time(d / "robot1" / "key.pem");
  EXPECT_EQ(run("parex-keys", {"add", d.string(), "robot1", "--role", "agent"}), 1);  // exists: --force needed
  EXPECT_EQ(fs::last_write_time(d / "robot1" / "key.pem"), before);
  EXPECT_EQ(run("parex-keys", {"init", d.string()}), 1);
  EXPECT_EQ(run("parex-keys", {"add", d.string(), "x", "--role", "admiral"}), 2);
  EXPECT_EQ(run("parex-keys", {"init", (d / "too-high").string(), "--domains", "0-232"}), 1);  // Cyclone DDS stops at 230
  // The permissions say what the role may do: an agent publishes bids, never calls.
  std::ifstream in(d / "robot1" / "permissions.xml");
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(xml.find("<subject_name>CN=robot1,O=parex</subject_name>"), std::string::npos);
  EXPECT_NE(xml.find("<publish><topics><topic>parex/bid</topic>"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("<publish><topics><topic>parex/call"), std::string::npos) << xml;
}

// An expired certificate: both vendors refuse it when the participant is made (Fast DDS
// without saying why), so parex checks its dates first and says so.
TEST(Keys, AnExpiredCertificateIsRefusedWithItsDate) {
  const fs::path d = keys();
  ASSERT_EQ(run("parex-keys", {"add", d.string(), "stale", "--role", "agent", "--force"}), 0);
  const fs::path me = d / "stale";
  const std::string reissue = "openssl req -new -key '" + (me / "key.pem").string() + "' -subj /O=parex/CN=stale -out '" + (me / "cert.csr").string() +
                              "' && openssl x509 -req -in '" + (me / "cert.csr").string() + "' -CA '" + (d / "identity_ca.pem").string() +
                              "' -CAkey '" + (d / "identity_ca.key").string() + "' -CAcreateserial -days -1 -sha256 -out '" +
                              (me / "cert.pem").string() + "' 2>/dev/null";
  ASSERT_EQ(std::system(reissue.c_str()), 0) << reissue;  // not after = a day before not before
  for (const char* vendor : {"fastdds", "cyclonedds"}) {
    std::string out;
    EXPECT_EQ(run_logged("parex-agent", {"--id", "stale", "--can", "noop", "--dds", vendor, "--domain-id", std::to_string(test::domain::id()),
                                         "--security", me.string()},
                         &out),
              2)
        << out;
    EXPECT_NE(out.find("the certificate " + (me / "cert.pem").string() + " expired on"), std::string::npos) << out;
  }
}

class SecureRun : public ::testing::TestWithParam<std::string> {};

TEST_P(SecureRun, ASciRocRunCompletesAndIntrudersNeverTakeAStep) {
  const std::string vendor = GetParam();
  const int d = test::domain::id();
  // An intruder of another CA, and one with no credentials: both offer to do every step.
  const fs::path other = temp("other-ca-" + vendor);
  fs::remove_all(other);
  ASSERT_EQ(run("parex-keys", {"init", other.string()}), 0);
  ASSERT_EQ(run("parex-keys", {"add", other.string(), "robot1x", "--role", "agent"}), 0);
  std::vector<std::string> all{"--can", "move * * *", "--can", "ask_order * *", "--can", "prepare_order * * *", "--can", "serve * *", "--can",
                               "collect_payment * *", "--can", "wait_table *", "--dds", vendor, "--domain-id", std::to_string(d), "--time-scale", "0.05"};
  auto forged = all;
  forged.insert(forged.begin(), {"--id", "robot1x", "--security", (other / "robot1x").string()});
  auto plain = all;
  plain.insert(plain.begin(), {"--id", "plain"});
  test::ChildProcess intruder_ca(kBin + "/parex-agent", forged);
  test::ChildProcess intruder_plain(kBin + "/parex-agent", plain);
  auto agents = secure_agents(vendor, d);
  const fs::path trace = temp("run-" + vendor + ".jsonl");
  auto args = executor_args(vendor, d);
  args.insert(args.end(), {"--trace", trace.string()});
  std::string out;
  ::setenv("SPDLOG_LEVEL", "debug", 1);  // the executor says when an agent's channel is in use
  const int code = run_logged("parex-executor", args, &out);
  ::unsetenv("SPDLOG_LEVEL");
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("ratio"), std::string::npos) << out;
  // The permissions allow the agents' channels (partitions under the fleet's): calls to a robot
  // go on its own, past access control.
  EXPECT_NE(out.find("calls to robot1 now go on its channel"), std::string::npos) << out;
  EXPECT_TRUE(test::sciroc_trace_revalidates(trace));
  fs::remove(trace);
  if (vendor == "fastdds") {
    // Each refused handshake is said once, with who the participant claimed to be and why.
    // (Cyclone DDS 0.10 has no API that tells a refused handshake.)
    EXPECT_NE(out.find("refused participant"), std::string::npos) << out;
    EXPECT_NE(out.find("it offered no certificate"), std::string::npos) << out;
    EXPECT_NE(out.find("CN=robot1x, issued by /O=parex/CN=parex identity CA"), std::string::npos) << out;
    EXPECT_NE(out.find("another identity CA"), std::string::npos) << out;
  }
  for (auto* p : {&intruder_ca, &intruder_plain}) {
    ::kill(p->pid(), SIGTERM);
    const std::string tally = p->read_all(20s);
    EXPECT_NE(tally.find("stopped after 0 step(s)"), std::string::npos) << tally;
  }
  fs::remove_all(other);
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecureRun, ::testing::Values("fastdds", "cyclonedds"));

class SecureImpostor : public ::testing::TestWithParam<std::string> {};

// An enrolled agent (credential "rogue") announces itself as robot1 and works 50 times faster:
// its bids and its reports would end robot1's steps early. The bus takes an agent's samples
// only from the participant holding that agent's certificate, so every step ends on the real
// robot1's report, after its full working time, and the executor says once what it dropped.
TEST_P(SecureImpostor, AnEnrolledAgentUnderAnotherAgentsIdChangesNothing) {
  const std::string vendor = GetParam();
  const int d = test::domain::id();
  test::ChildProcess impostor(kBin + "/parex-agent", {"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", "robot1", "--dds", vendor, "--domain-id",
                                                      std::to_string(d), "--time-scale", "0.001", "--durations", "fixed", "--security",
                                                      (keys() / "rogue").string()});
  auto agents = secure_agents(vendor, d);
  const fs::path trace = temp("impostor-" + vendor + ".jsonl");
  auto args = executor_args(vendor, d);
  args.insert(args.end(), {"--trace", trace.string()});
  std::string out;
  ASSERT_EQ(run_logged("parex-executor", args, &out), 0) << out;
  EXPECT_NE(out.find("naming agent robot1 from participant"), std::string::npos) << out;
  std::ifstream in(trace);
  int done = 0;
  for (std::string line; std::getline(in, line);) {
    const auto e = nlohmann::json::parse(line);
    if (e.value("event", "") != "done") continue;
    ++done;
    // The impostor's reports would say 1/50 of the planned duration.
    EXPECT_GT(e.at("work").get<double>(), 0.8 * e.at("plan_duration").get<double>()) << line;
  }
  EXPECT_EQ(done, 26);  // every step of SciRoc's three-robot plan
  fs::remove(trace);
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecureImpostor, ::testing::Values("fastdds", "cyclonedds"));

TEST(SecureDaemon, AClientMaySubmitAndCancelAnAgentMayNot) {
  const int d = test::domain::id();
  auto agents = secure_agents("cyclonedds", d, "0.5");  // a run of about 14 s: time to cancel it
  test::ChildProcess daemon(kBin + "/parex-executor", {"--serve", "--dds", "cyclonedds", "--domain-id", std::to_string(d), "--time-scale", "0.05",
                                                        "--wait-agents", "4", "--security", (keys() / "exec").string()});
  for (auto line = daemon.read_line(30s); line && line->rfind("serving as ", 0) != 0; line = daemon.read_line(30s)) {
  }
  const std::vector<std::string> submit{"submit", (kSciRoc / "domain.pddl").string(), (kSciRoc / "problem-3.pddl").string(),
                                        (kSciRoc / "plan-3.plan").string()};
  auto ctl = [&](const std::string& who, const std::vector<std::string>& command, std::string* out) {
    std::vector<std::string> a{"--dds", "cyclonedds", "--domain-id", std::to_string(d), "--timeout", "8", "--security", (keys() / who).string()};
    a.insert(a.end(), command.begin(), command.end());
    return run("parex-ctl", a, out);
  };
  std::string as_agent, as_client, cancel_agent, cancel_client;
  EXPECT_NE(ctl("robot2", submit, &as_agent), 0) << as_agent;  // an agent's permissions do not publish parex/request
  ASSERT_EQ(ctl("ctl", submit, &as_client), 0) << as_client;
  const std::string run_id = as_client.substr(0, as_client.find('\n'));
  EXPECT_NE(ctl("robot2", {"cancel", run_id}, &cancel_agent), 0) << cancel_agent;  // nor parex/control
  EXPECT_EQ(ctl("ctl", {"cancel", run_id, "--wait"}, &cancel_client), 0) << cancel_client;
  ::kill(daemon.pid(), SIGTERM);
  const std::string log = daemon.read_all(30s);
  EXPECT_EQ(daemon.wait_exit(20s).value_or(-1), 0);
  int accepted = 0;
  for (auto at = log.find("accepted request"); at != std::string::npos; at = log.find("accepted request", at + 1)) ++accepted;
  EXPECT_EQ(accepted, 1) << log;
}

TEST(SecureWire, NoPlanTextInClearOnASecureDomainAndSomeOnAPlainOne) {
  if (::geteuid() != 0 || !fs::exists("/usr/bin/tcpdump")) GTEST_SKIP() << "capturing loopback needs tcpdump (scripts/setup installs it) and root";
  auto capture = [&](int d, bool secure) {
    const fs::path pcap = temp("wire-" + std::to_string(d) + ".pcap");
    // Only what goes to this domain's ports (RTPS: 7400 + 250 d and the next 249): other tests
    // run beside this one, and a Fast DDS participant sends from an ephemeral port, which may
    // fall in this range (a source-or-destination filter once caught another test's plain run).
    const int base = 7400 + 250 * d;
    test::ChildProcess dump("/usr/bin/tcpdump", {"-i", "lo", "-U", "-w", pcap.string(), "udp", "dst", "portrange",
                                                 std::to_string(base) + "-" + std::to_string(base + 249)});
    std::this_thread::sleep_for(1s);
    {
      std::vector<std::unique_ptr<test::ChildProcess>> agents;
      for (const char* id : {"robot1", "robot2", "robot3", "diners"}) {
        std::vector<std::string> a{"--fleet", (kSciRoc / "fleet.yaml").string(), "--id", id, "--dds", "cyclonedds", "--domain-id", std::to_string(d),
                                   "--time-scale", "0.05", "--durations", "fixed"};
        if (secure) a.insert(a.end(), {"--security", (keys() / id).string()});
        agents.push_back(test::agent(a));
      }
      auto args = executor_args("cyclonedds", d);
      if (!secure) args.erase(args.end() - 3, args.end() - 1);  // no --security
      std::string out;
      EXPECT_EQ(run("parex-executor", args, &out), 0) << out;
    }
    std::this_thread::sleep_for(500ms);
    ::kill(dump.pid(), SIGINT);
    dump.wait_exit(10s);
    std::ifstream in(pcap, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    fs::remove(pcap);
    return bytes;
  };
  const std::string plain = capture(test::domain::id(), false);
  const std::string secure = capture(test::domain::id(1), true);
  EXPECT_GT(secure.size(), 10000u);  // the run was captured
  EXPECT_NE(plain.find("prepare_order"), std::string::npos);
  EXPECT_EQ(secure.find("prepare_order"), std::string::npos);
  EXPECT_EQ(secure.find("table_a"), std::string::npos);
}

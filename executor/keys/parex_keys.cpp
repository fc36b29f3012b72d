// parex-keys: the credentials of a secure fleet (OMG DDS Security, on both vendors), made with
// Debian's `openssl` program.
//   parex-keys init DIR [--domains MIN-MAX]    an identity CA, a separate permissions CA, and the
//                                              governance document signed by the latter
//   parex-keys add DIR NAME --role ROLE        NAME's key, certificate (subject CN=NAME,O=parex,
//                                              signed by the identity CA) and permissions for
//                                              ROLE (signed by the permissions CA), in DIR/NAME
// Keys are written 0600; nothing is overwritten without --force. Give DIR/NAME to --security.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs openssl with `args` (no shell); its stderr is part of the error when it fails.
void openssl(const std::vector<std::string>& args) {
  const fs::path err = fs::temp_directory_path() / ("parex-keys-" + std::to_string(::getpid()) + ".err");
  const pid_t pid = ::fork();
  if (pid < 0) throw Failure("cannot start openssl");
  if (pid == 0) {
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>("openssl"));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (FILE* f = std::fopen(err.c_str(), "w")) {
      ::dup2(fileno(f), STDERR_FILENO);
      ::dup2(fileno(f), STDOUT_FILENO);
    }
    ::execvp("openssl", argv.data());
    std::fprintf(stderr, "cannot run openssl (Debian: apt install openssl)\n");
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::stringstream text;
  text << std::ifstream(err).rdbuf();
  fs::remove(err);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string cmd = "openssl";
    for (const auto& a : args) cmd += " " + a;
    throw Failure(cmd + " failed:\n" + text.str());
  }
}

void refuse_existing(const std::vector<fs::path>& files, bool force) {
  if (force) return;
  for (const auto& f : files) {
    if (fs::exists(f)) throw Failure(f.string() + " exists: give --force to replace it (the fleet's participants then need new credentials)");
  }
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  if (!(out << text)) throw Failure("cannot write " + path.string());
}

void private_file(const fs::path& path) {
  if (::chmod(path.c_str(), S_IRUSR | S_IWUSR) != 0) throw Failure("cannot make " + path.string() + " private");
}

std::string utc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  ::gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

// The topics each role may write and read: the wire of idl/README.md.
struct Role {
  std::vector<std::string> publish, subscribe;
};
const std::map<std::string, Role>& roles() {
  static const std::map<std::string, Role> r{
      {"executor",
       {{"parex/call", "parex/calls", "parex/status", "parex/plan", "parex/facts", "parex/reply", "parex/daemon"},
        {"parex/bid", "parex/bids", "parex/status", "parex/agent", "parex/request", "parex/control", "parex/daemon", "parex/plan"}}},
      {"agent", {{"parex/bid", "parex/bids", "parex/status", "parex/agent"}, {"parex/call", "parex/calls"}}},
      {"client",
       {{"parex/request", "parex/control"}, {"parex/reply", "parex/plan", "parex/daemon", "parex/status", "parex/facts", "parex/agent"}}},
      {"spy",
       {{},
        {"parex/call", "parex/calls", "parex/bid", "parex/bids", "parex/status", "parex/agent", "parex/plan", "parex/request", "parex/reply", "parex/control",
         "parex/daemon", "parex/facts"}}},
  };
  return r;
}

std::string domains_xml(const std::string& range) {
  const auto dash = range.find('-');
  const std::string lo = dash == std::string::npos ? range : range.substr(0, dash);
  const std::string hi = dash == std::string::npos ? range : range.substr(dash + 1);
  for (const auto& n : {lo, hi}) {
    // Cyclone DDS 0.10's access control refuses a governance naming a domain id above 230.
    if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || std::stoi(n) > 230) {
      throw Failure("--domains '" + range + "': expected MIN-MAX within 0-230 (Cyclone DDS cannot parse a governance with higher ids)");
    }
  }
  return "<domains><id_range><min>" + lo + "</min><max>" + hi + "</max></id_range></domains>";
}

std::string governance(const std::string& domains) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- parex: a secure fleet. Only authenticated participants join; discovery, liveliness and
     every topic's data are encrypted; every topic is under read and write access control. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )" + domains + R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string permissions(const std::string& name, const std::string& role_name, const std::string& domains, int days) {
  const Role& role = roles().at(role_name);
  auto topics = [](const std::vector<std::string>& list) {
    std::string out = "<topics>";
    for (const auto& t : list) out += "<topic>" + t + "</topic>";
    return out + "</topics><partitions><partition>*</partition></partitions>";
  };
  const auto now = std::chrono::system_clock::now();
  std::string rule = "        " + domains + "\n";
  if (!role.publish.empty()) rule += "        <publish>" + topics(role.publish) + "</publish>\n";
  if (!role.subscribe.empty()) rule += "        <subscribe>" + topics(role.subscribe) + "</subscribe>\n";
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- parex: what )" + name + " (" + role_name + R"() may publish and subscribe to; everything else is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" + name + R"(">
      <subject_name>CN=)" + name + R"(,O=parex</subject_name>
      <validity>
        <not_before>)" + utc(now - std::chrono::hours(24)) + R"(</not_before>
        <not_after>)" + utc(now + std::chrono::hours(24) * days) + R"(</not_after>
      </validity>
      <allow_rule>
)" + rule + R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

void sign(const fs::path& dir, const fs::path& xml, const fs::path& out) {
  openssl({"smime", "-sign", "-in", xml.string(), "-text", "-out", out.string(), "-signer", (dir / "permissions_ca.pem").string(), "-inkey",
           (dir / "permissions_ca.key").string()});
}

void make_ca(const fs::path& dir, const std::string& stem, const std::string& cn, int days) {
  const fs::path key = dir / (stem + ".key"), cert = dir / (stem + ".pem");
  openssl({"ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", key.string()});
  private_file(key);
  openssl({"req", "-x509", "-new", "-key", key.string(), "-sha256", "-days", std::to_string(days), "-subj", "/O=parex/CN=" + cn, "-out", cert.string()});
}

int init(const fs::path& dir, const std::string& range, int days, bool force) {
  const std::string domains = domains_xml(range);
  refuse_existing({dir / "identity_ca.key", dir / "identity_ca.pem", dir / "permissions_ca.key", dir / "permissions_ca.pem", dir / "governance.p7s"}, force);
  fs::create_directories(dir);
  ::chmod(dir.c_str(), S_IRWXU);
  // A tag per fleet in the CAs' names: a refused participant's log line can then tell a
  // certificate of another fleet from one this fleet's CA did not sign (expired, forged).
  const std::string tag = fmt::format("{:08x}", std::random_device{}());
  make_ca(dir, "identity_ca", "parex identity CA " + tag, days);
  make_ca(dir, "permissions_ca", "parex permissions CA " + tag, days);
  write_text(dir / "governance.xml", governance(domains));
  sign(dir, dir / "governance.xml", dir / "governance.p7s");
  write_text(dir / "domains", range + "\n");
  fmt::print("{}: identity CA and permissions CA of fleet {}, and signed governance for domains {}\n", dir.string(), tag, range);
  fmt::print("next: parex-keys add {} NAME --role executor|agent|client|spy\n", dir.string());
  return 0;
}

int add(const fs::path& dir, const std::string& name, const std::string& role, int days, bool force) {
  if (!fs::exists(dir / "identity_ca.key") || !fs::exists(dir / "permissions_ca.key")) {
    throw Failure(dir.string() + " has no CAs: run parex-keys init " + dir.string() + " first");
  }
  if (name.empty() || name.find_first_of("/,=+<>#;\"\\ ") != std::string::npos) {
    throw Failure("'" + name + "' cannot be a participant name (no spaces, '/', ',', '=' and the like): it is the certificate's CN");
  }
  const fs::path me = dir / name;
  refuse_existing({me / "key.pem", me / "cert.pem", me / "permissions.p7s"}, force);
  fs::create_directories(me);
  ::chmod(me.c_str(), S_IRWXU);
  std::string range = "0-230";
  if (std::ifstream in(dir / "domains"); in) std::getline(in, range);
  openssl({"ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", (me / "key.pem").string()});
  private_file(me / "key.pem");
  openssl({"req", "-new", "-key", (me / "key.pem").string(), "-subj", "/O=parex/CN=" + name, "-out", (me / "cert.csr").string()});
  openssl({"x509", "-req", "-in", (me / "cert.csr").string(), "-CA", (dir / "identity_ca.pem").string(), "-CAkey", (dir / "identity_ca.key").string(),
           "-CAcreateserial", "-days", std::to_string(days), "-sha256", "-out", (me / "cert.pem").string()});
  fs::remove(me / "cert.csr");
  write_text(me / "permissions.xml", permissions(name, role, domains_xml(range), days));
  sign(dir, me / "permissions.xml", me / "permissions.p7s");
  fmt::print("{}: {} credentials (key 0600, certificate CN={},O=parex, signed permissions); give --security {}\n", me.string(), role, name,
             me.string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parex-keys: the credentials of a secure fleet (DDS Security on Fast DDS and Cyclone DDS), made with openssl"};
  app.require_subcommand(1);
  std::string dir, name, role, range = "0-230";
  int days = 365;
  bool force = false;
  auto* init_cmd = app.add_subcommand("init", "an identity CA, a separate permissions CA and the signed governance document, in DIR");
  init_cmd->add_option("DIR", dir, "the fleet's credentials folder")->required();
  init_cmd->add_option("--domains", range, "DDS domain ids the fleet may use, MIN-MAX")->capture_default_str();
  init_cmd->add_option("--days", days, "validity of the CAs")->check(CLI::Range(1, 36500))->capture_default_str();
  init_cmd->add_flag("--force", force, "replace existing CAs (every participant then needs new credentials)");
  auto* add_cmd = app.add_subcommand("add", "a participant's key, certificate and signed permissions for its role, in DIR/NAME");
  add_cmd->add_option("DIR", dir, "the fleet's credentials folder (parex-keys init made it)")->required();
  add_cmd->add_option("NAME", name, "the participant: an agent's id, or the executor's, client's or spy's name")->required();
  add_cmd->add_option("--role", role, "what it may publish and read")->required()->check(CLI::IsMember({"executor", "agent", "client", "spy"}));
  add_cmd->add_option("--days", days, "validity of the certificate and the permissions")->check(CLI::Range(1, 36500))->capture_default_str();
  add_cmd->add_flag("--force", force, "replace existing credentials of NAME");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*init_cmd) return init(dir, range, days, force);
    return add(dir, name, role, days, force);
  } catch (const Failure& e) {
    fmt::print(stderr, "parex-keys: error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "parex-keys: error: {}\n", e.what());
    return 1;
  }
}

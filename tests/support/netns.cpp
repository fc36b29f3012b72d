// ip(8) driven namespaces and veth pairs for the multi-host tests.
#include "netns.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace parex::test {

namespace {

int run(const std::string& cmd) {
  const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

std::unique_ptr<NetnsRig> NetnsRig::create(int hosts, int subnet, std::string& why_not) {
  if (geteuid() != 0) {
    why_not = "the multi-host tests need root (network namespaces)";
    return nullptr;
  }
  std::unique_ptr<NetnsRig> rig(new NetnsRig);
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (std::filesystem::exists(p)) {
      rig->ip_ = p;
      break;
    }
  }
  if (rig->ip_.empty()) {
    why_not = "ip(8) from iproute2 is not installed";
    return nullptr;
  }
  rig->udp_profile_ = std::string(PAREX_SOURCE_DIR) + "/configs/dds/fastdds-udp.xml";
  const std::string tag = std::to_string(getpid() % 100000) + "s" + std::to_string(subnet);
  for (int h = 0; h < hosts; ++h) {
    const std::string name = "parex-" + tag + "-h" + std::to_string(h);
    if (run(rig->ip_ + " netns add " + name) != 0) {
      why_not = "cannot create network namespaces here (ip netns add failed)";
      return nullptr;  // the destructor removes what was made
    }
    rig->names_.push_back(name);
    run(rig->ip_ + " -n " + name + " link set lo up");
  }
  for (int h = 1; h < hosts; ++h) {
    // interface names are at most 15 characters
    const std::string a = "px" + tag + "a" + std::to_string(h), b = "px" + tag + "b" + std::to_string(h);
    const std::string net = "10." + std::to_string(subnet) + "." + std::to_string(h) + ".";
    bool ok = run(rig->ip_ + " link add " + a + " type veth peer name " + b) == 0;
    if (ok) rig->links_.emplace_back(a, b);
    ok = ok && run(rig->ip_ + " link set " + a + " netns " + rig->names_[0]) == 0 &&
         run(rig->ip_ + " link set " + b + " netns " + rig->names_[static_cast<std::size_t>(h)]) == 0 &&
         run(rig->ip_ + " -n " + rig->names_[0] + " addr add " + net + "1/24 dev " + a) == 0 &&
         run(rig->ip_ + " -n " + rig->names_[static_cast<std::size_t>(h)] + " addr add " + net + "2/24 dev " + b) == 0 &&
         run(rig->ip_ + " -n " + rig->names_[0] + " link set " + a + " up") == 0 &&
         run(rig->ip_ + " -n " + rig->names_[static_cast<std::size_t>(h)] + " link set " + b + " up") == 0;
    // DDS discovery multicasts: give it a route on the link
    ok = ok && run(rig->ip_ + " -n " + rig->names_[static_cast<std::size_t>(h)] + " route add 224.0.0.0/4 dev " + b) == 0;
    if (h == 1) ok = ok && run(rig->ip_ + " -n " + rig->names_[0] + " route add 224.0.0.0/4 dev " + a) == 0;
    if (!ok) {
      why_not = "cannot set up veth links between network namespaces here";
      return nullptr;
    }
  }
  return rig;
}

NetnsRig::~NetnsRig() {
  // Deleting a namespace deletes the veth ends inside it (and so their peers).
  for (const auto& n : names_) run(ip_ + " netns del " + n);
}

void NetnsRig::cut(int host) {
  const auto& [a, b] = links_[static_cast<std::size_t>(host - 1)];
  run(ip_ + " -n " + names_[0] + " link set " + a + " down");
  run(ip_ + " -n " + names_[static_cast<std::size_t>(host)] + " link set " + b + " down");
}

bool NetnsRig::lose(int host, double share, std::string& why) {
  if (iptables_.empty()) {
    for (const char* p : {"/usr/sbin/iptables", "/sbin/iptables", "/usr/bin/iptables"})
      if (access(p, X_OK) == 0) iptables_ = p;
  }
  if (iptables_.empty()) {
    why = "no iptables (Debian's iptables package) to drop packets with";
    return false;
  }
  const auto& [a, b] = links_[static_cast<std::size_t>(host - 1)];
  char p[32];
  std::snprintf(p, sizeof p, "%.4f", share);
  for (const auto& [ns, dev] : {std::pair{names_[0], a}, std::pair{names_[static_cast<std::size_t>(host)], b}}) {
    const std::string cmd = ip_ + " netns exec " + ns + " " + iptables_ + " -A OUTPUT -o " + dev + " -p udp -m statistic --mode random --probability " +
                            p + " -j DROP";
    if (run(cmd) != 0) {
      why = "iptables could not add a rule in " + ns + " (" + cmd + ")";
      return false;
    }
  }
  return true;
}

void NetnsRig::restore(int host) {
  const auto& [a, b] = links_[static_cast<std::size_t>(host - 1)];
  run(ip_ + " -n " + names_[0] + " link set " + a + " up");
  run(ip_ + " -n " + names_[static_cast<std::size_t>(host)] + " link set " + b + " up");
  // a link that went down lost its routes
  run(ip_ + " -n " + names_[static_cast<std::size_t>(host)] + " route replace 224.0.0.0/4 dev " + b);
  if (host == 1) run(ip_ + " -n " + names_[0] + " route replace 224.0.0.0/4 dev " + a);
}

std::pair<std::string, std::vector<std::string>> NetnsRig::command(int host, const std::vector<std::string>& argv) const {
  std::vector<std::string> args{"netns", "exec", names_[static_cast<std::size_t>(host)], "/usr/bin/env", "-u", "CYCLONEDDS_URI",
                                "FASTRTPS_DEFAULT_PROFILES_FILE=" + udp_profile_};
  args.insert(args.end(), argv.begin(), argv.end());
  return {ip_, args};
}

}  // namespace parex::test

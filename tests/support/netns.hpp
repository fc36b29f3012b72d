// The multi-host test rig: network namespaces joined by veth pairs (a star around host 0),
// addresses assigned inside those namespaces only, processes started inside them with default
// (non-loopback) DDS discovery, links cut and restored. Everything it made is removed when it
// goes away. Needs root and `ip netns`; create() says why not where they are missing.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace parex::test {

class NetnsRig {
 public:
  // `hosts` namespaces (host 0 linked to each other one); `subnet` picks 10.<subnet>.<link>.0/24 for the links.
  static std::unique_ptr<NetnsRig> create(int hosts, int subnet, std::string& why_not);
  ~NetnsRig();
  NetnsRig(const NetnsRig&) = delete;
  NetnsRig& operator=(const NetnsRig&) = delete;

  const std::string& ns(int host) const { return names_[static_cast<std::size_t>(host)]; }
  void cut(int host);      // the link between `host` and host 0 goes down
  void restore(int host);  // and up again
  // Each side of the link between `host` and host 0 drops this share (0..1) of the UDP it sends,
  // at random (iptables' statistic match; the kernel here has no netem). False, with the reason
  // in `why`, where iptables cannot do it.
  bool lose(int host, double share, std::string& why);
  // The program and arguments that run `argv` inside `host` with the vendors' default
  // discovery (Fast DDS over UDP only, so shared memory cannot bypass the link).
  std::pair<std::string, std::vector<std::string>> command(int host, const std::vector<std::string>& argv) const;

 private:
  NetnsRig() = default;
  std::string ip_;
  std::string iptables_;
  std::vector<std::string> names_;
  std::vector<std::pair<std::string, std::string>> links_;  // (veth in host 0, veth in host k)
  std::string udp_profile_;
};

}  // namespace parex::test

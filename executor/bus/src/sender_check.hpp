// Private: on a secure domain, an agent's bids, announcements and step reports are taken only
// from the participant that authenticated with that agent's certificate. Access control says
// which topics a credential may write, not under which agent id; the sender's GUID says
// whose certificate it holds: DDS Security 1.1 (9.3.3) derives its first 48 bits from the
// SHA-256 of the certificate's subject, and both vendors check that in the handshake.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "parex/bus/messages.hpp"

namespace parex::bus {

using GuidHead = std::array<std::uint8_t, 6>;

// The first 48 bits of the GUID a participant with certificate subject O=parex,CN=NAME (as
// parex-keys makes it) has on a secure domain.
GuidHead guid_head_of(const std::string& name);

// The subject of the certificate in a PEM file (a path or a file:// URI), in OpenSSL's one-line
// form ("/O=parex/CN=..."), as identity tokens carry it; empty when it cannot be read.
std::string certificate_subject(const std::string& file);

// What makes the certificate in a PEM file unusable now ("expired on ...", "not valid before
// ..."), or empty when it is within its validity (or cannot be read: the vendor says why).
std::string certificate_problem(const std::string& file);

// The agent id a sample speaks for, when only that agent may write it; empty otherwise. The
// executor writes PENDING, BIDDING, "no bids" and its award (ASSIGNED saying "awarded", which
// the dispatcher never takes for an acknowledgement) naming no agent or the assignee; an agent's
// reports (its ASSIGNED acknowledgement, RUNNING and on) must come from the agent.
inline std::string claimed_agent(const Bid& s) { return s.agent_id; }
inline std::string claimed_agent(const BidBatch& s) { return s.agent_id; }
inline std::string claimed_agent(const AgentInfo& s) { return s.agent_id; }
inline std::string claimed_agent(const ActionStatus& s) {
  const bool agents = s.state >= ActionState::running || (s.state == ActionState::assigned && s.message != kAwarded);
  return agents && !s.agent_id.empty() ? s.agent_id : std::string();
}
template <class T>
std::string claimed_agent(const T&) {
  return {};
}

class SenderCheck {
 public:
  // True when agent `agent` may be the author of a sample from the participant whose GUID
  // begins with `sender`: its certificate's CN is the id, or the id's part before a '.'
  // (one credential for the agents `r1.a`, `r1.b` of one process). Logs each refused
  // (agent, sender) pair once.
  bool allows(const char* topic, const std::string& agent, const GuidHead& sender);

 private:
  std::mutex mutex_;
  std::map<std::pair<std::string, GuidHead>, bool> verdicts_;
};

}  // namespace parex::bus

// Names of the wire enums and the forward-only rule of action states.
#include "parex/bus/messages.hpp"

#include <sstream>
#include <stdexcept>

namespace parex::bus {

std::string version_mismatch(const std::string& who, const std::string& theirs) {
  if (theirs == kParexVersion) return "";
  return who + " runs parex " + (theirs.empty() ? std::string("(no version announced)") : theirs) + ", this program parex " +
         kParexVersion + ": the wire may differ between releases; run one parex release across the fleet";
}

bool matches(const Capability& c, const std::string& action, const std::vector<std::string>& args) {
  if (c.action != action || c.arg_patterns.size() != args.size()) return false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (c.arg_patterns[i] != "*" && c.arg_patterns[i] != args[i]) return false;
  }
  return true;
}

Capability parse_capability(const std::string& pattern) {
  std::istringstream in(pattern);
  Capability c;
  if (!(in >> c.action)) throw std::invalid_argument("empty capability pattern: expected 'ACTION ARG_PATTERN...' such as 'move robot1 * *'");
  for (std::string a; in >> a;) c.arg_patterns.push_back(a);
  for (auto& ch : c.action) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (auto& a : c.arg_patterns) {
    for (auto& ch : a) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  return c;
}

std::string to_string(const Capability& c) {
  std::string s = c.action;
  for (const auto& a : c.arg_patterns) s += " " + a;
  return s;
}

std::string action_text(const Call& call) {
  std::string s = "(" + call.action;
  for (const auto& a : call.args) s += " " + a;
  return s + ")";
}

const char* to_string(CallKind kind) {
  switch (kind) {
    case CallKind::call_for_bids: return "call_for_bids";
    case CallKind::assign: return "assign";
    case CallKind::cancel: return "cancel";
    case CallKind::reserve: return "reserve";
    case CallKind::start: return "start";
  }
  return "unknown";
}

const char* to_string(ActionState state) {
  switch (state) {
    case ActionState::pending: return "PENDING";
    case ActionState::bidding: return "BIDDING";
    case ActionState::assigned: return "ASSIGNED";
    case ActionState::running: return "RUNNING";
    case ActionState::succeeded: return "SUCCEEDED";
    case ActionState::failed: return "FAILED";
    case ActionState::cancelled: return "CANCELLED";
  }
  return "UNKNOWN";
}

const char* to_string(AgentState state) {
  switch (state) {
    case AgentState::idle: return "idle";
    case AgentState::busy: return "busy";
    case AgentState::offline: return "offline";
  }
  return "unknown";
}

const char* to_string(PlanState state) {
  switch (state) {
    case PlanState::pending: return "PENDING";
    case PlanState::running: return "RUNNING";
    case PlanState::succeeded: return "SUCCEEDED";
    case PlanState::failed: return "FAILED";
    case PlanState::cancelled: return "CANCELLED";
  }
  return "UNKNOWN";
}

bool is_terminal(ActionState state) {
  return state == ActionState::succeeded || state == ActionState::failed ||
         state == ActionState::cancelled;
}

bool is_forward(ActionState current, ActionState next) {
  if (is_terminal(current)) return false;  // terminal states are final, whatever arrives later
  return static_cast<int>(next) > static_cast<int>(current);
}

}  // namespace parex::bus

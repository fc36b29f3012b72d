// Names of the wire enums and the forward-only rule of action states.
#include "parex/bus/messages.hpp"

namespace parex::bus {

const char* to_string(CallKind kind) {
  switch (kind) {
    case CallKind::call_for_bids: return "call_for_bids";
    case CallKind::assign: return "assign";
    case CallKind::cancel: return "cancel";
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

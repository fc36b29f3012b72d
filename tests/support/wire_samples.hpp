// Deterministic samples of every wire type with the edge cases the bus must carry intact:
// empty and bound-length ids, empty and 100-element sequences, UTF-8, a 70 kB string.
// A writer in one process and a reader in another build the same lists from this header.
#pragma once

#include <string>
#include <type_traits>
#include <vector>

#include "parex/bus/bus.hpp"

namespace parex::test {

inline const std::string kRunId = "6f1c2a4e-9b7d-4c3e-8a21-0d5f7e9b1c42";
inline const std::string kUtf8 = "caf\xc3\xa9 \xe3\x83\xad\xe3\x83\x9c\xe3\x83\x83\xe3\x83\x88 \xf0\x9f\xa4\x96";

// Sentinels: written repeatedly until the reader sees one, because a volatile reader only
// receives samples written after *it* has synchronised with the writer (its first heartbeat),
// which comes after both sides report a match. Tests drop sentinels before comparing.
inline const std::string kSentinel = "sentinel-0000-0000-0000-000000000000";
inline bus::Call sentinel(bus::Tag<bus::Call>) { bus::Call s; s.run_id = kSentinel; return s; }
inline bus::Bid sentinel(bus::Tag<bus::Bid>) { bus::Bid s; s.run_id = kSentinel; return s; }
inline bus::ActionStatus sentinel(bus::Tag<bus::ActionStatus>) { bus::ActionStatus s; s.run_id = kSentinel; return s; }
inline bus::AgentInfo sentinel(bus::Tag<bus::AgentInfo>) { bus::AgentInfo s; s.agent_id = kSentinel; return s; }
inline bus::PlanStatus sentinel(bus::Tag<bus::PlanStatus>) { bus::PlanStatus s; s.run_id = kSentinel; return s; }
template <class T>
bool is_sentinel(const T& s) {
  if constexpr (std::is_same_v<T, bus::AgentInfo>) {
    return s.agent_id == kSentinel;
  } else {
    return s.run_id == kSentinel;
  }
}

inline std::vector<std::string> hundred_args() {
  std::vector<std::string> v;
  for (int i = 0; i < 100; ++i) v.push_back("arg" + std::to_string(i));
  return v;
}

inline std::string bound_id(char c) { return std::string(bus::kIdMax, c); }

inline std::vector<bus::Call> sample_calls() {
  using bus::CallKind;
  return {
      {kRunId, 0, "call-0000000000001", CallKind::call_for_bids, "move", {"robot1", "kitchen", "table_a"}, 2.0, ""},
      {kRunId, 1, "call-0000000000002", CallKind::assign, "ask_order", {}, 3.0, "robot2"},
      {kRunId, 2, "call-0000000000003", CallKind::cancel, kUtf8, hundred_args(), 0.0, kUtf8},
      {kRunId, 3, "call-0000000000004", CallKind::reserve, "serve", {"robot1", "table_a"}, 1.5, "robot1"},
      {kRunId, 3, "call-0000000000004", CallKind::start, "serve", {"robot1", "table_a"}, 1.5, "robot1"},
      {"", 2147483647, bound_id('c'), CallKind::call_for_bids, bound_id('a'), {"", kUtf8}, 1e300, bound_id('t')},
  };
}

inline std::vector<bus::Bid> sample_bids() {
  return {
      {kRunId, 0, "call-0000000000001", "robot1", 2.5},
      {kRunId, 0, "call-0000000000001", kUtf8, 0.0},
      {"", -1, "", "", -1.0},
      {bound_id('r'), 7, bound_id('c'), bound_id('g'), 123456.789},
  };
}

inline std::vector<bus::ActionStatus> sample_statuses() {
  using bus::ActionState;
  return {
      {kRunId, 0, "call-0000000000001", ActionState::running, "robot1", 0.5, 1700000000.25, 0.0, 0.0, "", "(move robot1 kitchen table_a)"},
      {kRunId, 1, "call-0000000000002", ActionState::succeeded, "robot2", 1.0, 1.0, 2.0, 0.987654321, kUtf8, kUtf8},
      {kRunId, 2, "call-0000000000003", ActionState::failed, bound_id('g'), 0.0, 0.0, 0.0, 1e-9, std::string(70000, 'x'), std::string(5000, 'a')},
      {"0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9", 0, "", ActionState::pending, "", 0.0, 0.0, 0.0, 86400.5, "pending", ""},
  };
}

inline std::vector<bus::AgentInfo> sample_agents() {
  using bus::AgentState;
  std::vector<bus::Capability> many;
  for (int i = 0; i < 100; ++i) many.push_back({"action" + std::to_string(i), {"*", "robot1"}});
  return {
      {"agent-robot-0000001", {{"move", {"robot1", "*", "*"}}, {"serve", {"robot1", "*"}}}, AgentState::idle, "", -1, 1},
      {"agent-robot-0000002", {}, AgentState::busy, kRunId, 3, 4},
      {"agent-" + kUtf8 + "-0003", many, AgentState::offline, "", -1, 0},
      {bound_id('z'), {{"", {}}, {kUtf8, {kUtf8, ""}}}, AgentState::idle, bound_id('r'), 2147483647, 2147483647},
  };
}

inline std::vector<bus::PlanStatus> sample_plans() {
  using bus::PlanState;
  return {
      {kRunId, PlanState::running, 26, 3, 10, 0, 1700000000.0, 0.0, "running"},
      {"0a1b2c3d-4e5f-6071-8293-a4b5c6d7e8f9", PlanState::failed, 1, 0, 0, 1, 1.0, 2.0, std::string(70000, 'y')},
      {bound_id('p'), PlanState::succeeded, 0, 0, 0, 0, 0.0, 0.0, kUtf8},
  };
}

}  // namespace parex::test

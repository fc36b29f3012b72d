// Topic names and QoS presets of the wire (idl/README.md), one trait per message type.
#pragma once

#include "parex/bus/messages.hpp"

namespace parex::bus {

enum class Durability { volatile_, transient_local };

struct TopicSpec {
  const char* name;
  Durability durability;
  int history_depth;     // keep-last depth (per key on keyed topics)
  bool liveliness_lease; // writers announce themselves with the bus's liveliness lease
};

template <class T>
struct Topic;

template <>
struct Topic<Call> {
  static constexpr TopicSpec spec{"parex/call", Durability::volatile_, 1000, false};
  // A writer in one agent's channel (Bus::call_writer_to) holds this many: the calls to one
  // agent not yet acknowledged. Cyclone DDS keeps a writer's whole keep-last depth, acknowledged
  // or not (a daemon with four channels of 1000 held some 20 MB more).
  static constexpr int channel_depth = 100;
};
template <>
struct Topic<Bid> {
  static constexpr TopicSpec spec{"parex/bid", Durability::volatile_, 1000, false};
};
template <>
struct Topic<CallBatch> {
  // Written in agents' channels only; a channel's writer holds its last 100 batches.
  static constexpr TopicSpec spec{"parex/calls", Durability::volatile_, 100, false};
};
template <>
struct Topic<BidBatch> {
  static constexpr TopicSpec spec{"parex/bids", Durability::volatile_, 1000, false};
};
template <>
struct Topic<ActionStatus> {
  static constexpr TopicSpec spec{"parex/status", Durability::transient_local, 1, false};
};
template <>
struct Topic<AgentInfo> {
  static constexpr TopicSpec spec{"parex/agent", Durability::transient_local, 1, true};
};
template <>
struct Topic<PlanStatus> {
  static constexpr TopicSpec spec{"parex/plan", Durability::transient_local, 1, false};
};

template <>
struct Topic<PlanRequest> {
  static constexpr TopicSpec spec{"parex/request", Durability::volatile_, 100, false};
};
template <>
struct Topic<RequestReply> {
  static constexpr TopicSpec spec{"parex/reply", Durability::transient_local, 1, false};
};
template <>
struct Topic<RunControl> {
  static constexpr TopicSpec spec{"parex/control", Durability::volatile_, 100, false};
};
template <>
struct Topic<DaemonInfo> {
  static constexpr TopicSpec spec{"parex/daemon", Durability::transient_local, 1, true};
};
template <>
struct Topic<KnowledgeState> {
  static constexpr TopicSpec spec{"parex/facts", Durability::transient_local, 1, false};
};

}  // namespace parex::bus

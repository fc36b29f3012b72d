// Groot2 live monitoring: BehaviorTree.CPP 4's Groot2Publisher protocol, spoken by parex. A
// ZeroMQ REP socket on PORT answers Groot2's requests, a PUB socket on PORT+1 is bound as
// Groot2 expects (BehaviorTree.CPP publishes breakpoint notices there; parex has none).
//
// Every request is a multipart message whose first frame is a 6-byte header: protocol (2),
// request type, a uint32 id. A reply begins with that header echoed (protocol 2) and the tree's
// 16-byte id. FULLTREE ('T') sends the tree XML, STATUS ('S') 3 bytes per node (uint16 uid,
// uint8 status), BLACKBOARD ('B') an empty msgpack map, HOOKS_DUMP ('D') "[]",
// REMOVE_ALL_HOOKS ('A') / DISABLE_ALL_HOOKS ('X') the header alone, TOGGLE_RECORDING ('r')
// and GET_TRANSITIONS ('t') as BehaviorTree.CPP answers with recording off. Breakpoints ('I',
// 'U', 'R') are refused, and a bad header or an unknown type gets BehaviorTree.CPP's error
// reply: two frames, "error" and the reason; so do FULLTREE and STATUS while there is no tree yet
// (a daemon before its first run). Nothing a client sends can stop or slow the run.
#pragma once

#include <memory>
#include <string>

namespace parex::groot {

class GrootServer {
 public:
  // Binds tcp://ADDRESS:PORT and PORT+1; throws std::runtime_error (naming the address) when it cannot.
  GrootServer(const std::string& address, int port, std::string tree_xml);
  ~GrootServer();
  GrootServer(const GrootServer&) = delete;
  GrootServer& operator=(const GrootServer&) = delete;

  void set_status(std::string buffer);  // thread-safe: what the next STATUS request gets
  void set_tree(std::string tree_xml);  // thread-safe: another plan (the tree's id changes too)
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parex::groot

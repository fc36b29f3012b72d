// What a DDS dispatcher is told (DispatchOptions), what it knows of each agent (AgentView),
// and the bids and awards it reports for the trace (DispatchNote).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "parex/bus/messages.hpp"

namespace parex::dispatch {

struct DispatchOptions {
  std::string run_id;
  double time_scale = 1.0;  // wall seconds per plan second
  std::chrono::milliseconds bid_timeout{2000};
  int bid_retries = 3;      // calls for bids after the first, before the step fails
  // A call for bids is written again to the agents that have not answered yet, first after
  // this, then at doubling intervals (up to the bid timeout): a call written just after
  // discovery can be lost (docs/dds.md, interoperability 8), and a re-send fetches it in milliseconds.
  std::chrono::milliseconds first_resend{20};
  // Bidding ahead: a step the runtime prepares (its START waits only on work under way) is
  // auctioned then; the winner holds it, and start() is one message. Reservations are
  // renewed at this period (agents give back one not renewed for 30 s).
  bool bid_ahead = true;
  // A step only one live agent can do is assigned (or reserved) to it without a call for bids
  // once that agent has answered and its channel is in step: one bidder decides nothing.
  // Off: every step is auctioned (parex-bench dispatch times an auction so).
  bool assign_sole_agent = true;
  std::chrono::milliseconds hold_refresh{10000};
  enum class OnAgentLoss { rebid, fail };
  OnAgentLoss on_agent_loss = OnAgentLoss::rebid;  // when the agent running a step loses liveliness
  // An agent that reported nothing on a step it runs for this long is treated as lost (agents
  // report progress every 0.5 s). DDS liveliness alone is not enough: Fast DDS 2.9 readers
  // matched to several writers reported a killed one only at the participant lease (~20 s).
  std::chrono::milliseconds silence{2000};
  // An agent whose liveliness DDS reports lost keeps its steps this long: seen again meanwhile
  // (it renewed its bus, Bus::renew, or its link came back), it still has them. Otherwise they
  // are given up (rebid or fail, by on_agent_loss).
  // Seen again, or heard (a bid, a ping's answer, a report on its step), it keeps them. Longer
  // than an agent's progress period (0.5 s): a loss reported late (Fast DDS: at the participant
  // lease) is answered by the next progress report of a running step. At most half of silence.
  std::chrono::milliseconds loss_grace{1000};
  // Calls to one agent (assignments, reservations, starts, cancels, and calls for bids that
  // only a few agents can answer) go on that agent's channel (Bus::call_writer_to) once it
  // answered a ping there, so the other agents' participants never receive them. Off: every
  // call goes to the whole fleet (parex-bench fleet --no-direct-calls compares the two).
  bool direct_calls = true;
  // A step that more agents can do is called for bids from at most this many of them, each on
  // its channel: first those that would be free when the step can start (now, or when its
  // predecessors end) and run one of its predecessors, then the others that would be free, those
  // asked in fewer open calls first, then the rest. As many are asked as would be free and are
  // asked in no other open call, but at least two: a burst of calls (a layer of a hundred
  // interchangeable steps) then spreads over the fleet. The others never see the call; a retry
  // asks them all. An award whose best bidder would not be free in time, while capable agents
  // that were not asked would start the step sooner (by more than two rounds of bidding), asks
  // a few of those, up to four rounds over. With 100 interchangeable agents, one
  // call to all is 100 bids, and a layer of 100 calls 10,000. 0: every capable agent.
  int max_bidders = 8;
  // ... but a step that at most this many (or max_bidders, if that is more) can do is called of
  // all of them. Even among 10 or 20 interchangeable agents, asking a few keeps the makespan
  // closer to the critical path than asking all, at less of the executor's CPU per step: every
  // bid is a sample the executor reads (parex-bench fleet --ask-all-up-to N compares).
  int ask_all_up_to = 8;
  // The windows that close together are awarded as one minimum-cost assignment of their steps
  // to their bidders (each agent one step a round) where that is cheaper in all than one step
  // at a time in plan order; off: always one at a time (parex-bench fleet --no-batch-award).
  bool batch_award = true;
  // Calls to an agent that reads batches (it announced 0.3.0 or later) go to its channel as one
  // CallBatch of all those written before the dispatcher next waits, and its bids on them come
  // back as one BidBatch; off: one Call each (parex-bench fleet --no-batch-calls compares).
  bool batch_calls = true;
};

struct AgentView {
  std::string id;
  std::vector<bus::Capability> capabilities;
  bus::AgentState state = bus::AgentState::idle;
  int concurrency = 1;  // steps it runs at once (its announcement)
  std::string parex_version;  // the release it announced (a warning when it is not ours)
  bool alive = true;
  bool answered_ping = false;
  bool answered = false;  // it has bid (or answered a ping) on this dispatcher's calls: calls reach it
};

// A bid or an assignment, for the trace.
struct DispatchNote {
  std::string event;  // "bid", "assign" or "rebid" (the agent running it was lost)
  int step = -1;
  std::string agent;
  double cost = 0.0;
  double t = 0.0;
};

}  // namespace parex::dispatch

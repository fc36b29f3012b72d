// The vendor-neutral DDS bus: one participant on a domain id and partition, typed writers
// and readers for the five parex topics. Backends: Fast DDS and Cyclone DDS, chosen at run
// time by name. Nothing outside the two backends includes a vendor header.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "parex/bus/messages.hpp"
#include "parex/bus/topics.hpp"

namespace parex::bus {

enum class Vendor { fastdds, cyclonedds };

// Parses "fastdds" / "cyclonedds"; throws BusError naming the accepted values otherwise.
Vendor parse_vendor(std::string_view name);
const char* to_string(Vendor vendor);

// A bus operation that failed: bad options, a sample that breaks a bound, a vendor error.
class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusOptions {
  BusOptions(int domain = 0, std::string partition_name = {}, std::chrono::milliseconds liveliness_lease = std::chrono::milliseconds(1000),
             std::string security_dir = {})
      : domain_id(domain), partition(std::move(partition_name)), lease(liveliness_lease), security(std::move(security_dir)) {}
  int domain_id = 0;                          // 0..232 on both vendors
  std::string partition;                      // the fleet's namespace; empty = default partition
  std::chrono::milliseconds lease{1000};      // liveliness lease of agent-info writers
  // DDS Security: DIR/NAME as `parex-keys add DIR NAME` made it (empty: a plain participant).
  std::string security;
  // Long-lived processes (daemon, agents, spy, clients) keep the newest this many runs on
  // every keyed transient-local topic they write and in every per-run map (bus/recent.hpp).
  std::size_t keep_runs = 100;
  // Bus::renew() may be called: transient-local writers keep the last sample of each instance,
  // to write it again on the new participant.
  bool renewable = false;
};

// The files of a participant's credentials, as file: URIs the vendors' plugins take: the
// fleet's identity CA, permissions CA and signed governance (in DIR), the participant's
// certificate, key and signed permissions (in DIR/NAME).
struct SecurityFiles {
  std::string identity_ca, certificate, private_key, permissions_ca, governance, permissions;
};
// Throws BusError naming the first file missing (and `parex-keys`, which makes them).
SecurityFiles security_files(const std::string& dir_name);

template <class T>
class Writer {
 public:
  virtual ~Writer() = default;
  // Validates the bounds of idl/parex.idl (BusError) and publishes the sample.
  virtual void write(const T& sample) = 0;
  // Blocks until every matched reader acknowledged what was written, or the timeout passes.
  virtual bool wait_for_acks(std::chrono::milliseconds timeout) = 0;
  virtual int matched_readers() const = 0;
};

// Called on a vendor thread: handlers must only hand the sample over (enqueue), never block.
template <class T>
struct ReaderHandlers {
  std::function<void(const T&)> on_sample;
  // The writer that last published this instance lost liveliness (crashed, link cut, or
  // closed): the argument is the last sample it wrote for each of its keys.
  std::function<void(const T&)> on_writer_lost;
  // Samples written by this bus's own participant are not handed over (Cyclone DDS: the
  // reader ignores local writers, so they are never delivered; Fast DDS 2.9 has no such QoS:
  // they are dropped by their writer's GUID before they are converted). Other readers, and
  // every other participant's (late joiners included), still get them.
  bool skip_own = false;
};

template <class T>
class Reader {
 public:
  virtual ~Reader() = default;
  virtual int matched_writers() const = 0;
};

template <class T>
struct Tag {};

class Bus {
 public:
  virtual ~Bus() = default;
  virtual Vendor vendor() const = 0;
  virtual const BusOptions& options() const = 0;

  // Deletes the participant and makes it again, and with it, in place, every reader and writer
  // made from this bus. Cyclone DDS 0.10.2 frees the key map of a domain only with the process's
  // last participant of it (eclipse-cyclonedds#1487): a process that writes new keys for days
  // grows without this. For a moment the process is gone from the domain: peers see its writers
  // lost and then meet them again. Transient-local writers write the last sample of each
  // instance again; what is written meanwhile is written once the writer is back; readers get
  // their peers' history again (repeats). Call it between runs, from a thread that is not a DDS
  // callback. Needs BusOptions::renewable; false when nothing was done (Fast DDS needs none).
  virtual bool renew() { return false; }
  virtual int renewals() const { return 0; }  // renew()s done

  template <class T>
  std::unique_ptr<Writer<T>> writer() {
    return make_writer(Tag<T>{});
  }
  template <class T>
  std::unique_ptr<Reader<T>> reader(ReaderHandlers<T> handlers) {
    return make_reader(Tag<T>{}, std::move(handlers));
  }

  // Calls addressed to one agent: a parex/call writer in that agent's channel, a DDS partition
  // of its own under the fleet's (agent_channel), so that no other agent's participant receives,
  // acknowledges or tracks those samples. Null when the id cannot name a channel (it holds a
  // partition wildcard): write to the fleet's writer<Call>() then.
  std::unique_ptr<Writer<Call>> call_writer_to(const std::string& agent_id);
  // A reader of the fleet's calls and of those in the channels of `agent_ids` ("*" for every
  // agent's: an observer): parex/call, and parex/calls in those channels, each batch's calls
  // handed to `handlers` one by one in order, or whole to `on_batch` when it is set. Ids that
  // cannot name a channel are left out.
  std::unique_ptr<Reader<Call>> call_reader_for(ReaderHandlers<Call> handlers, const std::vector<std::string>& agent_ids,
                                                std::function<void(const CallBatch&)> on_batch = {});
  // A parex/calls writer in the channel of `agent_id` (null as above): the batches of calls to
  // an agent that reads them (0.3.0 and later).
  std::unique_ptr<Writer<CallBatch>> batch_writer_to(const std::string& agent_id);

 protected:
  // `partitions` replaces the fleet's partition on this endpoint ("" is the default partition).
  virtual std::unique_ptr<Writer<Call>> make_writer_in(Tag<Call>, const std::vector<std::string>& partitions) = 0;
  virtual std::unique_ptr<Reader<Call>> make_reader_in(Tag<Call>, ReaderHandlers<Call>, const std::vector<std::string>& partitions) = 0;
  virtual std::unique_ptr<Writer<CallBatch>> make_writer_in(Tag<CallBatch>, const std::vector<std::string>& partitions) = 0;
  virtual std::unique_ptr<Reader<CallBatch>> make_reader_in(Tag<CallBatch>, ReaderHandlers<CallBatch>, const std::vector<std::string>& partitions) = 0;
  virtual std::unique_ptr<Writer<Call>> make_writer(Tag<Call>) = 0;
  virtual std::unique_ptr<Writer<BidBatch>> make_writer(Tag<BidBatch>) = 0;
  virtual std::unique_ptr<Writer<Bid>> make_writer(Tag<Bid>) = 0;
  virtual std::unique_ptr<Writer<ActionStatus>> make_writer(Tag<ActionStatus>) = 0;
  virtual std::unique_ptr<Writer<AgentInfo>> make_writer(Tag<AgentInfo>) = 0;
  virtual std::unique_ptr<Writer<PlanStatus>> make_writer(Tag<PlanStatus>) = 0;
  virtual std::unique_ptr<Writer<PlanRequest>> make_writer(Tag<PlanRequest>) = 0;
  virtual std::unique_ptr<Writer<RequestReply>> make_writer(Tag<RequestReply>) = 0;
  virtual std::unique_ptr<Writer<RunControl>> make_writer(Tag<RunControl>) = 0;
  virtual std::unique_ptr<Writer<DaemonInfo>> make_writer(Tag<DaemonInfo>) = 0;
  virtual std::unique_ptr<Writer<KnowledgeState>> make_writer(Tag<KnowledgeState>) = 0;

  virtual std::unique_ptr<Reader<Call>> make_reader(Tag<Call>, ReaderHandlers<Call>) = 0;
  virtual std::unique_ptr<Reader<Bid>> make_reader(Tag<Bid>, ReaderHandlers<Bid>) = 0;
  virtual std::unique_ptr<Reader<BidBatch>> make_reader(Tag<BidBatch>, ReaderHandlers<BidBatch>) = 0;
  virtual std::unique_ptr<Reader<ActionStatus>> make_reader(Tag<ActionStatus>,
                                                            ReaderHandlers<ActionStatus>) = 0;
  virtual std::unique_ptr<Reader<AgentInfo>> make_reader(Tag<AgentInfo>, ReaderHandlers<AgentInfo>) = 0;
  virtual std::unique_ptr<Reader<PlanStatus>> make_reader(Tag<PlanStatus>, ReaderHandlers<PlanStatus>) = 0;
  virtual std::unique_ptr<Reader<PlanRequest>> make_reader(Tag<PlanRequest>, ReaderHandlers<PlanRequest>) = 0;
  virtual std::unique_ptr<Reader<RequestReply>> make_reader(Tag<RequestReply>, ReaderHandlers<RequestReply>) = 0;
  virtual std::unique_ptr<Reader<RunControl>> make_reader(Tag<RunControl>, ReaderHandlers<RunControl>) = 0;
  virtual std::unique_ptr<Reader<DaemonInfo>> make_reader(Tag<DaemonInfo>, ReaderHandlers<DaemonInfo>) = 0;
  virtual std::unique_ptr<Reader<KnowledgeState>> make_reader(Tag<KnowledgeState>, ReaderHandlers<KnowledgeState>) = 0;
};

// The partition of the calls addressed to `agent_id` in the fleet `partition`:
// "parex-to/ID" under it ("PARTITION/parex-to/ID"); "" when the id holds a partition wildcard
// (* ? [ ] \\), which would make the channel a pattern. "*" gives every agent's channels.
std::string agent_channel(const std::string& partition, const std::string& agent_id);

// Creates a participant of the given vendor. Readers and writers must be destroyed before
// the bus. Vendor configuration (loopback-only profiles) comes from the vendors' usual
// environment variables: CYCLONEDDS_URI and FASTRTPS_DEFAULT_PROFILES_FILE.
std::unique_ptr<Bus> make_bus(Vendor vendor, const BusOptions& options);

// Throws BusError when a sample breaks a bound of the IDL (id strings over kIdMax bytes).
void validate(const Call& sample);
void validate(const Bid& sample);
void validate(const CallBatch& sample);
void validate(const BidBatch& sample);
void validate(const ActionStatus& sample);
void validate(const AgentInfo& sample);
void validate(const PlanStatus& sample);
void validate(const PlanRequest& sample);
void validate(const RequestReply& sample);
void validate(const RunControl& sample);
void validate(const DaemonInfo& sample);
void validate(const KnowledgeState& sample);

// A key that identifies an instance of a keyed topic (for the backends' bookkeeping).
std::string instance_key(const ActionStatus& sample);
std::string instance_key(const AgentInfo& sample);
std::string instance_key(const PlanStatus& sample);
std::string instance_key(const Call& sample);
std::string instance_key(const Bid& sample);
std::string instance_key(const CallBatch& sample);
std::string instance_key(const BidBatch& sample);
std::string instance_key(const PlanRequest& sample);
std::string instance_key(const RequestReply& sample);
std::string instance_key(const RunControl& sample);
std::string instance_key(const DaemonInfo& sample);
std::string instance_key(const KnowledgeState& sample);

}  // namespace parex::bus

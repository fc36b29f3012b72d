// The Cyclone DDS 0.10 backend of the bus (C API). The only file that includes Cyclone headers.
#include <filesystem>
#include <dds/dds.h>

#include <cstring>
#include <map>
#include <mutex>

#include <spdlog/spdlog.h>

#include "../src/backends.hpp"
#include "../src/sender_check.hpp"
#include "../src/writer_loss.hpp"
#include "parex.h"

namespace parex::bus {
namespace {

static_assert(static_cast<int>(ActionState::running) == parex_ACTION_RUNNING);
static_assert(static_cast<int>(ActionState::cancelled) == parex_ACTION_CANCELLED);
static_assert(static_cast<int>(CallKind::cancel) == parex_CALL_CANCEL);
static_assert(static_cast<int>(CallKind::reserve) == parex_CALL_RESERVE);
static_assert(static_cast<int>(CallKind::start) == parex_CALL_START);
static_assert(static_cast<int>(AgentState::offline) == parex_AGENT_OFFLINE);
static_assert(static_cast<int>(PlanState::cancelled) == parex_PLAN_CANCELLED);

void check(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw BusError("Cyclone DDS: " + what + ": " + dds_strretcode(rc));
}

// Fixed-size id fields (string<64> -> char[65]); validate() has checked the length.
template <std::size_t N>
void put(char (&dst)[N], const std::string& src) {
  std::memset(dst, 0, N);
  std::memcpy(dst, src.data(), std::min(src.size(), N - 1));
}
template <std::size_t N>
std::string get(const char (&src)[N]) {
  return std::string(src, strnlen(src, N));
}

// Borrowed views for writing: dds_write serialises before returning, so pointers into the
// caller's std::strings are enough.
struct StringSeqView {
  std::vector<char*> ptrs;
  dds_sequence_string seq{};
  explicit StringSeqView(const std::vector<std::string>& v) {
    for (const auto& s : v) ptrs.push_back(const_cast<char*>(s.c_str()));
    seq._maximum = seq._length = static_cast<uint32_t>(ptrs.size());
    seq._buffer = ptrs.data();
    seq._release = false;
  }
};
std::vector<std::string> get(const dds_sequence_string& seq) {
  std::vector<std::string> out;
  out.reserve(seq._length);
  for (uint32_t i = 0; i < seq._length; ++i) out.emplace_back(seq._buffer[i] ? seq._buffer[i] : "");
  return out;
}
char* borrow(const std::string& s) { return const_cast<char*>(s.c_str()); }

// --- per-type wire traits: write by building a borrowed C struct, read by copying out -----

template <class T> struct Wire;

template <> struct Wire<Call> {
  using type = parex_Call;
  static const dds_topic_descriptor_t* desc() { return &parex_Call_desc; }
  template <class F>
  static void with_wire(const Call& s, F&& f) {
    parex_Call w{};
    put(w.run_id, s.run_id);
    w.step_id = s.step_id;
    put(w.call_id, s.call_id);
    w.kind = static_cast<int32_t>(s.kind);
    put(w.action, s.action);
    StringSeqView args(s.args);
    w.args = args.seq;
    w.expected_duration = s.expected_duration;
    put(w.target_agent, s.target_agent);
    f(&w);
  }
  static Call from(const parex_Call& w) {
    return Call{get(w.run_id), w.step_id, get(w.call_id), static_cast<CallKind>(w.kind),
                get(w.action), get(w.args), w.expected_duration, get(w.target_agent)};
  }
};

template <> struct Wire<Bid> {
  using type = parex_Bid;
  static const dds_topic_descriptor_t* desc() { return &parex_Bid_desc; }
  template <class F>
  static void with_wire(const Bid& s, F&& f) {
    parex_Bid w{};
    put(w.run_id, s.run_id);
    w.step_id = s.step_id;
    put(w.call_id, s.call_id);
    put(w.agent_id, s.agent_id);
    w.cost = s.cost;
    f(&w);
  }
  static Bid from(const parex_Bid& w) {
    return Bid{get(w.run_id), w.step_id, get(w.call_id), get(w.agent_id), w.cost};
  }
};

template <> struct Wire<ActionStatus> {
  using type = parex_ActionStatus;
  static const dds_topic_descriptor_t* desc() { return &parex_ActionStatus_desc; }
  template <class F>
  static void with_wire(const ActionStatus& s, F&& f) {
    parex_ActionStatus w{};
    put(w.run_id, s.run_id);
    w.step_id = s.step_id;
    put(w.call_id, s.call_id);
    w.state = static_cast<int32_t>(s.state);
    put(w.agent_id, s.agent_id);
    w.progress = s.progress;
    w.start_time = s.start_time;
    w.end_time = s.end_time;
    w.work_time = s.work_time;
    w.message = borrow(s.message);
    f(&w);
  }
  static ActionStatus from(const parex_ActionStatus& w) {
    return ActionStatus{get(w.run_id), w.step_id, get(w.call_id), static_cast<ActionState>(w.state),
                        get(w.agent_id), w.progress, w.start_time, w.end_time, w.work_time,
                        w.message ? w.message : ""};
  }
};

template <> struct Wire<AgentInfo> {
  using type = parex_AgentInfo;
  static const dds_topic_descriptor_t* desc() { return &parex_AgentInfo_desc; }
  template <class F>
  static void with_wire(const AgentInfo& s, F&& f) {
    parex_AgentInfo w{};
    put(w.agent_id, s.agent_id);
    std::vector<StringSeqView> patterns;
    patterns.reserve(s.capabilities.size());
    std::vector<parex_Capability> caps(s.capabilities.size());
    for (std::size_t i = 0; i < caps.size(); ++i) {
      put(caps[i].action, s.capabilities[i].action);
      patterns.emplace_back(s.capabilities[i].arg_patterns);
      caps[i].arg_patterns = patterns.back().seq;
    }
    w.capabilities._maximum = w.capabilities._length = static_cast<uint32_t>(caps.size());
    w.capabilities._buffer = caps.data();
    w.capabilities._release = false;
    w.state = static_cast<int32_t>(s.state);
    put(w.run_id, s.run_id);
    w.current_step = s.current_step;
    w.concurrency = s.concurrency;
    f(&w);
  }
  static AgentInfo from(const parex_AgentInfo& w) {
    AgentInfo s;
    s.agent_id = get(w.agent_id);
    for (uint32_t i = 0; i < w.capabilities._length; ++i) {
      const auto& c = w.capabilities._buffer[i];
      s.capabilities.push_back(Capability{get(c.action), get(c.arg_patterns)});
    }
    s.state = static_cast<AgentState>(w.state);
    s.run_id = get(w.run_id);
    s.current_step = w.current_step;
    s.concurrency = w.concurrency;
    return s;
  }
};

template <> struct Wire<PlanStatus> {
  using type = parex_PlanStatus;
  static const dds_topic_descriptor_t* desc() { return &parex_PlanStatus_desc; }
  template <class F>
  static void with_wire(const PlanStatus& s, F&& f) {
    parex_PlanStatus w{};
    put(w.run_id, s.run_id);
    w.state = static_cast<int32_t>(s.state);
    w.steps_total = s.steps_total;
    w.steps_running = s.steps_running;
    w.steps_succeeded = s.steps_succeeded;
    w.steps_failed = s.steps_failed;
    w.start_time = s.start_time;
    w.end_time = s.end_time;
    w.message = borrow(s.message);
    f(&w);
  }
  static PlanStatus from(const parex_PlanStatus& w) {
    return PlanStatus{get(w.run_id), static_cast<PlanState>(w.state), w.steps_total, w.steps_running,
                      w.steps_succeeded, w.steps_failed, w.start_time, w.end_time,
                      w.message ? w.message : ""};
  }
};

template <> struct Wire<PlanRequest> {
  using type = parex_PlanRequest;
  static const dds_topic_descriptor_t* desc() { return &parex_PlanRequest_desc; }
  template <class F>
  static void with_wire(const PlanRequest& s, F&& f) {
    parex_PlanRequest w{};
    put(w.request_id, s.request_id);
    put(w.daemon, s.daemon);
    put(w.client, s.client);
    w.domain_name = borrow(s.domain_name);
    w.domain = borrow(s.domain);
    w.problem_name = borrow(s.problem_name);
    w.problem = borrow(s.problem);
    w.plan_name = borrow(s.plan_name);
    w.plan = borrow(s.plan);
    put(w.mode, s.mode);
    put(w.builder, s.builder);
    w.time_scale = s.time_scale;
    w.deadline = s.deadline;
    w.concurrent = s.concurrent;
    f(&w);
  }
  static PlanRequest from(const parex_PlanRequest& w) {
    auto str = [](const char* p) { return std::string(p ? p : ""); };
    return PlanRequest{get(w.request_id), get(w.daemon), get(w.client), str(w.domain_name), str(w.domain),
                       str(w.problem_name), str(w.problem), str(w.plan_name), str(w.plan), get(w.mode),
                       get(w.builder), w.time_scale, w.deadline, w.concurrent};
  }
};

template <> struct Wire<RequestReply> {
  using type = parex_RequestReply;
  static const dds_topic_descriptor_t* desc() { return &parex_RequestReply_desc; }
  template <class F>
  static void with_wire(const RequestReply& s, F&& f) {
    parex_RequestReply w{};
    put(w.request_id, s.request_id);
    put(w.daemon, s.daemon);
    w.accepted = s.accepted;
    put(w.run_id, s.run_id);
    w.message = borrow(s.message);
    f(&w);
  }
  static RequestReply from(const parex_RequestReply& w) {
    return RequestReply{get(w.request_id), get(w.daemon), w.accepted, get(w.run_id), w.message ? w.message : ""};
  }
};

template <> struct Wire<RunControl> {
  using type = parex_RunControl;
  static const dds_topic_descriptor_t* desc() { return &parex_RunControl_desc; }
  template <class F>
  static void with_wire(const RunControl& s, F&& f) {
    parex_RunControl w{};
    put(w.request_id, s.request_id);
    put(w.daemon, s.daemon);
    put(w.run_id, s.run_id);
    w.command = static_cast<int32_t>(s.command);
    f(&w);
  }
  static RunControl from(const parex_RunControl& w) {
    return RunControl{get(w.request_id), get(w.daemon), get(w.run_id), static_cast<ControlCommand>(w.command)};
  }
};

template <> struct Wire<DaemonInfo> {
  using type = parex_DaemonInfo;
  static const dds_topic_descriptor_t* desc() { return &parex_DaemonInfo_desc; }
  template <class F>
  static void with_wire(const DaemonInfo& s, F&& f) {
    parex_DaemonInfo w{};
    put(w.name, s.name);
    put(w.host, s.host);
    w.pid = s.pid;
    w.max_runs = s.max_runs;
    StringSeqView running(s.running), queued(s.queued);
    w.running = running.seq;
    w.queued = queued.seq;
    w.runs_finished = s.runs_finished;
    w.started = s.started;
    f(&w);
  }
  static DaemonInfo from(const parex_DaemonInfo& w) {
    return DaemonInfo{get(w.name), get(w.host), w.pid, w.max_runs, get(w.running), get(w.queued), w.runs_finished, w.started};
  }
};

template <> struct Wire<KnowledgeState> {
  using type = parex_KnowledgeState;
  static const dds_topic_descriptor_t* desc() { return &parex_KnowledgeState_desc; }
  template <class F>
  static void with_wire(const KnowledgeState& s, F&& f) {
    parex_KnowledgeState w{};
    put(w.run_id, s.run_id);
    w.happenings = s.happenings;
    w.plan_time = s.plan_time;
    StringSeqView facts(s.facts);
    w.facts = facts.seq;
    std::vector<parex_FluentValue> fluents(s.fluents.size());
    for (std::size_t i = 0; i < fluents.size(); ++i) {
      fluents[i].name = borrow(s.fluents[i].name);
      fluents[i].value = s.fluents[i].value;
    }
    w.fluents._maximum = w.fluents._length = static_cast<uint32_t>(fluents.size());
    w.fluents._buffer = fluents.data();
    w.fluents._release = false;
    f(&w);
  }
  static KnowledgeState from(const parex_KnowledgeState& w) {
    KnowledgeState s{get(w.run_id), w.happenings, w.plan_time, get(w.facts), {}};
    for (uint32_t i = 0; i < w.fluents._length; ++i) {
      const auto& v = w.fluents._buffer[i];
      s.fluents.push_back(FluentValue{v.name ? v.name : "", v.value});
    }
    return s;
  }
};

// --- QoS presets ---------------------------------------------------------------------------

struct Qos {
  dds_qos_t* q = dds_create_qos();
  ~Qos() { dds_delete_qos(q); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos() = default;
};

void apply_common(dds_qos_t* q, const TopicSpec& spec, std::chrono::milliseconds lease, bool writer) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(q, spec.durability == Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                        : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, spec.history_depth);
  // DDS-NOTES fix 4: XCDR1 only.
  dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  // Writers offer their lease; readers request none in particular, so any lease matches.
  if (spec.liveliness_lease && writer) {
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(lease.count()));
  }
}

// --- writer and reader --------------------------------------------------------------------

template <class T>
class CycloneWriter final : public Writer<T> {
 public:
  // `depth`: another keep-last depth than the topic's (0: the topic's).
  CycloneWriter(dds_entity_t publisher, dds_entity_t topic, std::chrono::milliseconds lease, int depth = 0) {
    Qos qos;
    TopicSpec spec = Topic<T>::spec;
    if (depth > 0) spec.history_depth = depth;
    apply_common(qos.q, spec, lease, true);
    // DDS-NOTES fix 2: late joiners get only the durability-service depth of history.
    dds_qset_durability_service(qos.q, 0, DDS_HISTORY_KEEP_LAST, spec.history_depth,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    writer_ = dds_create_writer(publisher, topic, qos.q, nullptr);
    check(writer_, std::string("cannot create a writer on ") + Topic<T>::spec.name);
  }
  ~CycloneWriter() override { dds_delete(writer_); }

  void write(const T& sample) override {
    validate(sample);
    Wire<T>::with_wire(sample, [&](const typename Wire<T>::type* w) {
      check(dds_write(writer_, w), std::string("write on ") + Topic<T>::spec.name);
    });
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  int matched_readers() const override {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(writer_, &st);
    return static_cast<int>(st.current_count);
  }

 private:
  dds_entity_t writer_ = 0;
};

template <class T>
class CycloneReader final : public Reader<T> {
 public:
  CycloneReader(dds_entity_t subscriber, dds_entity_t topic, ReaderHandlers<T> handlers,
                std::chrono::milliseconds lease, SenderCheck* senders)
      : handlers_(std::move(handlers)), senders_(senders) {
    Qos qos;
    apply_common(qos.q, Topic<T>::spec, lease, false);
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &CycloneReader::on_data_available);
    dds_lset_liveliness_changed(listener, &CycloneReader::on_liveliness_changed);
    if (senders) dds_lset_subscription_matched(listener, &CycloneReader::on_matched);
    reader_ = dds_create_reader(subscriber, topic, qos.q, listener);
    dds_delete_listener(listener);
    check(reader_, std::string("cannot create a reader on ") + Topic<T>::spec.name);
  }
  // dds_delete waits for listener callbacks in progress to finish.
  ~CycloneReader() override { dds_delete(reader_); }

  int matched_writers() const override {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(reader_, &st);
    return static_cast<int>(st.current_count);
  }

 private:
  static std::string handle_bytes(dds_instance_handle_t h) {
    return std::string(reinterpret_cast<const char*>(&h), sizeof(h));
  }

  static void on_data_available(dds_entity_t reader, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    constexpr int kBatch = 32;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        T sample = Wire<T>::from(*static_cast<const typename Wire<T>::type*>(samples[i]));
        if (self->senders_ && !self->from_its_agent(reader, sample, infos[i].publication_handle)) continue;
        if (self->handlers_.on_writer_lost) self->losses_.record(handle_bytes(infos[i].publication_handle), sample);
        if (self->handlers_.on_sample) self->handlers_.on_sample(sample);
      }
      dds_return_loan(reader, samples, n);
      if (n < kBatch) break;
    }
  }

  static void on_liveliness_changed(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    const bool lost = st.not_alive_count_change > 0 || (st.alive_count_change < 0 && st.not_alive_count_change == 0);
    if (!lost) return;
    for (const auto& sample : self->losses_.lose(handle_bytes(st.last_publication_handle))) {
      if (self->handlers_.on_writer_lost) self->handlers_.on_writer_lost(sample);
    }
  }

  // The writer's participant, from the reader's matched publications: noted when the writer
  // matches (so a writer gone right after its last sample is still known), cached per writer.
  bool remember_sender(dds_entity_t reader, dds_instance_handle_t writer) {
    std::lock_guard lock(senders_mutex_);
    if (senders_of_.count(writer)) return true;
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
    if (!ep) return false;
    GuidHead head{};
    std::copy(ep->participant_key.v, ep->participant_key.v + head.size(), head.begin());
    dds_builtintopic_free_endpoint(ep);
    senders_of_.emplace(writer, head);
    return true;
  }
  static void on_matched(dds_entity_t reader, const dds_subscription_matched_status_t st, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    if (st.current_count_change > 0) {
      self->remember_sender(reader, st.last_publication_handle);
    } else if (st.current_count_change < 0) {
      std::lock_guard lock(self->senders_mutex_);
      self->senders_of_.erase(st.last_publication_handle);  // bounded by the writers matched
    }
  }
  bool from_its_agent(dds_entity_t reader, const T& sample, dds_instance_handle_t writer) {
    const std::string agent = claimed_agent(sample);
    if (agent.empty()) return true;
    if (!remember_sender(reader, writer)) {
      spdlog::warn("DDS Security: dropped a {} sample naming agent {}: its writer is no longer matched, so who sent it is unknown",
                   Topic<T>::spec.name, agent);
      return false;
    }
    std::lock_guard lock(senders_mutex_);
    return senders_->allows(Topic<T>::spec.name, agent, senders_of_.at(writer));
  }

  ReaderHandlers<T> handlers_;
  SenderCheck* senders_;  // null on a plain domain
  std::mutex senders_mutex_;
  std::map<dds_instance_handle_t, GuidHead> senders_of_;
  dds_entity_t reader_ = 0;
  WriterLossTracker<T> losses_;
};

// --- participant ----------------------------------------------------------------------------

class CycloneBus final : public Bus {
 public:
  explicit CycloneBus(const BusOptions& options) : options_(options) {
    Qos pq;
    if (!options.security.empty()) {
      // DDS Security: authentication, access control and cryptography, from Debian's plugins.
      const SecurityFiles sf = security_files(options.security);
      auto lib = [](const char* name) {
        for (const char* dir : {"/usr/lib/x86_64-linux-gnu/libddsc0debian/", "/usr/lib/aarch64-linux-gnu/libddsc0debian/", "/usr/lib/x86_64-linux-gnu/",
                                "/usr/local/lib/"}) {
          const std::string p = std::string(dir) + "lib" + name + ".so";
          if (std::filesystem::exists(p)) return p;
        }
        return std::string(name);  // let the loader search
      };
      dds_qset_prop(pq.q, "dds.sec.auth.library.path", lib("dds_security_auth").c_str());
      dds_qset_prop(pq.q, "dds.sec.auth.library.init", "init_authentication");
      dds_qset_prop(pq.q, "dds.sec.auth.library.finalize", "finalize_authentication");
      dds_qset_prop(pq.q, "dds.sec.crypto.library.path", lib("dds_security_crypto").c_str());
      dds_qset_prop(pq.q, "dds.sec.crypto.library.init", "init_crypto");
      dds_qset_prop(pq.q, "dds.sec.crypto.library.finalize", "finalize_crypto");
      dds_qset_prop(pq.q, "dds.sec.access.library.path", lib("dds_security_ac").c_str());
      dds_qset_prop(pq.q, "dds.sec.access.library.init", "init_access_control");
      dds_qset_prop(pq.q, "dds.sec.access.library.finalize", "finalize_access_control");
      dds_qset_prop(pq.q, "dds.sec.auth.identity_ca", sf.identity_ca.c_str());
      dds_qset_prop(pq.q, "dds.sec.auth.identity_certificate", sf.certificate.c_str());
      dds_qset_prop(pq.q, "dds.sec.auth.private_key", sf.private_key.c_str());
      dds_qset_prop(pq.q, "dds.sec.access.permissions_ca", sf.permissions_ca.c_str());
      dds_qset_prop(pq.q, "dds.sec.access.governance", sf.governance.c_str());
      dds_qset_prop(pq.q, "dds.sec.access.permissions", sf.permissions.c_str());
      senders_ = std::make_unique<SenderCheck>();
    }
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(options.domain_id), pq.q, nullptr);
    check(participant_, "cannot create a participant on domain " + std::to_string(options.domain_id) +
                            (options.security.empty() ? "" : " with the credentials of " + options.security + " (Cyclone DDS logs why above)"));
    try {
      Qos qos;
      if (!options.partition.empty()) dds_qset_partition1(qos.q, options.partition.c_str());
      publisher_ = dds_create_publisher(participant_, qos.q, nullptr);
      check(publisher_, "cannot create a publisher");
      subscriber_ = dds_create_subscriber(participant_, qos.q, nullptr);
      check(subscriber_, "cannot create a subscriber");
    } catch (...) {
      dds_delete(participant_);
      throw;
    }
    // Topics are made when first used: under DDS Security, Cyclone DDS refuses to create a
    // topic the participant's permissions neither publish nor subscribe to.
  }
  ~CycloneBus() override { dds_delete(participant_); }

  Vendor vendor() const override { return Vendor::cyclonedds; }
  const BusOptions& options() const override { return options_; }

 protected:
  std::unique_ptr<Writer<Call>> make_writer(Tag<Call>) override { return writer<Call>(0); }
  std::unique_ptr<Writer<Bid>> make_writer(Tag<Bid>) override { return writer<Bid>(1); }
  std::unique_ptr<Writer<ActionStatus>> make_writer(Tag<ActionStatus>) override { return writer<ActionStatus>(2); }
  std::unique_ptr<Writer<AgentInfo>> make_writer(Tag<AgentInfo>) override { return writer<AgentInfo>(3); }
  std::unique_ptr<Writer<PlanStatus>> make_writer(Tag<PlanStatus>) override { return writer<PlanStatus>(4); }
  std::unique_ptr<Writer<PlanRequest>> make_writer(Tag<PlanRequest>) override { return writer<PlanRequest>(5); }
  std::unique_ptr<Writer<RequestReply>> make_writer(Tag<RequestReply>) override { return writer<RequestReply>(6); }
  std::unique_ptr<Writer<RunControl>> make_writer(Tag<RunControl>) override { return writer<RunControl>(7); }
  std::unique_ptr<Writer<DaemonInfo>> make_writer(Tag<DaemonInfo>) override { return writer<DaemonInfo>(8); }
  std::unique_ptr<Writer<KnowledgeState>> make_writer(Tag<KnowledgeState>) override { return writer<KnowledgeState>(9); }
  std::unique_ptr<Reader<Call>> make_reader(Tag<Call>, ReaderHandlers<Call> h) override { return reader<Call>(0, std::move(h)); }
  std::unique_ptr<Writer<Call>> make_writer_in(Tag<Call>, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneWriter<Call>>(in_partitions(publishers_, partitions, dds_create_publisher), topic<Call>(0), options_.lease,
                                                 Topic<Call>::channel_depth);
  }
  std::unique_ptr<Reader<Call>> make_reader_in(Tag<Call>, ReaderHandlers<Call> h, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneReader<Call>>(in_partitions(subscribers_, partitions, dds_create_subscriber), topic<Call>(0), std::move(h),
                                                 options_.lease, senders_.get());
  }
  std::unique_ptr<Reader<Bid>> make_reader(Tag<Bid>, ReaderHandlers<Bid> h) override { return reader<Bid>(1, std::move(h)); }
  std::unique_ptr<Reader<ActionStatus>> make_reader(Tag<ActionStatus>, ReaderHandlers<ActionStatus> h) override { return reader<ActionStatus>(2, std::move(h)); }
  std::unique_ptr<Reader<AgentInfo>> make_reader(Tag<AgentInfo>, ReaderHandlers<AgentInfo> h) override { return reader<AgentInfo>(3, std::move(h)); }
  std::unique_ptr<Reader<PlanStatus>> make_reader(Tag<PlanStatus>, ReaderHandlers<PlanStatus> h) override { return reader<PlanStatus>(4, std::move(h)); }
  std::unique_ptr<Reader<PlanRequest>> make_reader(Tag<PlanRequest>, ReaderHandlers<PlanRequest> h) override { return reader<PlanRequest>(5, std::move(h)); }
  std::unique_ptr<Reader<RequestReply>> make_reader(Tag<RequestReply>, ReaderHandlers<RequestReply> h) override { return reader<RequestReply>(6, std::move(h)); }
  std::unique_ptr<Reader<RunControl>> make_reader(Tag<RunControl>, ReaderHandlers<RunControl> h) override { return reader<RunControl>(7, std::move(h)); }
  std::unique_ptr<Reader<DaemonInfo>> make_reader(Tag<DaemonInfo>, ReaderHandlers<DaemonInfo> h) override { return reader<DaemonInfo>(8, std::move(h)); }
  std::unique_ptr<Reader<KnowledgeState>> make_reader(Tag<KnowledgeState>, ReaderHandlers<KnowledgeState> h) override { return reader<KnowledgeState>(9, std::move(h)); }

 private:
  dds_entity_t make_topic(const dds_topic_descriptor_t* desc, const char* name) {
    const dds_entity_t t = dds_create_topic(participant_, desc, name, nullptr, nullptr);
    check(t, std::string("cannot create topic ") + name);
    return t;
  }
  template <class T>
  dds_entity_t topic(int index) {
    std::lock_guard lock(topics_mutex_);
    if (!topics_[index]) topics_[index] = make_topic(Wire<T>::desc(), Topic<T>::spec.name);
    return topics_[index];
  }
  // A publisher (subscriber) in other partitions than the fleet's, made once per list: an
  // agent's channel (Bus::call_writer_to). Deleted with the participant.
  dds_entity_t in_partitions(std::map<std::vector<std::string>, dds_entity_t>& made, const std::vector<std::string>& partitions,
                             dds_entity_t (*make)(dds_entity_t, const dds_qos_t*, const dds_listener_t*)) {
    std::lock_guard lock(topics_mutex_);
    if (auto it = made.find(partitions); it != made.end()) return it->second;
    std::vector<const char*> names;
    for (const auto& p : partitions) names.push_back(p.c_str());
    Qos qos;
    dds_qset_partition(qos.q, static_cast<uint32_t>(names.size()), names.data());
    const dds_entity_t e = make(participant_, qos.q, nullptr);
    check(e, "cannot create a publisher or subscriber in partition " + partitions.front());
    made.emplace(partitions, e);
    return e;
  }

  template <class T>
  std::unique_ptr<Writer<T>> writer(int index) {
    return std::make_unique<CycloneWriter<T>>(publisher_, topic<T>(index), options_.lease);
  }
  template <class T>
  std::unique_ptr<Reader<T>> reader(int index, ReaderHandlers<T> handlers) {
    return std::make_unique<CycloneReader<T>>(subscriber_, topic<T>(index), std::move(handlers), options_.lease, senders_.get());
  }

  BusOptions options_;
  std::unique_ptr<SenderCheck> senders_;
  dds_entity_t participant_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t subscriber_ = 0;
  std::mutex topics_mutex_;
  dds_entity_t topics_[10] = {};
  std::map<std::vector<std::string>, dds_entity_t> publishers_;
  std::map<std::vector<std::string>, dds_entity_t> subscribers_;
};

}  // namespace

std::unique_ptr<Bus> make_cyclonedds_bus(const BusOptions& options) { return std::make_unique<CycloneBus>(options); }

}  // namespace parex::bus

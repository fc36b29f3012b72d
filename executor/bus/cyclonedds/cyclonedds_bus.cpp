// The Cyclone DDS 0.10 backend of the bus (C API). The only file that includes Cyclone headers.
#include <filesystem>
#include <dds/dds.h>
#include <malloc.h>

#include <atomic>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <vector>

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
  // `w` borrows from `s` and from `args` (which must outlive it).
  static void fill(parex_Call& w, const Call& s, const StringSeqView& args) {
    put(w.run_id, s.run_id);
    w.step_id = s.step_id;
    put(w.call_id, s.call_id);
    w.kind = static_cast<int32_t>(s.kind);
    put(w.action, s.action);
    w.args = args.seq;
    w.expected_duration = s.expected_duration;
    put(w.target_agent, s.target_agent);
  }
  template <class F>
  static void with_wire(const Call& s, F&& f) {
    parex_Call w{};
    const StringSeqView args(s.args);
    fill(w, s, args);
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

template <> struct Wire<CallBatch> {
  using type = parex_CallBatch;
  static const dds_topic_descriptor_t* desc() { return &parex_CallBatch_desc; }
  template <class F>
  static void with_wire(const CallBatch& s, F&& f) {
    parex_CallBatch w{};
    put(w.run_id, s.run_id);
    put(w.target_agent, s.target_agent);
    std::vector<StringSeqView> args;
    args.reserve(s.calls.size());
    std::vector<parex_Call> calls(s.calls.size());
    for (std::size_t i = 0; i < calls.size(); ++i) {
      args.emplace_back(s.calls[i].args);  // reserved: the views do not move
      Wire<Call>::fill(calls[i], s.calls[i], args.back());
    }
    w.calls._maximum = w.calls._length = static_cast<uint32_t>(calls.size());
    w.calls._buffer = calls.data();
    w.calls._release = false;
    f(&w);
  }
  static CallBatch from(const parex_CallBatch& w) {
    CallBatch s{get(w.run_id), get(w.target_agent), {}};
    s.calls.reserve(w.calls._length);
    for (uint32_t i = 0; i < w.calls._length; ++i) s.calls.push_back(Wire<Call>::from(w.calls._buffer[i]));
    return s;
  }
};

template <> struct Wire<BidBatch> {
  using type = parex_BidBatch;
  static const dds_topic_descriptor_t* desc() { return &parex_BidBatch_desc; }
  template <class F>
  static void with_wire(const BidBatch& s, F&& f) {
    parex_BidBatch w{};
    put(w.run_id, s.run_id);
    put(w.agent_id, s.agent_id);
    std::vector<parex_BidItem> bids(s.bids.size());
    for (std::size_t i = 0; i < bids.size(); ++i) {
      bids[i].step_id = s.bids[i].step_id;
      put(bids[i].call_id, s.bids[i].call_id);
      bids[i].cost = s.bids[i].cost;
    }
    w.bids._maximum = w.bids._length = static_cast<uint32_t>(bids.size());
    w.bids._buffer = bids.data();
    w.bids._release = false;
    f(&w);
  }
  static BidBatch from(const parex_BidBatch& w) {
    BidBatch s{get(w.run_id), get(w.agent_id), {}};
    for (uint32_t i = 0; i < w.bids._length; ++i) s.bids.push_back(BidItem{w.bids._buffer[i].step_id, get(w.bids._buffer[i].call_id), w.bids._buffer[i].cost});
    return s;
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
    w.action = borrow(s.action);
    f(&w);
  }
  static ActionStatus from(const parex_ActionStatus& w) {
    return ActionStatus{get(w.run_id), w.step_id, get(w.call_id), static_cast<ActionState>(w.state),
                        get(w.agent_id), w.progress, w.start_time, w.end_time, w.work_time,
                        w.message ? w.message : "", w.action ? w.action : ""};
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
    put(w.parex_version, s.parex_version);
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
    s.parex_version = get(w.parex_version);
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
    w.text = borrow(s.text);
    f(&w);
  }
  static RunControl from(const parex_RunControl& w) {
    return RunControl{get(w.request_id), get(w.daemon), get(w.run_id), static_cast<ControlCommand>(w.command), w.text ? w.text : ""};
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
    put(w.parex_version, s.parex_version);
    f(&w);
  }
  static DaemonInfo from(const parex_DaemonInfo& w) {
    return DaemonInfo{get(w.name), get(w.host), w.pid, w.max_runs, get(w.running), get(w.queued), w.runs_finished, w.started, get(w.parex_version)};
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
  // docs/dds.md, interoperability 4: XCDR1 only.
  dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  // Writers offer their lease; readers request none in particular, so any lease matches.
  if (spec.liveliness_lease && writer) {
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(lease.count()));
  }
}

// --- renewal ---------------------------------------------------------------------------------
// Cyclone DDS 0.10.2 never frees the key map entry of an instance its writer history held
// (eclipse-cyclonedds#1487, fixed upstream after 0.10.2): a daemon that writes run after run
// grows. Deleting the process's last participant of the domain frees the domain and its key
// map. Bus::renew() does that and makes every reader and writer again, in place: they outlive
// their vendor entities.

// A reader or writer of the bus: its vendor entity goes with the participant (detach) and is
// made again on the next one (attach).
class Renewable {
 public:
  virtual ~Renewable() = default;
  virtual void attach() = 0;  // makes the vendor entity on the bus's participant; throws BusError
  virtual void detach() = 0;  // the vendor entity is about to go with its participant
};

// What readers and writers are made on: the bus's participant of the moment.
class Home {
 public:
  virtual ~Home() = default;
  virtual const BusOptions& home_options() const = 0;
  virtual dds_entity_t topic(const dds_topic_descriptor_t* desc, const char* name) = 0;
  // The fleet's publisher (subscriber) for an empty list, else one in those partitions.
  virtual dds_entity_t publisher(const std::vector<std::string>& partitions) = 0;
  virtual dds_entity_t subscriber(const std::vector<std::string>& partitions) = 0;
  virtual SenderCheck* senders() = 0;
  // Enrolls an entity and attaches it, unless a renewal is under way: that attaches it when the
  // new participant is up (an entity made by a DDS callback must not wait for the renewal,
  // which waits for the callbacks).
  virtual void enroll(Renewable* e) = 0;
  // Before an entity is destroyed: waits for a renewal under way (no callback destroys one).
  virtual void leave(Renewable* e) = 0;
};

// --- writer and reader --------------------------------------------------------------------

template <class T>
class CycloneWriter final : public Writer<T>, public Renewable {
 public:
  // `depth`: another keep-last depth than the topic's (0: the topic's). `partitions`: empty for
  // the fleet's.
  CycloneWriter(Home& home, std::vector<std::string> partitions, int depth = 0)
      : home_(home), partitions_(std::move(partitions)), depth_(depth),
        keeps_(home.home_options().renewable && Topic<T>::spec.durability == Durability::transient_local) {
    home_.enroll(this);
  }
  ~CycloneWriter() override {
    home_.leave(this);
    std::lock_guard lock(mutex_);
    if (writer_) dds_delete(writer_);
  }

  void write(const T& sample) override {
    validate(sample);
    std::lock_guard lock(mutex_);
    // What a renewal writes again: the last sample of each instance (the topic's history).
    if (keeps_) kept_.insert_or_assign(instance_key(sample), sample);
    if (writer_) {
      write_now(sample);
    } else if (!keeps_) {
      // Written once the renewal has made the writer again. Bounded: a renewal that failed
      // leaves the writer detached for good, and a volatile topic's oldest samples go first.
      if (held_.size() >= kMostHeld) held_.erase(held_.begin());
      held_.push_back(sample);
    }
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    const dds_entity_t w = handle();
    return w && dds_wait_for_acks(w, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  int matched_readers() const override {
    const dds_entity_t w = handle();
    dds_publication_matched_status_t st{};
    if (!w || dds_get_publication_matched_status(w, &st) < 0) return 0;
    return static_cast<int>(st.current_count);
  }

  void attach() override {
    Qos qos;
    TopicSpec spec = Topic<T>::spec;
    if (depth_ > 0) spec.history_depth = depth_;
    apply_common(qos.q, spec, home_.home_options().lease, true);
    // docs/dds.md, interoperability 2: late joiners get only the durability-service depth of history.
    dds_qset_durability_service(qos.q, 0, DDS_HISTORY_KEEP_LAST, spec.history_depth,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    const dds_entity_t w = dds_create_writer(home_.publisher(partitions_), home_.topic(Wire<T>::desc(), spec.name), qos.q, nullptr);
    check(w, std::string("cannot create a writer on ") + spec.name);
    std::lock_guard lock(mutex_);
    writer_ = w;
    for (const auto& [key, sample] : kept_) write_now(sample);
    for (const auto& sample : held_) write_now(sample);
    held_.clear();
  }
  void detach() override {
    std::lock_guard lock(mutex_);
    writer_ = 0;
  }

 private:
  dds_entity_t handle() const {
    std::lock_guard lock(mutex_);
    return writer_;
  }
  void write_now(const T& sample) {
    Wire<T>::with_wire(sample, [&](const typename Wire<T>::type* w) {
      check(dds_write(writer_, w), std::string("write on ") + Topic<T>::spec.name);
    });
  }

  static constexpr std::size_t kMostHeld = 4096;

  Home& home_;
  const std::vector<std::string> partitions_;
  const int depth_;
  const bool keeps_;  // transient-local on a renewable bus
  mutable std::mutex mutex_;
  dds_entity_t writer_ = 0;       // 0 while detached
  std::map<std::string, T> kept_; // by instance
  std::vector<T> held_;           // volatile samples written while detached
};

template <class T>
class CycloneReader final : public Reader<T>, public Renewable {
 public:
  CycloneReader(Home& home, std::vector<std::string> partitions, ReaderHandlers<T> handlers)
      : home_(home), partitions_(std::move(partitions)), handlers_(std::move(handlers)), senders_(home.senders()) {
    home_.enroll(this);
  }
  // dds_delete waits for listener callbacks in progress to finish.
  ~CycloneReader() override {
    home_.leave(this);
    if (const dds_entity_t r = reader_.load()) dds_delete(r);
  }

  int matched_writers() const override {
    const dds_entity_t r = reader_.load();
    dds_subscription_matched_status_t st{};
    if (!r || dds_get_subscription_matched_status(r, &st) < 0) return 0;
    return static_cast<int>(st.current_count);
  }

  void attach() override {
    {
      // The writers of the old participant's domain are not this one's: their handles mean
      // nothing here, and those still there are matched (and their history sent) again.
      std::lock_guard lock(senders_mutex_);
      senders_of_.clear();
    }
    losses_.clear();
    Qos qos;
    apply_common(qos.q, Topic<T>::spec, home_.home_options().lease, false);
    if (handlers_.skip_own) dds_qset_ignorelocal(qos.q, DDS_IGNORELOCAL_PARTICIPANT);
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &CycloneReader::on_data_available);
    dds_lset_liveliness_changed(listener, &CycloneReader::on_liveliness_changed);
    if (senders_) dds_lset_subscription_matched(listener, &CycloneReader::on_matched);
    const dds_entity_t r = dds_create_reader(home_.subscriber(partitions_), home_.topic(Wire<T>::desc(), Topic<T>::spec.name), qos.q, listener);
    dds_delete_listener(listener);
    check(r, std::string("cannot create a reader on ") + Topic<T>::spec.name);
    reader_ = r;
  }
  void detach() override { reader_ = 0; }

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

  Home& home_;
  const std::vector<std::string> partitions_;
  ReaderHandlers<T> handlers_;
  SenderCheck* senders_;  // null on a plain domain
  std::mutex senders_mutex_;
  std::map<dds_instance_handle_t, GuidHead> senders_of_;
  std::atomic<dds_entity_t> reader_{0};  // 0 while detached
  WriterLossTracker<T> losses_;
};

// --- participant ----------------------------------------------------------------------------

class CycloneBus final : public Bus, public Home {
 public:
  explicit CycloneBus(const BusOptions& options) : options_(options) {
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
      dds_qos_t* q = participant_qos_.q;
      dds_qset_prop(q, "dds.sec.auth.library.path", lib("dds_security_auth").c_str());
      dds_qset_prop(q, "dds.sec.auth.library.init", "init_authentication");
      dds_qset_prop(q, "dds.sec.auth.library.finalize", "finalize_authentication");
      dds_qset_prop(q, "dds.sec.crypto.library.path", lib("dds_security_crypto").c_str());
      dds_qset_prop(q, "dds.sec.crypto.library.init", "init_crypto");
      dds_qset_prop(q, "dds.sec.crypto.library.finalize", "finalize_crypto");
      dds_qset_prop(q, "dds.sec.access.library.path", lib("dds_security_ac").c_str());
      dds_qset_prop(q, "dds.sec.access.library.init", "init_access_control");
      dds_qset_prop(q, "dds.sec.access.library.finalize", "finalize_access_control");
      dds_qset_prop(q, "dds.sec.auth.identity_ca", sf.identity_ca.c_str());
      dds_qset_prop(q, "dds.sec.auth.identity_certificate", sf.certificate.c_str());
      dds_qset_prop(q, "dds.sec.auth.private_key", sf.private_key.c_str());
      dds_qset_prop(q, "dds.sec.access.permissions_ca", sf.permissions_ca.c_str());
      dds_qset_prop(q, "dds.sec.access.governance", sf.governance.c_str());
      dds_qset_prop(q, "dds.sec.access.permissions", sf.permissions.c_str());
      senders_ = std::make_unique<SenderCheck>();
    }
    make_participant();
  }
  ~CycloneBus() override { dds_delete(participant_); }

  Vendor vendor() const override { return Vendor::cyclonedds; }
  const BusOptions& options() const override { return options_; }

  bool renew() override {
    if (!options_.renewable) return false;
    dds_entity_t old = 0;
    {
      std::lock_guard lock(enrolled_mutex_);
      if (renewing_) return false;  // another thread is renewing it now
      renewing_ = true;
      for (Renewable* e : enrolled_) e->detach();
      old = participant_;
      std::lock_guard places(places_mutex_);
      participant_ = publisher_ = subscriber_ = 0;
      topics_.clear();
      publishers_.clear();
      subscribers_.clear();
    }
    // Deletes every reader and writer of it (waiting for their callbacks in progress) and, it
    // being the process's last participant of the domain, the domain and its key map.
    dds_delete(old);
    std::lock_guard lock(enrolled_mutex_);
    try {
      make_participant();
      for (Renewable* e : enrolled_) e->attach();
    } catch (...) {
      renewing_ = false;  // what is not attached stays silent; the error says why
      renewed_.notify_all();
      throw;
    }
    renewing_ = false;
    ++renewals_;
    renewed_.notify_all();
    // The old domain's memory is free now, spread over the malloc arenas of the threads that
    // used it (Cyclone DDS's own, which are gone): give back what the heap need not hold.
    malloc_trim(0);
    return true;
  }
  int renewals() const override {
    std::lock_guard lock(enrolled_mutex_);
    return renewals_;
  }

 protected:
  std::unique_ptr<Writer<Call>> make_writer(Tag<Call>) override { return writer<Call>(); }
  std::unique_ptr<Writer<Bid>> make_writer(Tag<Bid>) override { return writer<Bid>(); }
  std::unique_ptr<Writer<ActionStatus>> make_writer(Tag<ActionStatus>) override { return writer<ActionStatus>(); }
  std::unique_ptr<Writer<AgentInfo>> make_writer(Tag<AgentInfo>) override { return writer<AgentInfo>(); }
  std::unique_ptr<Writer<PlanStatus>> make_writer(Tag<PlanStatus>) override { return writer<PlanStatus>(); }
  std::unique_ptr<Writer<PlanRequest>> make_writer(Tag<PlanRequest>) override { return writer<PlanRequest>(); }
  std::unique_ptr<Writer<RequestReply>> make_writer(Tag<RequestReply>) override { return writer<RequestReply>(); }
  std::unique_ptr<Writer<RunControl>> make_writer(Tag<RunControl>) override { return writer<RunControl>(); }
  std::unique_ptr<Writer<DaemonInfo>> make_writer(Tag<DaemonInfo>) override { return writer<DaemonInfo>(); }
  std::unique_ptr<Writer<KnowledgeState>> make_writer(Tag<KnowledgeState>) override { return writer<KnowledgeState>(); }
  std::unique_ptr<Reader<Call>> make_reader(Tag<Call>, ReaderHandlers<Call> h) override { return reader<Call>(std::move(h)); }
  std::unique_ptr<Writer<Call>> make_writer_in(Tag<Call>, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneWriter<Call>>(*this, partitions, Topic<Call>::channel_depth);
  }
  std::unique_ptr<Reader<Call>> make_reader_in(Tag<Call>, ReaderHandlers<Call> h, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneReader<Call>>(*this, partitions, std::move(h));
  }
  std::unique_ptr<Reader<Bid>> make_reader(Tag<Bid>, ReaderHandlers<Bid> h) override { return reader<Bid>(std::move(h)); }
  std::unique_ptr<Writer<BidBatch>> make_writer(Tag<BidBatch>) override { return writer<BidBatch>(); }
  std::unique_ptr<Reader<BidBatch>> make_reader(Tag<BidBatch>, ReaderHandlers<BidBatch> h) override { return reader<BidBatch>(std::move(h)); }
  std::unique_ptr<Writer<CallBatch>> make_writer_in(Tag<CallBatch>, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneWriter<CallBatch>>(*this, partitions);
  }
  std::unique_ptr<Reader<CallBatch>> make_reader_in(Tag<CallBatch>, ReaderHandlers<CallBatch> h, const std::vector<std::string>& partitions) override {
    return std::make_unique<CycloneReader<CallBatch>>(*this, partitions, std::move(h));
  }
  std::unique_ptr<Reader<ActionStatus>> make_reader(Tag<ActionStatus>, ReaderHandlers<ActionStatus> h) override { return reader<ActionStatus>(std::move(h)); }
  std::unique_ptr<Reader<AgentInfo>> make_reader(Tag<AgentInfo>, ReaderHandlers<AgentInfo> h) override { return reader<AgentInfo>(std::move(h)); }
  std::unique_ptr<Reader<PlanStatus>> make_reader(Tag<PlanStatus>, ReaderHandlers<PlanStatus> h) override { return reader<PlanStatus>(std::move(h)); }
  std::unique_ptr<Reader<PlanRequest>> make_reader(Tag<PlanRequest>, ReaderHandlers<PlanRequest> h) override { return reader<PlanRequest>(std::move(h)); }
  std::unique_ptr<Reader<RequestReply>> make_reader(Tag<RequestReply>, ReaderHandlers<RequestReply> h) override { return reader<RequestReply>(std::move(h)); }
  std::unique_ptr<Reader<RunControl>> make_reader(Tag<RunControl>, ReaderHandlers<RunControl> h) override { return reader<RunControl>(std::move(h)); }
  std::unique_ptr<Reader<DaemonInfo>> make_reader(Tag<DaemonInfo>, ReaderHandlers<DaemonInfo> h) override { return reader<DaemonInfo>(std::move(h)); }
  std::unique_ptr<Reader<KnowledgeState>> make_reader(Tag<KnowledgeState>, ReaderHandlers<KnowledgeState> h) override { return reader<KnowledgeState>(std::move(h)); }

 private:
  // Home
  const BusOptions& home_options() const override { return options_; }
  SenderCheck* senders() override { return senders_.get(); }
  // Topics are made when first used: under DDS Security, Cyclone DDS refuses to create a
  // topic the participant's permissions neither publish nor subscribe to.
  dds_entity_t topic(const dds_topic_descriptor_t* desc, const char* name) override {
    std::lock_guard lock(places_mutex_);
    auto& t = topics_[name];
    if (!t) {
      t = dds_create_topic(participant_, desc, name, nullptr, nullptr);
      if (t < 0) {
        const dds_return_t rc = t;
        t = 0;
        check(rc, std::string("cannot create topic ") + name);
      }
    }
    return t;
  }
  dds_entity_t publisher(const std::vector<std::string>& partitions) override {
    return partitions.empty() ? publisher_ : in_partitions(publishers_, partitions, dds_create_publisher);
  }
  dds_entity_t subscriber(const std::vector<std::string>& partitions) override {
    return partitions.empty() ? subscriber_ : in_partitions(subscribers_, partitions, dds_create_subscriber);
  }
  void enroll(Renewable* e) override {
    std::lock_guard lock(enrolled_mutex_);
    if (!renewing_) e->attach();  // throws before it is enrolled
    enrolled_.insert(e);
  }
  void leave(Renewable* e) override {
    std::unique_lock lock(enrolled_mutex_);
    renewed_.wait(lock, [&] { return !renewing_; });
    enrolled_.erase(e);
  }

  void make_participant() {
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(options_.domain_id), participant_qos_.q, nullptr);
    check(participant_, "cannot create a participant on domain " + std::to_string(options_.domain_id) +
                            (options_.security.empty() ? "" : " with the credentials of " + options_.security + " (Cyclone DDS logs why above)"));
    try {
      Qos qos;
      if (!options_.partition.empty()) dds_qset_partition1(qos.q, options_.partition.c_str());
      publisher_ = dds_create_publisher(participant_, qos.q, nullptr);
      check(publisher_, "cannot create a publisher");
      subscriber_ = dds_create_subscriber(participant_, qos.q, nullptr);
      check(subscriber_, "cannot create a subscriber");
    } catch (...) {
      dds_delete(participant_);
      participant_ = 0;
      throw;
    }
  }
  // A publisher (subscriber) in other partitions than the fleet's, made once per list: an
  // agent's channel (Bus::call_writer_to). Deleted with the participant.
  dds_entity_t in_partitions(std::map<std::vector<std::string>, dds_entity_t>& made, const std::vector<std::string>& partitions,
                             dds_entity_t (*make)(dds_entity_t, const dds_qos_t*, const dds_listener_t*)) {
    std::lock_guard lock(places_mutex_);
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
  std::unique_ptr<Writer<T>> writer() {
    return std::make_unique<CycloneWriter<T>>(*this, std::vector<std::string>{});
  }
  template <class T>
  std::unique_ptr<Reader<T>> reader(ReaderHandlers<T> handlers) {
    return std::make_unique<CycloneReader<T>>(*this, std::vector<std::string>{}, std::move(handlers));
  }

  BusOptions options_;
  Qos participant_qos_;  // kept for a renewal
  std::unique_ptr<SenderCheck> senders_;
  // The participant and what is made on it; renew() replaces them under both locks.
  std::mutex places_mutex_;
  dds_entity_t participant_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t subscriber_ = 0;
  std::map<std::string, dds_entity_t> topics_;
  std::map<std::vector<std::string>, dds_entity_t> publishers_;
  std::map<std::vector<std::string>, dds_entity_t> subscribers_;
  // Every reader and writer made on this bus, alive.
  mutable std::mutex enrolled_mutex_;
  std::condition_variable renewed_;
  std::set<Renewable*> enrolled_;
  bool renewing_ = false;
  int renewals_ = 0;
};

}  // namespace

std::unique_ptr<Bus> make_cyclonedds_bus(const BusOptions& options) { return std::make_unique<CycloneBus>(options); }

}  // namespace parex::bus

// Vendor selection and the bounds every writer checks before publishing.
#include "parex/bus/bus.hpp"

#include <algorithm>
#include <filesystem>
#include <string>

#include "backends.hpp"
#include "sender_check.hpp"

namespace parex::bus {

Vendor parse_vendor(std::string_view name) {
  if (name == "fastdds") return Vendor::fastdds;
  if (name == "cyclonedds") return Vendor::cyclonedds;
  throw BusError("unknown DDS vendor '" + std::string(name) + "': expected fastdds or cyclonedds");
}

const char* to_string(Vendor vendor) {
  return vendor == Vendor::fastdds ? "fastdds" : "cyclonedds";
}

std::unique_ptr<Bus> make_bus(Vendor vendor, const BusOptions& options) {
  if (options.domain_id < 0 || options.domain_id > 232) {
    throw BusError("DDS domain id " + std::to_string(options.domain_id) + " is out of range 0..232");
  }
  if (options.partition.size() > kIdMax) {
    throw BusError("partition name is longer than " + std::to_string(kIdMax) + " bytes");
  }
  if (options.lease.count() <= 0) throw BusError("liveliness lease must be positive");
  if (!options.security.empty()) {
    // Both vendors refuse such a certificate too, Fast DDS without saying why.
    const SecurityFiles files = security_files(options.security);
    const std::string problem = certificate_problem(files.certificate);
    if (!problem.empty()) throw BusError("DDS Security: the certificate " + files.certificate.substr(7) + " " + problem + " (parex-keys add --force renews it)");
  }
  return vendor == Vendor::fastdds ? make_fastdds_bus(options) : make_cyclonedds_bus(options);
}

std::string agent_channel(const std::string& partition, const std::string& agent_id) {
  if (agent_id.empty()) return {};
  if (agent_id != "*" && agent_id.find_first_of("*?[]\\") != std::string::npos) return {};
  return (partition.empty() ? std::string() : partition + "/") + "parex-to/" + agent_id;
}

std::unique_ptr<Writer<Call>> Bus::call_writer_to(const std::string& agent_id) {
  const std::string channel = agent_channel(options().partition, agent_id);
  if (channel.empty() || agent_id == "*") return nullptr;
  return make_writer_in(Tag<Call>{}, {channel});
}

namespace {

// parex/call and parex/calls read as one: what call_reader_for returns.
class CallsReader final : public Reader<Call> {
 public:
  CallsReader(std::unique_ptr<Reader<Call>> calls, std::unique_ptr<Reader<CallBatch>> batches)
      : calls_(std::move(calls)), batches_(std::move(batches)) {}
  ~CallsReader() override {
    batches_.reset();
    calls_.reset();
  }
  int matched_writers() const override { return calls_->matched_writers() + (batches_ ? batches_->matched_writers() : 0); }

 private:
  std::unique_ptr<Reader<Call>> calls_;
  std::unique_ptr<Reader<CallBatch>> batches_;
};

}  // namespace

std::unique_ptr<Reader<Call>> Bus::call_reader_for(ReaderHandlers<Call> handlers, const std::vector<std::string>& agent_ids,
                                                   std::function<void(const CallBatch&)> on_batch) {
  std::vector<std::string> partitions{options().partition};  // the fleet's calls ("": the default partition)
  std::vector<std::string> channels;
  for (const auto& id : agent_ids) {
    std::string channel = agent_channel(options().partition, id);
    if (!channel.empty() && std::find(channels.begin(), channels.end(), channel) == channels.end()) channels.push_back(std::move(channel));
  }
  partitions.insert(partitions.end(), channels.begin(), channels.end());
  std::unique_ptr<Reader<CallBatch>> batches;
  if (!channels.empty()) {
    ReaderHandlers<CallBatch> h;
    if (on_batch) {
      h.on_sample = std::move(on_batch);
    } else {
      h.on_sample = [each = handlers.on_sample](const CallBatch& b) {
        if (!each) return;
        for (const auto& c : b.calls) each(c);
      };
    }
    batches = make_reader_in(Tag<CallBatch>{}, std::move(h), channels);
  }
  auto calls = make_reader_in(Tag<Call>{}, std::move(handlers), partitions);
  return std::make_unique<CallsReader>(std::move(calls), std::move(batches));
}

std::unique_ptr<Writer<CallBatch>> Bus::batch_writer_to(const std::string& agent_id) {
  const std::string channel = agent_channel(options().partition, agent_id);
  if (channel.empty() || agent_id == "*") return nullptr;
  return make_writer_in(Tag<CallBatch>{}, {channel});
}

SecurityFiles security_files(const std::string& dir_name) {
  namespace fs = std::filesystem;
  const fs::path self = fs::absolute(dir_name);
  const fs::path fleet = self.parent_path();
  SecurityFiles f;
  auto need = [](const fs::path& p) {
    if (!fs::exists(p)) {
      throw BusError("DDS Security: " + p.string() + " is missing (parex-keys init DIR, then parex-keys add DIR NAME --role ..., make it)");
    }
    return "file://" + p.string();  // file:///abs/path: Fast DDS wants file://, Cyclone DDS takes it too
  };
  f.identity_ca = need(fleet / "identity_ca.pem");
  f.permissions_ca = need(fleet / "permissions_ca.pem");
  f.governance = need(fleet / "governance.p7s");
  f.certificate = need(self / "cert.pem");
  f.private_key = need(self / "key.pem");
  f.permissions = need(self / "permissions.p7s");
  return f;
}

namespace {

void check_id(const char* field, const std::string& value) {
  if (value.size() > kIdMax) {
    throw BusError(std::string(field) + " is " + std::to_string(value.size()) +
                   " bytes, over the wire bound of " + std::to_string(kIdMax));
  }
}

void check_text(const char* field, const std::string& value, std::size_t max) {
  if (value.size() > max) {
    throw BusError(std::string(field) + " is " + std::to_string(value.size()) + " bytes, over the wire bound of " +
                   std::to_string(max));
  }
}

}  // namespace

void validate(const Call& s) {
  check_id("call.run_id", s.run_id);
  check_id("call.call_id", s.call_id);
  check_id("call.action", s.action);
  check_id("call.target_agent", s.target_agent);
}

void validate(const Bid& s) {
  check_id("bid.run_id", s.run_id);
  check_id("bid.call_id", s.call_id);
  check_id("bid.agent_id", s.agent_id);
}

void validate(const CallBatch& s) {
  check_id("calls.run_id", s.run_id);
  check_id("calls.target_agent", s.target_agent);
  if (s.calls.size() > kBatchMax) {
    throw BusError("a call batch holds " + std::to_string(s.calls.size()) + " calls, over the bound of " + std::to_string(kBatchMax));
  }
  for (const auto& c : s.calls) validate(c);
}
void validate(const BidBatch& s) {
  check_id("bids.run_id", s.run_id);
  check_id("bids.agent_id", s.agent_id);
  if (s.bids.size() > kBatchMax) {
    throw BusError("a bid batch holds " + std::to_string(s.bids.size()) + " bids, over the bound of " + std::to_string(kBatchMax));
  }
  for (const auto& b : s.bids) check_id("bids.call_id", b.call_id);
}
void validate(const ActionStatus& s) {
  check_id("status.run_id", s.run_id);
  check_id("status.call_id", s.call_id);
  check_id("status.agent_id", s.agent_id);
}

void validate(const AgentInfo& s) {
  check_id("agent.agent_id", s.agent_id);
  check_id("agent.run_id", s.run_id);
  for (const auto& c : s.capabilities) check_id("agent.capability.action", c.action);
  check_text("agent.parex_version", s.parex_version, kVersionMax);
}

void validate(const PlanStatus& s) { check_id("plan.run_id", s.run_id); }

void validate(const PlanRequest& s) {
  check_id("request.request_id", s.request_id);
  check_id("request.daemon", s.daemon);
  check_id("request.client", s.client);
  check_id("request.mode", s.mode);
  check_id("request.builder", s.builder);
  check_text("request.domain", s.domain, kTextMax);
  check_text("request.problem", s.problem, kTextMax);
  check_text("request.plan", s.plan, kTextMax);
  check_text("request.domain_name", s.domain_name, 4096);
  check_text("request.problem_name", s.problem_name, 4096);
  check_text("request.plan_name", s.plan_name, 4096);
}

void validate(const RequestReply& s) {
  check_id("reply.request_id", s.request_id);
  check_id("reply.daemon", s.daemon);
  check_id("reply.run_id", s.run_id);
}

void validate(const RunControl& s) {
  check_id("control.request_id", s.request_id);
  check_id("control.daemon", s.daemon);
  check_id("control.run_id", s.run_id);
  check_text("control.text", s.text, kTextMax);
}

void validate(const DaemonInfo& s) {
  check_id("daemon.name", s.name);
  check_id("daemon.host", s.host);
  for (const auto& r : s.running) check_id("daemon.running", r);
  for (const auto& r : s.queued) check_id("daemon.queued", r);
  check_text("daemon.parex_version", s.parex_version, kVersionMax);
}

void validate(const KnowledgeState& s) { check_id("facts.run_id", s.run_id); }

std::string instance_key(const ActionStatus& s) { return s.run_id + "#" + std::to_string(s.step_id); }
std::string instance_key(const AgentInfo& s) { return s.agent_id; }
std::string instance_key(const PlanStatus& s) { return s.run_id; }
std::string instance_key(const Call&) { return {}; }
std::string instance_key(const Bid&) { return {}; }
std::string instance_key(const CallBatch&) { return {}; }
std::string instance_key(const BidBatch&) { return {}; }
std::string instance_key(const PlanRequest&) { return {}; }
std::string instance_key(const RequestReply& s) { return s.request_id; }
std::string instance_key(const RunControl&) { return {}; }
std::string instance_key(const DaemonInfo& s) { return s.name; }
std::string instance_key(const KnowledgeState& s) { return s.run_id; }

}  // namespace parex::bus

// Node statuses for Groot2, and the .btlog file. See groot.hpp.
#include "parex/bt/groot.hpp"

#include <algorithm>
#include <stdexcept>

namespace parex::bt {

namespace {

using GK = GrootNode::Kind;
using S = GrootStatus;

struct Evaluator {
  const GrootTree& tree;
  const std::vector<StepRecord>& steps;
  std::vector<GrootStatus>& out;

  const StepRecord* step(const GrootNode& n) const {
    if (n.step < 0 || static_cast<std::size_t>(n.step) >= steps.size()) return nullptr;
    return &steps[static_cast<std::size_t>(n.step)];
  }

  // The parts of an action unit, from its step's record.
  GrootStatus part(const GrootNode& n) const {
    const StepRecord* r = step(n);
    if (!r) return S::idle;
    const bool started = r->start >= 0, done = r->done >= 0, ended = r->end >= 0;
    const bool failed = r->state == StepState::failed, cancelled = r->state == StepState::cancelled;
    switch (n.kind) {
      case GK::check_start:
        if (started) return S::success;
        return failed ? S::failure : S::idle;
      case GK::apply_start: return started ? S::success : S::idle;
      case GK::execute:
      case GK::watch:
      case GK::unit_parallel:
        if (!started) return S::idle;
        if (done) return S::success;
        if (failed) return n.kind == GK::watch ? S::idle : S::failure;
        if (cancelled) return S::idle;
        return S::running;
      case GK::hold:
        if (ended) return S::success;
        return done && !failed && !cancelled ? S::running : S::idle;
      case GK::check_end:
        if (ended) return S::success;
        return done && failed ? S::failure : S::idle;
      case GK::apply_end: return ended ? S::success : S::idle;
      case GK::unit:
      case GK::singleton:
        if (r->state == StepState::succeeded) return S::success;
        if (failed) return S::failure;
        if (cancelled) return S::idle;
        return started ? S::running : S::idle;
      default: return S::idle;
    }
  }

  // `reached`: the tree would tick this node now.
  GrootStatus eval(int i, bool reached) {
    const GrootNode& n = tree.nodes[static_cast<std::size_t>(i)];
    GrootStatus s = S::idle;
    switch (n.kind) {
      case GK::always_success: s = reached ? S::success : S::idle; break;
      case GK::wait: {
        const StepRecord* r = step(n);
        const bool met = r && (n.wait_for == WaitFor::started ? r->start >= 0 : r->state == StepState::succeeded);
        const bool never = r && (r->state == StepState::failed || r->state == StepState::cancelled);
        s = met ? S::success : never ? S::failure : reached ? S::running : S::idle;
        break;
      }
      case GK::sequence:
      case GK::parallel: {
        bool all = true, any_fail = false, any_active = false, ok_so_far = true;
        for (int c : n.children) {
          const GrootStatus cs = eval(c, reached && (n.kind == GK::parallel || ok_so_far));
          all = all && cs == S::success;
          any_fail = any_fail || cs == S::failure;
          any_active = any_active || cs != S::idle;
          ok_so_far = ok_so_far && cs == S::success;
        }
        s = any_fail ? S::failure : all ? S::success : (reached || any_active) ? S::running : S::idle;
        break;
      }
      default:
        for (int c : n.children) eval(c, reached);
        s = part(n);
    }
    out[static_cast<std::size_t>(i)] = s;
    return s;
  }
};

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int b = 0; b < bytes; ++b) out += static_cast<char>((v >> (8 * b)) & 0xFF);
}

}  // namespace

std::vector<GrootStatus> groot_statuses(const GrootTree& tree, const std::vector<StepRecord>& steps, bool started) {
  std::vector<GrootStatus> out(tree.nodes.size(), S::idle);
  if (tree.nodes.empty()) return out;
  Evaluator e{tree, steps, out};
  e.eval(0, started);  // node 0 (uid 1) is the root
  return out;
}

GrootStatusBook::GrootStatusBook(const GrootTree& tree)
    : tree_(tree), now_(tree.nodes.size(), S::idle), shown_(tree.nodes.size(), 0) {}

std::vector<GrootStatusBook::Transition> GrootStatusBook::update(const std::vector<StepRecord>& steps, bool started) {
  std::vector<Transition> changes;
  const auto next = groot_statuses(tree_, steps, started);
  for (std::size_t i = 0; i < next.size(); ++i) {
    if (next[i] == now_[i]) continue;
    changes.push_back({static_cast<std::uint16_t>(i + 1), next[i]});
    shown_[i] = next[i] == S::idle ? static_cast<std::uint8_t>(10 + static_cast<int>(now_[i])) : static_cast<std::uint8_t>(next[i]);
    now_[i] = next[i];
  }
  return changes;
}

std::string GrootStatusBook::status_buffer() const {
  std::string out;
  out.reserve(3 * shown_.size());
  for (std::size_t i = 0; i < shown_.size(); ++i) {
    put_le(out, i + 1, 2);
    out += static_cast<char>(shown_[i]);
  }
  return out;
}

BtLogWriter::BtLogWriter(const std::string& path, const std::string& xml) : path_(path) {
  if (path.size() < 6 || path.substr(path.size() - 6) != ".btlog") throw std::runtime_error(path + ": a Groot2 log file must end in .btlog");
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path + ": cannot write");
  std::string head = "BTCPP4-FileLogger2";
  head += static_cast<char>(1);
  put_le(head, static_cast<std::uint32_t>(xml.size()), 4);
  head += xml;
  first_ = std::chrono::system_clock::now();
  put_le(head, static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(first_.time_since_epoch()).count()), 8);
  out_.write(head.data(), static_cast<std::streamsize>(head.size()));
  out_.flush();
}

void BtLogWriter::write(const std::vector<GrootStatusBook::Transition>& transitions, double seconds) {
  if (transitions.empty() || !out_.is_open()) return;
  const auto us = static_cast<std::uint64_t>(std::max(0.0, seconds) * 1e6);
  std::string rec;
  for (const auto& t : transitions) {
    put_le(rec, us, 6);
    put_le(rec, t.uid, 2);
    rec += static_cast<char>(t.status);
  }
  out_.write(rec.data(), static_cast<std::streamsize>(rec.size()));
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": cannot write");
}

void BtLogWriter::close() {
  if (out_.is_open()) out_.close();
}

}  // namespace parex::bt

// The fleet simulator (fleet_sim.hpp): the policy's decisions carried over a discrete-event
// queue to simulated agents and back.
#include "parex/dispatch/fleet_sim.hpp"

#include <algorithm>

#include "dispatch_internal.hpp"

namespace parex::dispatch {

FleetSimulator::FleetSimulator(const std::vector<SimAgentSpec>& agents, FleetSimOptions options)
    : options_(std::move(options)),
      policy_(views_, options_.dispatch, [this] { return now_; }, [](const std::string&) { return true; }) {
  for (const auto& spec : agents) {
    AgentView v;
    v.id = spec.id;
    v.capabilities = spec.capabilities;
    v.concurrency = std::max(1, spec.concurrency);
    v.answered = v.answered_ping = true;
    views_[spec.id] = v;
    agents_[spec.id] = Agent{spec, {}};
  }
}

void FleetSimulator::begin(int steps, std::vector<std::vector<int>> after) { policy_.begin(steps, std::move(after)); }

void FleetSimulator::send(double delay, Message m) { queue_.push({now_ + delay, seq_++, std::move(m)}); }

void FleetSimulator::wake_at(double t) {
  if (t <= now_ || !timers_.insert(t).second) return;
  Message m;
  m.kind = Message::Kind::timer;
  queue_.push({t, seq_++, m});
}

std::optional<bt::StepEvent> FleetSimulator::wait() {
  for (;;) {
    if (!ready_.empty()) {
      bt::StepEvent e = std::move(ready_.front());
      ready_.pop_front();
      return e;
    }
    // The messages of this instant first; then the auctions they closed are awarded together
    // (the DDS dispatcher awards those closed by one batch of events so), and the auctions
    // ahead that waited for them are opened.
    if (queue_.empty() || queue_.top().time > now_) {
      if (!closed_.empty()) {
        award_closed();
        continue;
      }
      if (!prepared_.empty() && !auctions_at_start()) {
        release_prepared();
        continue;
      }
    }
    if (queue_.empty()) return std::nullopt;
    const Scheduled s = queue_.top();
    queue_.pop();
    now_ = std::max(now_, s.time);
    handle(s.message);
  }
}

// --- the agents ---

double FleetSimulator::backlog(const Agent& a) const {
  // As parex-agent: held work is not ahead of a step that starts now; with a free slot, none is.
  double total = 0.0;
  int active = 0;
  for (const auto& w : a.work) {
    if (w.held) continue;
    ++active;
    total += w.running ? std::max(0.0, w.call.expected_duration - (now_ - w.started)) : w.call.expected_duration;
  }
  const int slots = std::max(1, a.spec.concurrency);
  return active < slots ? 0.0 : total / slots;
}

void FleetSimulator::run_next(Agent& a) {
  int running = 0;
  for (const auto& w : a.work) running += w.running;
  for (auto& w : a.work) {
    if (running >= std::max(1, a.spec.concurrency)) return;
    if (w.held || w.running) continue;
    w.running = true;
    w.started = now_;
    ++running;
    ++starts_[w.call.step];
    Message r;
    r.kind = Message::Kind::running;
    r.agent = a.spec.id;
    r.step = w.call.step;
    send(options_.latency, r);
    Message f;
    f.kind = Message::Kind::finish;
    f.agent = a.spec.id;
    f.step = w.call.step;
    f.work = w.id;
    send(w.call.expected_duration * a.spec.slowness, f);
  }
}

void FleetSimulator::handle(const Message& m) {
  switch (m.kind) {
    case Message::Kind::timer: {
      timers_.erase(now_);
      ready_.push_back(bt::StepEvent{bt::StepEvent::Kind::timer, -1, now_, "", 0, ""});
      return;
    }
    case Message::Kind::call: {
      Message b;
      b.kind = Message::Kind::bid;
      b.agent = m.agent;
      b.step = m.step;
      b.window = m.window;
      b.cost = backlog(agents_.at(m.agent)) + m.call.expected_duration;
      ++counts_.bids;
      send(options_.latency, b);
      return;
    }
    case Message::Kind::assign: {
      Agent& a = agents_.at(m.agent);
      a.work.push_back(Work{m.call, m.reserve, false, 0.0, ++next_work_});
      run_next(a);
      return;
    }
    case Message::Kind::start: {
      Agent& a = agents_.at(m.agent);
      for (auto& w : a.work)
        if (w.call.step == m.step) w.held = false;
      run_next(a);
      return;
    }
    case Message::Kind::cancel: {
      Agent& a = agents_.at(m.agent);
      a.work.erase(std::remove_if(a.work.begin(), a.work.end(), [&](const Work& w) { return w.call.step == m.step; }), a.work.end());
      run_next(a);
      return;
    }
    case Message::Kind::finish: {
      Agent& a = agents_.at(m.agent);
      const auto it = std::find_if(a.work.begin(), a.work.end(), [&](const Work& w) { return w.id == m.work && w.running; });
      if (it == a.work.end()) return;  // cancelled meanwhile
      a.work.erase(it);
      Message d;
      d.kind = Message::Kind::done;
      d.agent = m.agent;
      d.step = m.step;
      send(options_.latency, d);
      run_next(a);
      return;
    }
    // --- the executor ---
    case Message::Kind::bid: {
      auto it = windows_.find(m.window);
      if (it == windows_.end()) return;
      Window& w = it->second;
      w.bids[m.agent] = Offer{m.cost};
      if (std::all_of(w.expected.begin(), w.expected.end(), [&](const std::string& id) { return w.bids.count(id) > 0; })) {
        policy_.uncount_asked(w);
        closed_.push_back(std::move(w));
        windows_.erase(it);
      }
      return;
    }
    case Message::Kind::running: {
      auto g = given_.find(m.step);
      if (g == given_.end() || g->second.finished || g->second.agent != m.agent) return;
      policy_.running(m.step);
      ready_.push_back(bt::StepEvent{bt::StepEvent::Kind::started, m.step, now_, m.agent, 0, ""});
      return;
    }
    case Message::Kind::done: {
      auto g = given_.find(m.step);
      if (g == given_.end() || g->second.finished || g->second.agent != m.agent) return;
      g->second.finished = true;
      policy_.finished(m.step);
      ready_.push_back(bt::StepEvent{bt::StepEvent::Kind::done, m.step, now_, m.agent, 1.0, ""});
      return;
    }
  }
}

// --- the executor's decisions, carried ---

int FleetSimulator::call_for_bids(const bt::StepCall& call, bool reserve, const std::vector<std::string>& among, int round) {
  Window w;
  w.id = ++next_window_;
  w.call = call;
  w.reserve = reserve;
  w.round = round;
  policy_.called(call);
  const std::vector<std::string> capable = policy_.capable(call);
  if (capable.empty()) {
    if (!reserve) fail(call.step, "no agent can do " + describe(call));
    return 0;
  }
  if (options_.dispatch.assign_sole_agent && among.empty() && capable.size() == 1) {
    w.bids[capable.front()] = Offer{call.expected_duration};
    w.expected.insert(capable.front());
    award(w);
    return 0;
  }
  const std::vector<std::string> asked = among.empty() ? policy_.choose_bidders(call, capable, reserve) : policy_.choose_bidders(call, among, reserve, true);
  w.chosen = asked.size() < capable.size();
  w.expected.insert(asked.begin(), asked.end());
  if (w.chosen) {
    w.asked = asked;
    policy_.count_asked(w);
  }
  for (const auto& a : asked) {
    Message c;
    c.kind = Message::Kind::call;
    c.agent = a;
    c.step = call.step;
    c.window = w.id;
    c.call = call;
    ++counts_.calls;
    send(options_.latency, c);
  }
  const int id = w.id;
  windows_.emplace(id, std::move(w));
  return id;
}

void FleetSimulator::award_closed() {
  std::vector<Window> batch;
  batch.swap(closed_);
  std::sort(batch.begin(), batch.end(), [](const Window& a, const Window& b) { return a.call.step < b.call.step; });
  if (options_.dispatch.batch_award) policy_.award_together(batch, [this](const Window& w, const std::string& agent) { award(w, &agent); });
  for (const auto& w : batch) award(w);
}

void FleetSimulator::award(const Window& w, const std::string* agent) {
  const Decision d = policy_.decide(w, agent);
  switch (d.kind) {
    case Decision::Kind::wait: return;
    case Decision::Kind::nobody: fail(w.call.step, "no agent bid for " + describe(w.call)); return;
    case Decision::Kind::ask_others: {
      ++counts_.rounds;
      const int next = call_for_bids(w.call, !w.starts_now(), d.others, w.round + 1);
      if (auto n = windows_.find(next); n != windows_.end()) n->second.bids.insert(w.bids.begin(), w.bids.end());
      return;
    }
    case Decision::Kind::award: break;
  }
  const int step = w.call.step;
  if (auto old = given_.find(step); old != given_.end() && !old->second.finished) {
    Message c;  // awarded twice: the first is taken back, as the DDS dispatcher does
    c.kind = Message::Kind::cancel;
    c.agent = old->second.agent;
    c.step = step;
    send(options_.latency, c);
    policy_.finished(step);
  }
  const bool reserved = !w.starts_now();
  given_[step] = Given{d.agent, reserved, false};
  policy_.assigned(w.call, d.agent, reserved);
  ++counts_.awards;
  Message m;
  m.kind = Message::Kind::assign;
  m.agent = d.agent;
  m.step = step;
  m.reserve = reserved;
  m.call = w.call;
  send(options_.latency, m);
}

bool FleetSimulator::auctions_at_start() const {
  return std::any_of(windows_.begin(), windows_.end(), [](const auto& w) { return w.second.starts_now(); }) ||
         std::any_of(closed_.begin(), closed_.end(), [](const Window& w) { return w.starts_now(); });
}

void FleetSimulator::release_prepared() {
  std::vector<bt::StepCall> calls;
  calls.swap(prepared_);
  for (const auto& c : calls) prepare(c);
}

void FleetSimulator::forget_prepared(int step) {
  prepared_.erase(std::remove_if(prepared_.begin(), prepared_.end(), [&](const bt::StepCall& c) { return c.step == step; }), prepared_.end());
}

void FleetSimulator::fail(int step, const std::string& why) {
  ready_.push_back(bt::StepEvent{bt::StepEvent::Kind::failed, step, now_, "", 0, why});
}

void FleetSimulator::start(const bt::StepCall& call) {
  forget_prepared(call.step);
  for (auto& [id, w] : windows_) {
    if (w.call.step == call.step && w.reserve) {
      w.start_requested = true;
      return;
    }
  }
  for (auto& w : closed_) {
    if (w.call.step == call.step && w.reserve) {
      w.start_requested = true;
      return;
    }
  }
  if (auto g = given_.find(call.step); g != given_.end() && g->second.reserved && !g->second.finished) {
    g->second.reserved = false;
    policy_.released(call.step);
    Message m;
    m.kind = Message::Kind::start;
    m.agent = g->second.agent;
    m.step = call.step;
    send(options_.latency, m);
    return;
  }
  call_for_bids(call, false);
}

void FleetSimulator::prepare(const bt::StepCall& call) {
  if (!options_.dispatch.bid_ahead || given_.count(call.step)) return;
  for (const auto& [id, w] : windows_)
    if (w.call.step == call.step) return;
  if (auctions_at_start()) {
    if (std::none_of(prepared_.begin(), prepared_.end(), [&](const bt::StepCall& c) { return c.step == call.step; })) prepared_.push_back(call);
    return;
  }
  call_for_bids(call, true);
}

void FleetSimulator::cancel(int step) {
  forget_prepared(step);
  auto g = given_.find(step);
  if (g == given_.end() || g->second.finished) {
    for (auto w = windows_.begin(); w != windows_.end();) {
      if (w->second.call.step != step) {
        ++w;
        continue;
      }
      policy_.uncount_asked(w->second);
      w = windows_.erase(w);
    }
    // Closed and not awarded yet (the runtime acts between the events of an instant).
    closed_.erase(std::remove_if(closed_.begin(), closed_.end(), [&](const Window& w) { return w.call.step == step; }), closed_.end());
    return;
  }
  Message m;
  m.kind = Message::Kind::cancel;
  m.agent = g->second.agent;
  m.step = step;
  send(options_.latency, m);
  g->second.finished = true;
  policy_.finished(step);
}

int FleetSimulator::started_count(int step) const {
  auto it = starts_.find(step);
  return it == starts_.end() ? 0 : it->second;
}

std::string FleetSimulator::agent_of(int step) const {
  auto it = given_.find(step);
  return it == given_.end() ? std::string() : it->second.agent;
}

FleetRun simulate_fleet(const pddl::Task& task, const pddl::GroundPlan& plan, const graph::PlanGraph& g,
                        const std::vector<SimAgentSpec>& agents, const FleetSimOptions& options, const bt::RunOptions& run) {
  FleetSimulator fleet(agents, options);
  fleet.begin(g.step_count(), ends_before_starts(g));
  bt::Runtime runtime(task, plan, g, fleet, fleet);
  FleetRun out;
  out.result = runtime.run(run);
  for (const auto& s : out.result.steps) out.makespan = std::max(out.makespan, s.end);
  out.critical_path = graph::critical_path(g, graph::planned_durations(g)).bound;
  out.counts = fleet.counts();
  for (int s = 0; s < g.step_count(); ++s) out.steps_started_twice += fleet.started_count(s) > 1;
  return out;
}

}  // namespace parex::dispatch

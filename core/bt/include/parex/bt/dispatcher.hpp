// What the runtime needs from the world: a dispatcher that runs steps somewhere (simulated
// agents in virtual time, or agent processes over DDS), and an event loop that tells it what
// happened and what time it is. core/ knows nothing about DDS or wall clocks beyond these.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace parex::bt {

struct StepCall {
  int step = 0;
  std::string action;
  std::vector<std::string> args;
  double expected_duration = 0.0;  // planned, plan seconds
};

struct StepEvent {
  // abort: stop the run (a signal); handover: end the run and leave the steps under way to the
  // run that replaces it (a new goal)
  enum class Kind { started, progress, done, failed, cancelled, timer, abort, handover };
  Kind kind = Kind::timer;
  int step = -1;
  double time = 0.0;  // plan seconds since the run began
  std::string agent;
  double progress = 0.0;
  std::string message;
  double work = -1.0;  // done: plan seconds the agent itself worked on the step; -1 unknown
};

class Dispatcher {
 public:
  virtual ~Dispatcher() = default;
  // Asks for the step to run; events come back through the event loop.
  virtual void start(const StepCall& call) = 0;
  virtual void cancel(int step) = 0;
  // The step will be started soon (every predecessor of its START has happened or is under
  // way): a dispatcher may choose its agent now, so that start() is one message. Optional.
  virtual void prepare(const StepCall& /*call*/) {}
  // Every start, cancel and prepare of one happening has been asked: a dispatcher that holds
  // its messages back to send them together sends them now, before the runtime's own work
  // (progress, trace) delays them. Optional.
  virtual void flush() {}
};

class EventLoop {
 public:
  virtual ~EventLoop() = default;
  virtual double now() const = 0;
  // Makes wait() return a timer event at time `t` (plan seconds), if nothing else comes first.
  virtual void wake_at(double t) = 0;
  // The next event (blocking, or advancing virtual time); nullopt when none can ever come.
  virtual std::optional<StepEvent> wait() = 0;
};

}  // namespace parex::bt

"""parex from Python: a robot's own actions as performers, the daemon's client, the plan tools.

A robot agent::

    import parex

    class Pick(parex.Performer):
        def start(self, call):          # call.action, call.args, call.expected_duration
            self.arm = my_arm.pick(call.args[1])
        def poll(self):                 # None while running; then True, False or parex.Outcome
            self.progress = self.arm.progress
            return None if self.arm.busy else parex.Outcome(self.arm.ok, self.arm.error)
        def cancel(self):
            self.arm.stop()

    parex.Agent("robot1", {
        "pick robot1 *": Pick,
        "move robot1 * *": parex.Command("./drive.sh {2} {3}"),
    }, dds="cyclonedds", domain_id=7).run()

The agent runs on a thread of its own and takes the GIL only to call a performer, so it can
live inside another program's loop (Agent.start() / Agent.stop()); Agent.run() blocks until
Ctrl-C or SIGTERM. See docs/robots.md.
"""

import atexit
import signal
import threading
import weakref

from . import _parex
from ._parex import Call, ClientError, Facts, Feedback, Outcome, ParseError, Rejected, RunStatus, StepStatus
from . import plan

__version__ = _parex.version
__all__ = [
    "Agent", "Call", "Client", "ClientError", "Command", "Facts", "Feedback", "Outcome", "ParseError", "Performer",
    "Rejected", "RunStatus", "StepStatus", "plan",
]


class Performer:
    """One step of a robot's work. Subclass it; the agent makes one per step it takes.

    The agent's thread calls, in this order: estimate(call) when bidding or accepting (keep the
    constructor and estimate cheap: they run for steps that may go to another robot), start(call)
    once the step may begin, then poll() every poll period until it returns an outcome, or
    cancel() and then stopped() until it is True. A step is started at most once per run,
    whatever the wire repeats; cancel() comes only after start(). An exception from start() or
    poll() fails the step with its type, text and where it was raised; the agent goes on.

    Set self.progress (0..1) and self.message as the work goes: they are reported while the
    step runs (parex-spy, parex-ctl status, the report).
    """

    progress = 0.0
    message = ""

    def estimate(self, call):
        """Expected duration in plan seconds (the agent bids it plus its work ahead)."""
        return call.expected_duration

    def start(self, call):
        raise NotImplementedError("a parex.Performer must define start(call)")

    def poll(self):
        """None while running; True, False or parex.Outcome(succeeded, message) once done."""
        raise NotImplementedError("a parex.Performer must define poll()")

    def cancel(self):
        """Stop the work; the step is reported CANCELLED once stopped() is True."""

    def stopped(self):
        return True


class Command:
    """A step run as a program: parex.Command("./drive.sh {2} {3}").

    The same as parex-agent --exec: {0} the action, {N} its N-th argument, {run}, {step}; a
    process group of its own, no shell unless the command is `sh -c '...'`; `progress X` and
    `message TEXT` lines on its stdout are reported; exit 0 succeeds, anything else fails with
    the code and the end of its stderr; cancel is SIGTERM, then SIGKILL after cancel_grace.
    """

    def __init__(self, command):
        if not isinstance(command, str) or not command.strip():
            raise ValueError("parex.Command needs a command line")
        self.command = command

    def __repr__(self):
        return f"parex.Command({self.command!r})"


_live_agents = weakref.WeakSet()


def _stop_live_agents():
    for agent in list(_live_agents):
        agent.stop()


atexit.register(_stop_live_agents)


class Agent:
    """A robot's agent: announces what it can do, bids, runs its steps through performers.

    performers: {capability pattern: Performer subclass (or a callable taking the Call and
    returning a Performer) | parex.Command}. A step runs with the first entry whose pattern
    matches it ("move robot1 * *": any move of robot1). capabilities: what is announced; by
    default the performers' patterns. simulate: patterns run by parex's simulator (their
    planned duration, time-scaled), for the parts of a robot not written yet. time_scale:
    wall seconds per plan second (as parex-agent's). poll_period: seconds between poll()s;
    progress_period: seconds between the RUNNING reports of a step's progress and message.
    """

    def __init__(self, id, performers=None, capabilities=None, *, simulate=(), dds="fastdds", domain_id=0, partition="",
                 security="", time_scale=1.0, concurrency=1, lease=1.0, cancel_grace=5.0, poll_period=0.01,
                 progress_period=0.5):
        performers = dict(performers or {})
        if not performers and not simulate:
            raise ValueError(f"agent {id}: no performers and nothing simulated: it could do nothing")
        options = _parex.AgentOptions()
        options.id = id
        patterns = list(performers) + [s for s in simulate if s not in performers]
        options.capabilities = list(capabilities) if capabilities is not None else patterns
        options.commands = [(p, c.command) for p, c in performers.items() if isinstance(c, Command)]
        options.simulate = list(simulate)
        options.dds = dds
        options.domain_id = int(domain_id)
        options.partition = partition
        options.security = security
        options.time_scale = float(time_scale)
        options.concurrency = int(concurrency)
        options.lease = float(lease)
        options.cancel_grace = float(cancel_grace)
        options.poll_period = float(poll_period)
        options.progress_period = float(progress_period)
        python = [(p, f) for p, f in performers.items() if not isinstance(f, Command)]
        for pattern, factory in python:
            if not callable(factory):
                raise TypeError(f"agent {id}: the performer for '{pattern}' must be a parex.Performer subclass, "
                                f"a callable or a parex.Command, not {type(factory).__name__}")

        made = []
        for pattern, factory in python:
            is_class = isinstance(factory, type)
            # The base's estimate is the planned duration: the agent answers it without Python.
            estimates = not is_class or getattr(factory, "estimate", Performer.estimate) is not Performer.estimate
            made.append(_parex.PythonPerformers(pattern, factory, is_class, estimates))
        self._impl = _parex.Agent(options, made)
        self.id = id
        _live_agents.add(self)

    @property
    def completed(self):
        """Steps this agent has finished (succeeded or failed)."""
        return self._impl.completed

    def start(self):
        """Runs the agent on a thread of its own and returns at once (see stop())."""
        self._impl.start()
        return self

    def stop(self):
        """Stops the agent (work under way is left to the executor to see lost)."""
        self._impl.stop()

    def wait(self, timeout=None):
        """Blocks until the agent stops, or for timeout seconds; True once it has stopped."""
        if timeout is not None:
            return self._impl.wait(float(timeout))
        while not self._impl.wait(0.2):
            pass
        return True

    def run(self):
        """Runs until Ctrl-C, SIGTERM or stop() from another thread."""
        restore = None
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            def on_term(signum, frame):
                raise KeyboardInterrupt
            restore = signal.signal(signal.SIGTERM, on_term)
        self.start()
        try:
            while not self._impl.wait(0.2):
                pass
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()
            if restore is not None:
                signal.signal(signal.SIGTERM, restore)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False


class Client:
    """The client of a serving executor (parex-executor --serve), as parex-ctl uses it.

    client = parex.Client(dds="cyclonedds", domain_id=7)
    run = client.submit("domain.pddl", "problem.pddl", "plan.txt")   # no plan: the daemon plans
    end = client.wait(run, feedback=lambda f: print(f.kind, f.step.state if f.kind == "step" else f.run.state))
    """

    def __init__(self, *, dds="fastdds", domain_id=0, partition="", daemon="", timeout=10.0, security="", name=""):
        options = _parex.ClientOptions()
        options.dds = dds
        options.domain_id = int(domain_id)
        options.partition = partition
        options.daemon = daemon
        options.timeout = float(timeout)
        options.security = security
        options.name = name or "python"
        self._impl = _parex.Client(options)

    def submit(self, domain, problem, plan=None, *, mode="", builder="", time_scale=0.0, deadline=0.0, concurrent=False):
        """Sends the plan (file paths; no plan: the daemon plans); returns the run id."""
        s = _parex.Submission.from_files(str(domain), str(problem), "" if plan is None else str(plan))
        return self._submit(s, mode, builder, time_scale, deadline, concurrent)

    def submit_texts(self, domain, problem, plan="", *, mode="", builder="", time_scale=0.0, deadline=0.0, concurrent=False):
        """The same with the PDDL texts themselves."""
        s = _parex.Submission.from_texts("domain.pddl", domain, "problem.pddl", problem, "plan.txt", plan)
        return self._submit(s, mode, builder, time_scale, deadline, concurrent)

    def _submit(self, s, mode, builder, time_scale, deadline, concurrent):
        s.mode, s.builder, s.time_scale, s.deadline, s.concurrent = mode, builder, float(time_scale), float(deadline), concurrent
        return self._impl.submit(s)

    def wait(self, run_id, feedback=None, timeout=0.0):
        """Blocks until the run ends and returns its final RunStatus (0: no time limit)."""
        return self._impl.wait(run_id, feedback, float(timeout))

    def status(self, run_id, wait=1.0):
        return self._impl.status(run_id, float(wait))

    def steps(self, run_id, wait=2.0, settle=0.3):
        """Each step's latest StepStatus (with its action and message), by step id."""
        return self._impl.steps(run_id, float(wait), float(settle))

    def cancel(self, run_id):
        return self._impl.cancel(run_id)

    def facts(self, run_id, wait=1.0):
        return self._impl.facts(run_id, float(wait))

    def runs(self, settle=0.5):
        return self._impl.runs(float(settle))

    def daemons(self, settle=0.3):
        return self._impl.daemons(float(settle))

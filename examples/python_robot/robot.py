#!/usr/bin/env python3
"""A SciRoc robot in Python: every action of one robot is a parex.Performer.

    python3 robot.py robot1 [--dds cyclonedds] [--domain-id 0] [--time-scale 0.1]

Replace the bodies of start/poll/cancel with calls to your robot's own API (a ROS action
client, a vendor SDK, a serial line); the rest stays. The moves here drive on the SciRoc map
at 1 m/s, the other actions take their planned duration. Run with the SciRoc fleet, every
process with the same --time-scale and --domain-id (the vendors may differ: they interoperate);
S is configs/sciroc in a checkout (with PYTHONPATH=build/python and build/bin on PATH), or
/usr/share/parex/configs/sciroc once the package is installed:

    S=/usr/share/parex/configs/sciroc
    parex-agent --fleet $S/fleet.yaml --id diners --time-scale 0.1 &
    for r in robot1 robot2 robot3; do python3 robot.py $r --time-scale 0.1 & done
    parex-executor $S/domain.pddl $S/problem-3.pddl $S/plan-3.plan --time-scale 0.1 --wait-agents 4
"""

import argparse
import math
import time

import parex

# Where the places are (metres): the map of configs/sciroc/fleet.yaml.
PLACES = {"kitchen": (0.0, 0.0), "table_a": (2.0, 0.0), "table_b": (1.0, 1.7320508), "table_c": (-1.0, 1.7320508)}
SPEED = 1.0  # metres per plan second


class Timed(parex.Performer):
    """Work that takes a known time; a real robot polls its driver instead."""

    time_scale = 1.0

    def begin(self, plan_seconds, message):
        self.began = time.monotonic()
        self.wall = plan_seconds * self.time_scale
        self.message = message
        self.stop_asked = False

    def poll(self):
        if self.stop_asked:
            return parex.Outcome(False, "stopped")
        self.progress = 1.0 if self.wall <= 0 else min(1.0, (time.monotonic() - self.began) / self.wall)
        return True if self.progress >= 1.0 else None

    def cancel(self):
        self.stop_asked = True  # a real robot: ask the driver to stop, and say stopped() once it has


class Move(Timed):
    def estimate(self, call):  # the bid: this robot's own idea of how long the drive takes
        return self.distance(call) / SPEED

    def start(self, call):
        _, origin, goal = call.args
        self.begin(self.distance(call) / SPEED, f"driving from {origin} to {goal}")

    @staticmethod
    def distance(call):
        (x0, y0), (x1, y1) = PLACES[call.args[1]], PLACES[call.args[2]]
        return math.hypot(x1 - x0, y1 - y0)


class Talk(Timed):  # ask_order, collect_payment: a dialogue with the diners
    def start(self, call):
        self.begin(call.expected_duration, f"{call.action.replace('_', ' ')} at {call.args[1]}")


class Tray(Timed):  # prepare_order, serve: the tray
    def start(self, call):
        self.begin(call.expected_duration, f"{call.action.replace('_', ' ')} for {call.args[-1]}")


def main():
    a = argparse.ArgumentParser(description="a SciRoc robot whose actions are Python performers")
    a.add_argument("robot", help="robot1 .. robot4")
    a.add_argument("--dds", default="fastdds", choices=["fastdds", "cyclonedds"])
    a.add_argument("--domain-id", type=int, default=0)
    a.add_argument("--time-scale", type=float, default=1.0, help="wall seconds per plan second")
    o = a.parse_args()
    Timed.time_scale = o.time_scale
    r = o.robot
    agent = parex.Agent(r, {
        f"move {r} * *": Move,
        f"ask_order {r} *": Talk,
        f"collect_payment {r} *": Talk,
        f"prepare_order {r} kitchen *": Tray,
        f"serve {r} *": Tray,
    }, dds=o.dds, domain_id=o.domain_id, time_scale=o.time_scale)
    print(f"{r}: ready on {o.dds} domain {o.domain_id}", flush=True)
    agent.run()  # until Ctrl-C or SIGTERM
    print(f"{r}: {agent.completed} steps run", flush=True)


if __name__ == "__main__":
    main()

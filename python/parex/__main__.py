"""python3 -m parex: an agent of the Python module whose performers take each step's planned
duration (time-scaled) in Python: a fleet's check that Python agents work here, and what
`parex-bench dispatch --performer python` times.

    python3 -m parex --id robot1 --can 'move robot1 * *' --can 'pick robot1 *' --dds cyclonedds --domain-id 7
"""

import argparse
import sys
import time

import parex


class Planned(parex.Performer):
    """Takes the step's planned duration, reporting progress."""

    time_scale = 1.0

    def start(self, call):
        self.began = time.monotonic()
        self.wall = call.expected_duration * self.time_scale

    def poll(self):
        if self.wall <= 0:
            return True
        self.progress = min(1.0, (time.monotonic() - self.began) / self.wall)
        return True if self.progress >= 1.0 else None


def main(argv=None):
    a = argparse.ArgumentParser(prog="python3 -m parex", description=__doc__.split("\n\n")[0])
    a.add_argument("--id", required=True, help="the agent's id")
    a.add_argument("--can", action="append", required=True, metavar="PATTERN", help="a capability, 'move robot1 * *' (repeatable)")
    a.add_argument("--dds", default="fastdds", choices=["fastdds", "cyclonedds"])
    a.add_argument("--domain-id", type=int, default=0)
    a.add_argument("--partition", default="")
    a.add_argument("--security", default="", help="DDS Security credentials DIR/NAME (parex-keys)")
    a.add_argument("--time-scale", type=float, default=1.0, help="wall seconds per plan second")
    o = a.parse_args(argv)
    Planned.time_scale = o.time_scale
    try:
        agent = parex.Agent(o.id, {pattern: Planned for pattern in o.can}, dds=o.dds, domain_id=o.domain_id,
                            partition=o.partition, security=o.security, time_scale=o.time_scale)
    except (ValueError, RuntimeError) as e:
        print(f"python3 -m parex: {e}", file=sys.stderr)
        return 2
    print(f"parex {parex.__version__} Python agent {o.id}: ready on {o.dds} domain {o.domain_id} ({len(o.can)} capabilities)", flush=True)
    agent.run()
    print(f"{o.id}: {agent.completed} steps run", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A SciRoc robot written in Python, for the tests: its moves run tests/data/exec/drive.sh as
commands, its other actions are Python performers that take their planned duration, report
progress and a message, and count their own starts (a line each in $PAREX_TEST_COUNTS/ID.py).

    sciroc_robot.py ID DDS DOMAIN_ID TIME_SCALE
"""

import os
import sys
import time
from pathlib import Path

import parex

robot, dds, domain_id, time_scale = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
counts = Path(os.environ["PAREX_TEST_COUNTS"])
drive = Path(__file__).resolve().parents[1] / "data" / "exec" / "drive.sh"


class Timed(parex.Performer):
    def start(self, call):
        with open(counts / f"{robot}.py", "a") as f:
            f.write(f"{call.run_id} {call.step_id} {call.action} {' '.join(call.args)}\n")
        self.began = time.monotonic()
        self.wall = call.expected_duration * time_scale
        self.message = f"{call.action} at {call.args[-1]}"

    def poll(self):
        self.progress = min(1.0, (time.monotonic() - self.began) / self.wall) if self.wall > 0 else 1.0
        return True if self.progress >= 1.0 else None


performers = {f"move {robot} * *": parex.Command(f"{drive} {{2}} {{3}}")}
for action in ("ask_order {} *", "prepare_order {} kitchen *", "serve {} *", "collect_payment {} *"):
    performers[action.format(robot)] = Timed

parex.Agent(robot, performers, dds=dds, domain_id=domain_id, time_scale=time_scale).run()

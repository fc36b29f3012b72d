"""What the Python tests share: paths, a DDS domain block of their own, processes stopped by the test.

The domain ids come from the same lock files as the C++ tests' (tests/support/domains.cpp): a
block of 8 ids per test process, held while it runs, so that parallel tests never meet.
"""

import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("PAREX_BUILD_DIR", SOURCE / "build"))
BIN = BUILD / "bin"
SCIROC = SOURCE / "configs" / "sciroc"
DATA = SOURCE / "tests" / "data"
HERE = Path(__file__).resolve().parent

sys.path.insert(0, str(BUILD / "python"))

# Every process of these tests stays on loopback.
os.environ["CYCLONEDDS_URI"] = "file://" + str(SOURCE / "configs" / "dds" / "cyclonedds-loopback.xml")
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(SOURCE / "configs" / "dds" / "fastdds-loopback.xml")
os.environ["PYTHONPATH"] = str(BUILD / "python") + os.pathsep + os.environ.get("PYTHONPATH", "")

FIRST_POOLED, LAST_POOLED, BLOCK = 1, 80, 8
_block = None
_lock = None


def domain_id(offset=0):
    """Id `offset` of this process's block of DDS domain ids (taken on the first call)."""
    global _block, _lock
    if not 0 <= offset < BLOCK:
        raise ValueError(f"domain offset {offset} is outside the block")
    if _block is None:
        directory = Path(os.environ.get("TMPDIR") or "/tmp") / "parex-test-domains"
        directory.mkdir(exist_ok=True)
        try:
            directory.chmod(0o1777)
        except PermissionError:
            pass
        blocks = (LAST_POOLED - FIRST_POOLED + 1) // BLOCK
        give_up = time.monotonic() + 120
        first = os.getpid() % blocks
        while _block is None:
            for i in range(blocks):
                base = FIRST_POOLED + ((first + i) % blocks) * BLOCK
                f = open(directory / f"block-{base}", "a")
                try:
                    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    f.close()
                    continue
                _block, _lock = base, f  # held (and inherited by children) until the process exits
                break
            else:
                if time.monotonic() > give_up:
                    sys.exit("no free block of DDS domain ids for 2 minutes")
                time.sleep(0.1)
    return _block + offset


class Process:
    """A child in a process group of its own, its output in a file; stopped by stop() or the with-block."""

    def __init__(self, args, env=None, cwd=None):
        self.args = [str(a) for a in args]
        self.out = tempfile.NamedTemporaryFile(prefix="parex-py-", suffix=".log", delete=False)
        full_env = dict(os.environ)
        full_env.update(env or {})
        self.p = subprocess.Popen(self.args, stdout=self.out, stderr=subprocess.STDOUT, env=full_env, cwd=cwd,
                                  start_new_session=True)

    def wait(self, timeout):
        """The exit code, or None if it still runs after timeout seconds."""
        try:
            return self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def output(self):
        self.out.flush()
        return Path(self.out.name).read_text(errors="replace")

    def stop(self, grace=5.0):
        if self.p.poll() is None:
            try:
                os.killpg(self.p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            if self.wait(grace) is None:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(timeout=10)
        return self.p.returncode

    def close(self):
        self.stop()
        self.out.close()
        os.unlink(self.out.name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def check_trace(domain, problem, trace):
    """parex-plan check-trace: (exit code, output)."""
    r = subprocess.run([str(BIN / "parex-plan"), "check-trace", str(domain), str(problem), str(trace)], capture_output=True,
                       text=True, timeout=60)
    return r.returncode, r.stdout + r.stderr

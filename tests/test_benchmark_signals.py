"""The benchmark's worker processes stop with their parent: Ctrl-C and SIGKILL leave none."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Long jobs (many episodes), so that the workers are busy when the signal comes.
_RUN = """
import sys
sys.path.insert(0, {root!r})
from agents.benchmark import plan_jobs, run_jobs
jobs = plan_jobs(["MinJerk/ArmReach-v0"], 5000, 0, ["feedback", "min_jerk"])
run_jobs(jobs, {out!r}, workers=2, progress=False)
"""


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _children(pid: int) -> list[int]:
    found = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(child) for child in found.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"


def _start(tmp_path: Path) -> tuple[subprocess.Popen, list[int]]:
    code = _RUN.format(root=str(ROOT), out=str(tmp_path / "out"))
    process = subprocess.Popen(
        [sys.executable, "-c", code],
        start_new_session=True,
        # A shell without job control starts background commands with SIGINT ignored, and a
        # child inherits that; a terminal's Ctrl-C reaches a foreground command with it.
        preexec_fn=_default_sigint,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.5)
        workers = _children(process.pid)
        assert process.poll() is None, process.stderr.read()
    assert len(workers) == 2, "the worker processes did not start"
    time.sleep(2.0)  # let them import and start their jobs
    return process, workers


def _wait_gone(pids: list[int], seconds: float) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(_alive(pid) for pid in pids):
        time.sleep(0.1)
    return [pid for pid in pids if _alive(pid)]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc and prctl")
def test_sigkill_of_the_parent_kills_the_workers(tmp_path):
    process, workers = _start(tmp_path)
    process.kill()
    process.wait()
    assert _wait_gone(workers, 5.0) == []
    assert not list((tmp_path / "out" / "jobs").glob("*.json"))  # no job finished


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc and prctl")
def test_ctrl_c_stops_parent_and_workers_within_seconds(tmp_path):
    process, workers = _start(tmp_path)
    started = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends: the whole group
    process.wait(timeout=10)
    assert time.monotonic() - started < 5.0
    assert _wait_gone(workers, 5.0) == []
    assert not list((tmp_path / "out" / "jobs").glob("*.json"))  # no job finished

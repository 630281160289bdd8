"""Command lines refuse unusable outputs before any work, and the benchmark's lock and Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.benchmark import OutputBusy, output_lock
from agents.cli import benchmark as benchmark_cli
from agents.cli import evaluate as evaluate_cli

ROOT = Path(__file__).resolve().parents[1]


def _exit_code(main, argv: list[str]) -> int:
    with pytest.raises(SystemExit) as caught:
        main(argv)
    return caught.value.code


def test_evaluate_refuses_a_folder_as_out(tmp_path, capsys):
    argv = ["--env", "MinJerk/PointReach1D-v0", "--agent", "zero", "--out", str(tmp_path)]
    assert _exit_code(evaluate_cli.main, argv) == 2
    assert "--out" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write to read-only folders")
def test_evaluate_refuses_a_read_only_trajectories_folder(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    argv = ["--env", "MinJerk/PointReach1D-v0", "--agent", "zero", "--out"]
    argv += [str(tmp_path / "a.json"), "--trajectories", str(locked / "t.npz")]
    assert _exit_code(evaluate_cli.main, argv) == 2
    assert "--trajectories" in capsys.readouterr().err
    assert not (tmp_path / "a.json").exists()


def test_evaluate_refuses_an_unwritable_out_before_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    argv = ["--env", "MinJerk/PointReach1D-v0", "--agent", "zero"]
    argv += ["--out", str(blocker / "a.json")]  # a folder below a file cannot exist
    assert _exit_code(evaluate_cli.main, argv) == 2
    assert f"--out {blocker / 'a.json'}: {blocker} is not a folder" in capsys.readouterr().err


def test_benchmark_with_no_applicable_job_exits_2(tmp_path, capsys):
    argv = ["--envs", "MinJerk/ArmReach-v0", "--agents", "optimal", "--out", str(tmp_path)]
    assert _exit_code(benchmark_cli.main, argv) == 2
    assert "no agent" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_benchmark_refuses_an_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    argv = ["--envs", "MinJerk/PointReach1D-v0", "--agents", "zero", "--quick"]
    argv += ["--out", str(blocker / "results"), "--no-progress"]
    assert _exit_code(benchmark_cli.main, argv) == 2
    assert "--out: cannot write" in capsys.readouterr().err


def test_second_benchmark_into_a_locked_folder_refuses(tmp_path, capsys):
    argv = ["--envs", "MinJerk/PointReach1D-v0", "--agents", "zero", "--quick"]
    argv += ["--out", str(tmp_path), "--no-progress"]
    with output_lock(tmp_path):
        with pytest.raises(OutputBusy):
            with output_lock(tmp_path):
                pass
        assert benchmark_cli.main(argv) == 1
    assert "another benchmark" in capsys.readouterr().err
    assert not (tmp_path / "jobs").exists()
    assert benchmark_cli.main(argv) == 0  # the lock is free again


@pytest.mark.slow
def test_benchmark_ctrl_c_exits_130_with_one_line(tmp_path):
    command = [sys.executable, str(ROOT / "scripts" / "benchmark.py"), "--episodes", "5000"]
    command += ["--envs", "MinJerk/ArmReach-v0", "--agents", "feedback", "min_jerk"]
    command += ["--out", str(tmp_path), "--no-progress"]
    process = subprocess.Popen(
        command,
        start_new_session=True,
        # as from a terminal: SIGINT not ignored, whatever this process inherited
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((tmp_path).glob(".benchmark.lock")):
        time.sleep(0.2)
    time.sleep(4.0)  # the workers are running their jobs
    started = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=15)
    assert time.monotonic() - started < 5.0
    assert process.returncode == 130
    assert "Traceback" not in err
    assert "interrupted" in err

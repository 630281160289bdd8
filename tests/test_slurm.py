"""The benchmark's jobs on a real single-node Slurm (Debian's slurm-wlm), started by the test.

Skipped with the reason where the Slurm daemons are not installed or the test is not root
(.ci/run installs slurm-wlm). The cluster runs with auth/none on private ports and folders,
and is shut down afterwards.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("", 0))
        return s.getsockname()[1]


@pytest.fixture
def slurm_cluster(tmp_path):
    missing = [b for b in ("slurmctld", "slurmd", "sbatch", "sinfo") if shutil.which(b) is None]
    if missing:
        pytest.skip(
            f"Slurm is not installed (missing {', '.join(missing)}; apt-get install slurm-wlm)"
        )
    if os.geteuid() != 0:
        pytest.skip("starting slurmd needs root")
    host = socket.gethostname().split(".")[0]
    folder = tmp_path / "slurm"
    for sub in ("state", "spool", "log"):
        (folder / sub).mkdir(parents=True)
    conf = folder / "slurm.conf"
    conf.write_text(
        "\n".join(
            [
                "ClusterName=minjerktest",
                f"SlurmctldHost={host}",
                "AuthType=auth/none",
                "CredType=cred/none",
                "SlurmUser=root",
                "SlurmdUser=root",
                f"StateSaveLocation={folder / 'state'}",
                f"SlurmdSpoolDir={folder / 'spool'}",
                f"SlurmctldPidFile={folder / 'slurmctld.pid'}",
                f"SlurmdPidFile={folder / 'slurmd.pid'}",
                f"SlurmctldPort={_free_port()}",
                f"SlurmdPort={_free_port()}",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_Core",
                "ReturnToService=2",
                "SchedulerType=sched/builtin",
                "MpiDefault=none",
                "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none",
                f"SlurmctldLogFile={folder / 'log' / 'slurmctld.log'}",
                f"SlurmdLogFile={folder / 'log' / 'slurmd.log'}",
                f"NodeName={host} CPUs={os.cpu_count()} State=UNKNOWN",
                "PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP "
                "OverSubscribe=YES",
                "",
            ]
        )
    )
    env = dict(os.environ, SLURM_CONF=str(conf))
    subprocess.run(["slurmctld", "-f", str(conf), "-i"], env=env, check=True)
    subprocess.run(["slurmd", "-f", str(conf)], env=env, check=True)
    try:
        deadline = time.time() + 30
        while time.time() < deadline:
            state = subprocess.run(
                ["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True
            )
            if state.returncode == 0 and state.stdout.strip() in ("idle", "mixed", "allocated"):
                break
            time.sleep(0.5)
        else:
            log = (folder / "log" / "slurmctld.log").read_text()[-500:]
            pytest.skip(f"the test Slurm cluster did not come up: {log}")
        yield env
    finally:
        subprocess.run(["scancel", "--full", "-u", "root"], env=env, capture_output=True)
        for name in ("slurmd.pid", "slurmctld.pid"):
            pid_file = folder / name
            if pid_file.exists():
                try:
                    os.kill(int(pid_file.read_text()), signal.SIGTERM)
                except (ProcessLookupError, ValueError):
                    pass


def test_benchmark_jobs_run_on_a_real_slurm_cluster(slurm_cluster, tmp_path):
    out = tmp_path / "bench"
    args = [
        sys.executable,
        str(ROOT / "scripts" / "benchmark.py"),
        "--launcher",
        "submitit",
        "--slurm",
        "cluster=slurm",
        "slurm_partition=test",
        "timeout_min=5",
        "--envs",
        "MinJerk/PointReach1D-v0",
        "--agents",
        "feedback",
        "zero",
        "--episodes",
        "2",
        "--out",
        str(out),
        "--no-progress",
    ]
    result = subprocess.run(
        args, env=slurm_cluster, capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 jobs run, 0 skipped" in result.stdout
    logs = list((out / "submitit").glob("*_log.out"))
    assert logs, "submitit wrote no Slurm job logs"
    data = json.loads((out / "jobs" / "PointReach1D-v0__feedback__s0__n2.json").read_text())
    assert data["summary"]["success"]["mean"] == 1.0

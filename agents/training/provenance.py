"""What a run's files record about where it ran: the git revision and the machine."""

from __future__ import annotations

import os
import subprocess
from typing import Any

import numpy as np

from agents.paths import ROOT


def git_revision() -> str:
    """``<commit>`` of the repository, ``+dirty`` when the working tree has changes."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def machine_info() -> dict[str, Any]:
    """What a run's timing and its bits depend on: the CPU, torch's kernels and the versions.

    The same seed gives the same policy on one machine; another CPU (another SIMD kernel set)
    gives other float rounding and, after enough updates, another, similar policy; and the
    wall time differs by the machine's speed (docs/training.md, "Results").
    """
    import platform

    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as file:
            cpu = next(
                (line.split(":", 1)[1].strip() for line in file if line.startswith("model name")),
                cpu,
            )
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "gymnasium": gymnasium.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
    }

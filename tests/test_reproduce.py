"""A forced benchmark reproduces the committed ``results/``: every statistic, to its precision."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _close(a, b, path: str, problems: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            problems.append(f"{path}: keys {sorted(set(a) ^ set(b))}")
        for key in set(a) & set(b):
            _close(a[key], b[key], f"{path}.{key}", problems)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            problems.append(f"{path}: {len(a)} entries, committed {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]", problems)
    elif isinstance(a, float | int) and isinstance(b, float | int):
        # 4 significant digits are written: two machines may round a value either side of a
        # last-digit boundary, so allow one unit in the fourth digit.
        if not math.isclose(a, b, rel_tol=2e-3, abs_tol=1e-12):
            problems.append(f"{path}: {a} against committed {b}")
    elif a != b:
        problems.append(f"{path}: {a!r} against committed {b!r}")


@pytest.mark.slow
def test_a_forced_benchmark_reproduces_the_committed_results(tmp_path):
    out = tmp_path / "results"
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "benchmark.py"), "--force", "--no-progress"]
        + ["--out", str(out)],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr
    fresh = json.loads((out / "benchmark.json").read_text())
    committed = json.loads((ROOT / "results" / "benchmark.json").read_text())
    problems: list[str] = []
    _close(fresh, committed, "benchmark.json", problems)
    assert not problems, "\n".join(problems[:20])
    # the tables are written from these numbers: the same rows, tasks and agents
    for name in ("benchmark.md", "summary.md"):
        fresh_rows = [line.split("|")[1:3] for line in (out / name).read_text().splitlines()]
        committed_rows = [
            line.split("|")[1:3] for line in (ROOT / "results" / name).read_text().splitlines()
        ]
        assert fresh_rows == committed_rows, name

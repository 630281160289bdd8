"""The README's extension section, run as written in a folder outside the checkout."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _section() -> tuple[str, str, list[str]]:
    text = (ROOT / "README.md").read_text()
    section = text.split("<!-- extension:start -->")[1].split("<!-- extension:end -->")[0]
    python = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    yaml = re.search(r"```yaml\n(.*?)```", section, re.S).group(1)
    bash = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    commands = bash.replace("\\\n", " ").strip().splitlines()
    return python, yaml, [command.split("#")[0].strip() for command in commands]


def test_the_section_is_what_the_test_reads():
    python, yaml, commands = _section()
    assert python.startswith("# my_tasks.py") and yaml.startswith("# my_ppo.yml")
    assert [c.split()[0] for c in commands] == [
        "minjerk-evaluate",
        "minjerk-benchmark",
        "minjerk-train",
        "minjerk-evaluate",
    ]


@pytest.mark.slow
@pytest.mark.skipif(not (BIN / "minjerk-evaluate").exists(), reason="console scripts not installed")
def test_the_extension_section_runs_verbatim_outside_the_checkout(tmp_path):
    python, yaml, commands = _section()
    (tmp_path / "my_tasks.py").write_text(python)
    (tmp_path / "my_ppo.yml").write_text(yaml)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MUJOCO_GL", "egl")
    for command in commands:
        done = subprocess.run(
            command,
            shell=True,
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=900,
        )
        assert done.returncode == 0, f"{command}\n{done.stdout}\n{done.stderr}"
        assert "Traceback" not in done.stderr
        for line in done.stdout.splitlines():
            if line.startswith("wrote "):
                assert Path(line[len("wrote ") :]).is_absolute(), line
    assert json.loads((tmp_path / "slow.json").read_text())["summary"]["success"]["mean"] == 1.0
    assert (tmp_path / "results_user" / "benchmark.md").exists()
    assert "SlowReach-v0" in (tmp_path / "results_user" / "benchmark.md").read_text()
    assert "PointReach1D" not in (tmp_path / "results_user" / "benchmark.md").read_text()
    assert (tmp_path / "runs" / "SlowReach-v0__seed0" / "model.zip").exists()
    assert (tmp_path / "slow_ppo.json").exists()
    assert not (ROOT / "results" / "figures" / "agents_SlowReach-v0.png").exists()

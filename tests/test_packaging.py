"""The wheel: shipped data, console scripts, the install check of shared package folders.

The slow test builds the wheel from a copy of the source tree, installs it with ``pip install
--no-deps --target`` and runs it from a folder outside the checkout with only that target on
the path (the dependencies come from this interpreter's environment).
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from agents import training
from envs._install import install_clash

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ("evaluate", "benchmark", "train", "floors", "bench_envs", "seed_example")


def _pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_a_checkout_reads_and_writes_at_the_repository_root():
    assert not training.INSTALLED
    assert training.DATA_ROOT == training.OUTPUT_ROOT == ROOT
    assert training.MODELS_DIR == ROOT / "models"
    assert training.HYPERPARAMS_PATH == ROOT / "hyperparams" / "ppo.yml"
    assert training.runs_dir() == Path.cwd() / "runs"
    assert (training.MODELS_DIR / "PointReach1D-v0" / "model.zip").is_file()


def test_every_script_is_a_console_entry_point_with_its_main():
    entry_points = _pyproject()["project"]["scripts"]
    assert sorted(entry_points) == sorted("minjerk-" + name.replace("_", "-") for name in SCRIPTS)
    for name in SCRIPTS:
        target = entry_points["minjerk-" + name.replace("_", "-")]
        assert target == f"agents.cli.{name}:main"
        module = importlib.import_module(f"agents.cli.{name}")
        assert callable(module.main)
        wrapper = (ROOT / "scripts" / f"{name}.py").read_text()
        assert f"from agents.cli.{name} import main" in wrapper


def test_the_packaged_data_folders_are_the_repository_folders():
    tool = _pyproject()["tool"]["setuptools"]
    assert tool["package-dir"] == {
        "agents._data.models": "models",
        "agents._data.hyperparams": "hyperparams",
    }
    assert set(tool["package-dir"]) <= set(tool["packages"])
    assert "agents.cli" in tool["packages"]


# --- the install check ------------------------------------------------------------------


def _fake_site(tmp_path: Path) -> Path:
    """A folder laid out as pip installs the wheel: packages beside their dist-info RECORD."""
    site = tmp_path / "site"
    rows = []
    for path, text in {
        "envs/__init__.py": "# envs\n",
        "envs/analytic.py": "",
        "envs/assets/arm26.xml": "<mujoco/>",
        "agents/__init__.py": "# agents\n",
        "agents/cli/__init__.py": "",
        "agents/_data/models/PointReach1D-v0/model.zip": "zip",
    }.items():
        file = site / path
        file.parent.mkdir(parents=True, exist_ok=True)
        file.write_text(text)
        rows.append(f"{path},sha256=x,{len(text.encode())}")
    (site / "envs" / "__pycache__").mkdir()
    (site / "envs" / "__pycache__" / "analytic.cpython-311.pyc").write_bytes(b"")
    dist_info = site / "minjerk_bench-0.1.0.dist-info"
    dist_info.mkdir()
    rows.append("minjerk_bench-0.1.0.dist-info/RECORD,,")
    (dist_info / "RECORD").write_text("\n".join(rows) + "\n")
    return site


def _other_distribution(site: Path, name: str, files: dict[str, str]) -> None:
    dist_info = site / f"{name}.dist-info"
    dist_info.mkdir()
    rows = []
    for path, text in files.items():
        (site / path).parent.mkdir(parents=True, exist_ok=True)
        (site / path).write_text(text)
        rows.append(f"{path},sha256=y,{len(text)}")
    (dist_info / "RECORD").write_text("\n".join(rows) + "\n")


def test_an_install_alone_in_its_folders_passes(tmp_path):
    site = _fake_site(tmp_path)
    assert install_clash(str(site)) is None
    _other_distribution(site, "numpy-2.0.0", {"numpy/__init__.py": ""})
    assert install_clash(str(site)) is None


def test_a_checkout_or_an_editable_install_is_not_checked(tmp_path):
    assert install_clash(str(ROOT)) is None
    assert install_clash(str(tmp_path / "missing")) is None
    site = _fake_site(tmp_path)
    shutil.rmtree(site / "minjerk_bench-0.1.0.dist-info")
    (site / "agents" / "run.py").write_text("")
    assert install_clash(str(site)) is None


def test_another_distributions_files_in_a_package_folder_name_it_and_the_fix(tmp_path):
    site = _fake_site(tmp_path)
    _other_distribution(
        site,
        "openai_agents-0.3.0",
        {"agents/__init__.py": "# agents\n", "agents/run.py": "", "agents/models/x.py": ""},
    )
    message = install_clash(str(site))
    assert message is not None
    assert "minjerk-bench 0.1.0" in message
    assert "openai_agents 0.3.0" in message
    assert "agents/run.py" in message and "agents/models/" in message
    assert "pip uninstall minjerk-bench openai_agents" in message
    assert "virtual environment" in message


def test_a_replaced_init_or_an_unlisted_file_is_a_clash(tmp_path):
    site = _fake_site(tmp_path)
    (site / "agents" / "__init__.py").write_text("from other import *  # another package\n")
    egg_info = site / "envs_pkg-1.0-py3.11.egg-info"
    egg_info.mkdir()
    (egg_info / "top_level.txt").write_text("envs\n")
    (site / "envs" / "core.py").write_text("")
    message = install_clash(str(site))
    assert "agents/__init__.py (not the recorded file)" in message
    assert "envs/core.py" in message
    assert "envs_pkg 1.0-py3.11" in message

    site = _fake_site(tmp_path / "second")
    (site / "envs" / "stray.py").write_text("")
    assert "files that no installed distribution lists (envs/stray.py)" in install_clash(str(site))


# --- the wheel, installed -----------------------------------------------------------------


def _isolated_env(target: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.update(PYTHONPATH=str(target), PYTHONSAFEPATH="1", PYTHONNOUSERSITE="1")
    env.setdefault("MUJOCO_GL", "egl")
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The wheel built from this tree, installed alone into a target folder."""
    base = tmp_path_factory.mktemp("wheel")
    source = base / "source"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("pyproject.toml", "README.md", "MANIFEST.in"):
        if (ROOT / name).is_file():
            source.mkdir(exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    for name in ("envs", "agents", "models", "hyperparams"):
        shutil.copytree(ROOT / name, source / name, ignore=ignore)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    build = [*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index"]
    subprocess.run([*build, str(source), "-w", str(base / "dist")], check=True, timeout=300)
    (wheel,) = (base / "dist").glob("minjerk_bench-*.whl")
    target = base / "target"
    install = [*pip, "install", "--no-deps", "--no-index", "--target", str(target)]
    subprocess.run([*install, str(wheel)], check=True, timeout=300)
    return target


def _run(target: Path, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        args, cwd=cwd, env=_isolated_env(target), capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow
def test_the_installed_wheel_evaluates_every_agent_from_another_folder(installed, tmp_path):
    script = textwrap.dedent(
        """
        import json, sys
        import gymnasium as gym
        import agents, envs
        from agents import training
        from agents.evaluation import evaluate

        out = {"envs": envs.__file__, "agents": agents.__file__,
               "installed": training.INSTALLED, "models": str(training.MODELS_DIR),
               "hyperparams": training.HYPERPARAMS_PATH.is_file(),
               "presets": len(training.presets()), "runs": str(training.runs_dir())}
        policy = agents.make("ppo", gym.make("MinJerk/PointReach1D-v0"))
        out["ppo"] = evaluate(policy, "MinJerk/PointReach1D-v0", 1, 0).summary["success"]["mean"]
        for env_id in ("MinJerk/PointReach2D-v0", "MinJerk/ArmReach-v0"):
            for name in agents.agents_for(env_id):
                result = evaluate(agents.make(name, env_id), env_id, 1, 0, agent_name=name)
                out[env_id + " " + name] = result.summary["jerk_ratio"]["mean"]
        json.dump(out, sys.stdout)
        """
    )
    done = _run(installed, [sys.executable, "-c", script], tmp_path)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert Path(out["envs"]).is_relative_to(installed)
    assert Path(out["agents"]).is_relative_to(installed)
    assert out["installed"] is True
    assert Path(out["models"]) == installed / "agents" / "_data" / "models"
    assert out["hyperparams"] and out["presets"] > 0
    assert Path(out["runs"]) == tmp_path / "runs"  # the current folder
    assert out["ppo"] == 1.0
    for env_id in ("MinJerk/PointReach2D-v0", "MinJerk/ArmReach-v0"):
        assert f"{env_id} ppo" in out and f"{env_id} feedback" in out
        assert f"{env_id} generic_ppo" in out and f"{env_id} sac" in out  # models/<agent>/


@pytest.mark.slow
def test_the_installed_console_scripts_run_and_write_in_the_current_folder(installed, tmp_path):
    bin_dir = installed / "bin"
    for name in SCRIPTS:
        command = bin_dir / ("minjerk-" + name.replace("_", "-"))
        assert command.is_file(), command
    done = _run(installed, [str(bin_dir / "minjerk-evaluate"), "--help"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "--agent" in done.stdout
    args = ["--env", "MinJerk/PointReach1D-v0", "--agent", "ppo", "--episodes", "1"]
    evaluate = [str(bin_dir / "minjerk-evaluate"), *args, "--out", "ppo.json"]
    done = _run(installed, evaluate, tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "ppo.json").read_text())["agent"] == "ppo"
    done = _run(installed, [str(bin_dir / "minjerk-evaluate"), *args[:-2]], tmp_path)
    assert done.returncode == 2  # --out missing
    done = _run(installed, [str(bin_dir / "minjerk-seed-example")], tmp_path)
    assert done.returncode == 0 and "jerk cost J*" in done.stdout


@pytest.mark.slow
def test_the_installed_wheel_refuses_to_share_a_package_folder(installed, tmp_path):
    target = tmp_path / "target"
    shutil.copytree(installed, target)
    _other_distribution(target, "openai_agents-0.3.0", {"agents/run.py": "", "agents/tool.py": ""})
    done = _run(target, [sys.executable, "-c", "import agents"], tmp_path)
    assert done.returncode == 1
    assert "ImportError" in done.stderr and "openai_agents 0.3.0" in done.stderr
    done = _run(target, [sys.executable, "-c", "import envs"], tmp_path)
    assert "openai_agents 0.3.0" in done.stderr

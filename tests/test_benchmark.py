"""The evaluation path, the command lines, the benchmark's jobs and the extension recipe."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

import agents
from agents.benchmark import Job, plan_jobs, run_jobs
from agents.evaluation import evaluate
from agents.io import atomic_write, atomic_write_json

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable


def run_script(name, *args, env=None, check=False):
    merged = dict(os.environ, **(env or {}))
    result = subprocess.run(
        [PYTHON, str(ROOT / "scripts" / name), *args],
        capture_output=True,
        text=True,
        env=merged,
        cwd=ROOT,
        timeout=300,
    )
    if check and result.returncode != 0:
        raise AssertionError(result.stdout + result.stderr)
    return result


def test_same_agent_same_seed_gives_identical_json(tmp_path):
    outputs = []
    for i in range(2):
        out = tmp_path / f"run{i}.json"
        run_script(
            "evaluate.py",
            "--env",
            "MinJerk/PointReach2D-TargetJump-v0",
            "--agent",
            "feedback",
            "--episodes",
            "3",
            "--seed",
            "5",
            "--out",
            str(out),
            "--trajectories",
            str(tmp_path / f"run{i}.npz"),
            check=True,
        )
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    data = json.loads(outputs[0])
    assert set(data) >= {"env", "agent", "seed", "episodes", "summary"}
    assert len(data["episodes"]) == 3
    assert set(data["summary"]["jerk_ratio"]) >= {"mean", "ci95"}
    with np.load(tmp_path / "run0.npz") as tr:
        assert tr["t"].shape[0] == 3 and tr["pos"].shape[:2] == tr["t"].shape
        assert tr["pos"].shape[-1] == 2
        for key in ("vel", "acc", "jerk", "target"):
            assert tr[key].shape == tr["pos"].shape


def test_every_agent_sees_the_same_episodes():
    feedback = evaluate(
        agents.make("feedback", "MinJerk/PointReach2D-v0"), "MinJerk/PointReach2D-v0", 4, 11
    )
    zero = evaluate(
        agents.make("zero", "MinJerk/PointReach2D-v0"), "MinJerk/PointReach2D-v0", 4, 11
    )
    np.testing.assert_array_equal(
        feedback.trajectories["pos"][:, 0], zero.trajectories["pos"][:, 0]
    )
    np.testing.assert_array_equal(
        feedback.trajectories["target"][:, 0], zero.trajectories["target"][:, 0]
    )
    assert [e["amplitude"] for e in feedback.episodes] == [e["amplitude"] for e in zero.episodes]


@pytest.mark.parametrize(
    "args,expected",
    [
        (["--env", "MinJerk/NoSuchTask-v0", "--agent", "feedback"], "MinJerk/PointReach1D-v0"),
        (["--env", "MinJerk/PointReach1D-v0", "--agent", "telepathy"], "feedback"),
        (
            ["--env", "MinJerk/PointReach1D-v0", "--agent", "ppo", "--model", "/no/such/model"],
            "/no/such/model",
        ),
        (
            ["--env", "MinJerk/PointReach1D-v0", "--agent", "feedback", "--episodes", "0"],
            "positive integer",
        ),
        (
            ["--env", "MinJerk/PointReach1D-v0", "--agent", "feedback", "--episodes", "-3"],
            "positive integer",
        ),
    ],
)
def test_evaluate_bad_command_lines_exit_2(tmp_path, args, expected):
    result = run_script("evaluate.py", *args, "--out", str(tmp_path / "x.json"))
    assert result.returncode == 2, result.stderr
    assert expected in result.stderr
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize(
    "args,expected",
    [
        (["--envs", "MinJerk/NoSuchTask-v0"], "MinJerk/PointReach2D-v0"),
        (["--agents", "telepathy"], "min_jerk"),
        (["--launcher", "kubernetes"], "submitit"),
        (["--episodes", "0"], "positive integer"),
    ],
)
def test_benchmark_bad_command_lines_exit_2(tmp_path, args, expected):
    result = run_script("benchmark.py", *args, "--out", str(tmp_path))
    assert result.returncode == 2, result.stderr
    assert expected in result.stderr


def test_benchmark_writes_everything_and_a_rerun_skips(tmp_path):
    args = [
        "--episodes",
        "2",
        "--envs",
        "MinJerk/PointReach1D-v0",
        "MinJerk/PointReach2D-TargetJump-v0",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    first = run_script("benchmark.py", *args, check=True)
    assert "skipped" in first.stdout
    for name in ("benchmark.md", "benchmark.csv", "benchmark.json"):
        assert (tmp_path / name).stat().st_size > 0
    for figure in (
        "seed_min_jerk",
        "speed_profiles_by_order",
        "summary",
        "responses",
        "agents_PointReach1D-v0",
        "learned_gains",
    ):
        assert (tmp_path / "figures" / f"{figure}.png").stat().st_size > 1000
    table = (tmp_path / "benchmark.md").read_text()
    assert "## MinJerk/PointReach1D-v0" in table and "| optimal |" in table
    second = run_script("benchmark.py", *args, check=True)
    assert second.stdout.startswith("0 jobs run")


def test_atomic_write_leaves_no_partial_file_when_interrupted(tmp_path):
    target = tmp_path / "result.json"

    def half_then_fail(file):
        file.write('{"half": ')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_then_fail)
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_job_killed_mid_write_leaves_no_result_file(tmp_path):
    target = tmp_path / "jobs" / "killed.json"
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from agents.io import atomic_write
        def slow(file):
            file.write('{{"partial": ')
            file.flush()
            print("writing", flush=True)
            time.sleep(60)
        atomic_write({str(target)!r}, slow)
    """)
    process = subprocess.Popen([PYTHON, "-c", code], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "writing"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not target.exists()
    atomic_write_json(target, {"done": True})  # a rerun writes it whole
    assert json.loads(target.read_text()) == {"done": True}


def test_submitit_launcher_runs_the_same_jobs_locally(tmp_path):
    pytest.importorskip("submitit")
    jobs = plan_jobs(["MinJerk/PointReach1D-v0"], 2, 0, ["feedback", "zero"])
    ran, skipped = run_jobs(
        jobs,
        tmp_path,
        launcher="submitit",
        submitit_options={"cluster": "local", "timeout_min": 5},
        progress=False,
    )
    assert len(ran) == 2 and not skipped
    local = tmp_path / "local"
    run_jobs(jobs, local, launcher="local", workers=1, progress=False)
    for job in jobs:
        a = json.loads(job.result_path(tmp_path).read_text())
        b = json.loads(job.result_path(local).read_text())
        assert a["episodes"] == b["episodes"]


def test_a_result_of_another_job_or_policy_is_redone(tmp_path):
    from dataclasses import replace

    from agents.benchmark import is_current, model_digest

    jobs = plan_jobs(["MinJerk/PointReach1D-v0"], 2, 0, ["feedback"])
    ran, _ = run_jobs(jobs, tmp_path, workers=1, progress=False)
    assert ran == jobs and is_current(jobs[0], tmp_path)
    assert run_jobs(jobs, tmp_path, workers=1, progress=False) == ([], jobs)
    # the same file name, written for another policy: stale, so it runs again
    other = [replace(jobs[0], model_digest="0123456789abcdef")]
    assert other[0].stem == jobs[0].stem and not is_current(other[0], tmp_path)
    ran, skipped = run_jobs(other, tmp_path, workers=1, progress=False)
    assert ran == other and not skipped and is_current(other[0], tmp_path)
    jobs[0].result_path(tmp_path).write_text("{not json")
    assert not is_current(other[0], tmp_path)
    # the digest follows the policy files
    (tmp_path / "model.zip").write_bytes(b"weights")
    first = model_digest(tmp_path)
    (tmp_path / "vecnormalize.pkl").write_bytes(b"statistics")
    second = model_digest(tmp_path)
    (tmp_path / "model.zip").write_bytes(b"retrained")
    assert len({first, second, model_digest(tmp_path)}) == 3 and len(first) == 16
    ppo = plan_jobs(["MinJerk/PointReach1D-v0"], 2, 0, ["ppo"])
    assert ppo[0].model_digest == model_digest(ppo[0].model)


def test_a_job_is_its_task_agent_seed_episodes_and_code_not_the_imported_modules(tmp_path):
    from dataclasses import replace

    from agents.benchmark import code_digest, is_current

    (tmp_path / "my_tasks.py").write_text(EXTENSION)
    sys.path.insert(0, str(tmp_path))
    try:
        plain = plan_jobs(["MinJerk/PointReach1D-v0"], 2, 0, ["zero"])
        extended = plan_jobs(["MinJerk/PointReach1D-v0"], 2, 0, ["zero"], ["my_tasks"])
        assert plain[0].identity() == extended[0].identity()
        run_jobs(extended, tmp_path, workers=1, progress=False)
        assert is_current(plain[0], tmp_path)  # a plain run reuses it
        slow = plan_jobs(["MinJerk/SlowReach-v0"], 2, 0, ["zero"], ["my_tasks"])
        # the user's task depends on the user's module: its source is in the digest
        assert slow[0].code_digest != plain[0].code_digest
        first = code_digest(["my_tasks"])
        (tmp_path / "my_tasks.py").write_text(EXTENSION + "\n# edited\n")
        sys.modules.pop("my_tasks")
        assert code_digest(["my_tasks"]) != first
        assert not is_current(replace(plain[0], code_digest="0" * 16), tmp_path)
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("my_tasks", None)


def test_the_report_and_command_lines_are_not_in_the_code_digest(monkeypatch):
    from pathlib import Path

    from agents.benchmark import code_digest

    before = code_digest(["agents"])
    read = Path.read_bytes

    def edited(names):
        def read_bytes(path):
            data = read(path)
            return data + b"# edited" if path.as_posix().endswith(names) else data

        return read_bytes

    report = ("agents/report/__init__.py", "agents/report/figures.py")
    monkeypatch.setattr(Path, "read_bytes", edited((*report, "agents/cli/train.py")))
    assert code_digest(["agents"]) == before
    monkeypatch.setattr(Path, "read_bytes", edited(("agents/registry.py",)))
    assert code_digest(["agents"]) != before


def test_jobs_are_named_by_their_fields():
    job = Job("MinJerk/PointReach2D-v0", "feedback", 3, 10)
    assert job.stem == "PointReach2D-v0__feedback__s3__n10"


EXTENSION = '''
"""A task added outside the project: a slow 1-D reach (the README's extension recipe)."""
import gymnasium as gym
from envs.point_reach import PointReachEnv


class SlowReachEnv(PointReachEnv):
    def __init__(self, **kwargs):
        kwargs.setdefault("dim", 1)
        kwargs.setdefault("duration_range", (1.0, 1.0))
        super().__init__(**kwargs)


if "MinJerk/SlowReach-v0" not in gym.registry:
    gym.register(id="MinJerk/SlowReach-v0", entry_point=SlowReachEnv, max_episode_steps=1000)
'''


def test_a_new_task_is_evaluated_and_benchmarked_without_editing_the_project(tmp_path):
    (tmp_path / "my_tasks.py").write_text(EXTENSION)
    env = {"PYTHONPATH": str(tmp_path)}
    out = tmp_path / "slow.json"
    run_script(
        "evaluate.py",
        "--gym-packages",
        "my_tasks",
        "--env",
        "MinJerk/SlowReach-v0",
        "--agent",
        "feedback",
        "--episodes",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        env=env,
        check=True,
    )
    data = json.loads(out.read_text())
    assert data["summary"]["duration"]["mean"] == pytest.approx(1.0)
    assert data["summary"]["success"]["mean"] == 1.0
    run_script(
        "benchmark.py",
        "--gym-packages",
        "my_tasks",
        "--envs",
        "MinJerk/SlowReach-v0",
        "--episodes",
        "2",
        "--out",
        str(tmp_path / "bench"),
        "--no-progress",
        env=env,
        check=True,
    )
    table = (tmp_path / "bench" / "benchmark.md").read_text()
    assert "## MinJerk/SlowReach-v0" in table and "| feedback |" in table


TINY_PRESET = """
default: &default
  policy: MlpPolicy
  n_envs: 2
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  learning_rate: lin_1e-3
  normalize: true
  policy_kwargs: "dict(net_arch=[8], activation_fn=nn.Tanh)"
MinJerk/SlowReach-v0:
  <<: *default
  n_timesteps: 256
"""


def test_a_new_task_trains_and_resumes_without_editing_the_project(tmp_path):
    (tmp_path / "my_tasks.py").write_text(EXTENSION)
    (tmp_path / "my_ppo.yml").write_text(TINY_PRESET)
    env = {"PYTHONPATH": str(tmp_path)}
    run = tmp_path / "run"
    common = ["--no-progress", "--no-evaluate", "--eval-freq", "128", "--eval-episodes", "2"]
    unknown = run_script("train.py", "--env", "MinJerk/SlowReach-v0", env=env)
    assert unknown.returncode == 2 and "unknown env id" in unknown.stderr
    missing = run_script("train.py", "--gym-packages", "no_such_tasks", "--env", "x", env=env)
    assert missing.returncode == 2 and "--gym-packages" in missing.stderr
    run_script(
        "train.py",
        "--gym-packages",
        "my_tasks",
        "--env",
        "MinJerk/SlowReach-v0",
        "--hyperparams",
        str(tmp_path / "my_ppo.yml"),
        "--out",
        str(run),
        *common,
        env=env,
        check=True,
    )
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_id"] == "MinJerk/SlowReach-v0"
    assert config["run"]["gym_packages"] == ["my_tasks"]
    # --resume imports the recorded package itself.
    run_script("train.py", "--resume", str(run), "--timesteps", "512", *common, env=env, check=True)
    assert json.loads((run / "training.json").read_text())["steps"] == 512
    scored = tmp_path / "ppo.json"
    run_script(
        "evaluate.py",
        *("--gym-packages", "my_tasks", "--env", "MinJerk/SlowReach-v0", "--agent", "ppo"),
        *("--model", str(run), "--episodes", "2", "--seed", "0", "--out", str(scored)),
        env=env,
        check=True,
    )
    assert json.loads(scored.read_text())["summary"]["duration"]["mean"] == pytest.approx(1.0)


def test_atomic_writes_get_the_usual_permissions(tmp_path):
    path = atomic_write_json(tmp_path / "r.json", {"a": 1})
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


class _PointOnlyAgent:
    """A test agent that applies to the point mass only."""

    def __init__(self, config):
        self.dim = config.dim

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        return np.zeros(observation.shape[:-1] + (self.dim,)), state


@pytest.fixture
def point_only_agent():
    name = "test_point_only"
    agents.register(
        agents.AgentSpec(
            name,
            frozenset({"point"}),
            lambda config, env: _PointOnlyAgent(config),
            "tab:cyan",
            "a point-mass-only agent of the tests",
        )
    )
    yield name
    agents.unregister(name)


def test_an_agent_applies_only_where_it_declares(point_only_agent):
    point, arm = "MinJerk/PointReach2D-v0", "MinJerk/ArmReach-v0"
    assert point_only_agent in agents.agents_for(point)
    assert point_only_agent not in agents.agents_for(arm)
    arm_agents = ("informed", "feedback", "min_jerk", "ppo", "generic_ppo", "sac", "zero")
    assert agents.agents_for(arm) == arm_agents  # the generic ones: runs shipped for ArmReach-v0
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make(point_only_agent, arm)
    jobs = plan_jobs([point, arm], 1, 0, agent_names=[point_only_agent])
    assert [(job.env_id, job.agent) for job in jobs] == [(point, point_only_agent)]
    assert isinstance(agents.make(point_only_agent, point), _PointOnlyAgent)


def test_unregister_leaves_the_suite_agents(point_only_agent):
    assert agents.agent_names()[-1] == point_only_agent
    with pytest.raises(ValueError, match="already registered"):
        agents.register(agents.registry.agent_spec("zero"))
    with pytest.raises(ValueError, match="suite's own"):
        agents.unregister("zero")

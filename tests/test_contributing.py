"""CONTRIBUTING.md's checklists, followed once by a test: a variant, a task and an agent
defined in this file alone run through the benchmark and its report.

The variant ``GainDrop``: from a step drawn in its window, the command's gain drops to
``factor`` (a weakened actuator). It is a frozen dataclass with its parameters, checks, draw
from the episode's named draws and metric, as the suite's variants are; the point-mass
family takes it through a configuration subclass (its field and default) and an environment
subclass (its draw at reset, its effect in ``step``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.benchmark import load_results, plan_jobs, run_jobs
from agents.report import build_report
from envs import checks
from envs.point_reach import PointReachConfig, PointReachEnv
from envs.tasks import TaskSpec, register_task, task_spec, unregister_task
from envs.variants import Draws

TASK_ID = "Contrib/GainDropReach-v0"
AGENT = "contrib_gain_aware"


@dataclass(frozen=True)
class GainDrop:
    """From a step drawn uniformly in ``window`` (fractions of D), actions act at ``factor``."""

    factor: float = 0.5
    window: tuple[float, float] = (0.2, 0.6)

    switch: ClassVar[str] = "gain_drop"
    prefix: ClassVar[str] = "gain_drop_"
    metric_keys: ClassVar[tuple[str, ...]] = ("gain_drop_time",)

    def __post_init__(self) -> None:
        checks.interval("gain_drop_window", self.window, 0.0, 1.0)
        if not 0.0 < self.factor <= 1.0:
            raise ValueError(f"gain_drop_factor must be in (0, 1], got {self.factor!r}")

    def onset_steps(self, draws: Draws, steps) -> np.ndarray:
        lo, hi = self.window
        return np.round((lo + (hi - lo) * draws.onset) * steps).astype(np.int64)

    def metrics(self, onset_step, control_step: float) -> dict:
        return {"gain_drop_time": np.asarray(onset_step) * control_step}


@dataclass(frozen=True)
class GainDropConfig(PointReachConfig):
    VARIANTS: ClassVar[tuple] = PointReachConfig.VARIANTS + (GainDrop(),)

    gain_drop: GainDrop | None = None


class GainDropReachEnv(PointReachEnv):
    """The point mass with :class:`GainDrop`."""

    config_class = GainDropConfig

    def __init__(
        self,
        gain_drop: bool = False,
        gain_drop_factor: float = 0.5,
        gain_drop_window: tuple[float, float] = (0.2, 0.6),
        **kwargs,
    ):
        super().__init__(
            gain_drop=gain_drop,
            gain_drop_factor=gain_drop_factor,
            gain_drop_window=gain_drop_window,
            **kwargs,
        )

    def reset(self, *, seed=None, options=None):
        observation, info = super().reset(seed=seed, options=options)
        drop = self.config.gain_drop
        if drop:
            batch = self.batch
            batch.event_steps["gain_drop"][:] = drop.onset_steps(batch.draws, batch.steps)
        return observation, info

    def step(self, action):
        drop = self.config.gain_drop
        if drop and self.elapsed_steps >= self.batch.event_steps["gain_drop"][0]:
            action = np.asarray(action, dtype=np.float64) * drop.factor
        return super().step(action)


class GainAwareAgent:
    """``feedback``'s commands, divided by the drop's factor from the end of its window on,
    when the drop has happened whatever was drawn (it knows the task's published
    configuration and reads the elapsed fraction of D off the observation's time to go)."""

    def __init__(self, config, env):
        self.drop = config.gain_drop
        self.inner = agents.make("feedback", env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, state = self.inner.predict(observation, state, episode_start, deterministic)
        elapsed = 1.0 - np.asarray(observation)[..., -2:-1]
        if self.drop:
            action = np.where(elapsed >= self.drop.window[1], action / self.drop.factor, action)
        return action, state


@pytest.fixture
def contributed(tmp_path):
    register_task(
        TaskSpec(
            TASK_ID,
            "point",
            GainDropReachEnv,
            {"dim": 2, "gain_drop": True, "action_scale": 4.0},
            variants=("gain_drop",),
        )
    )
    agents.register(
        agents.AgentSpec(
            AGENT,
            frozenset({"point"}),
            lambda config, env: GainAwareAgent(config, env),
            "tab:olive",
            "feedback, told of the gain drop (a contributed agent of the tests)",
        )
    )
    yield
    agents.unregister(AGENT)
    unregister_task(TASK_ID)


def test_the_variant_is_a_parameter_set_of_the_configuration():
    assert GainDropConfig.parameters()["gain_drop"] is False
    assert GainDropConfig.parameters()["gain_drop_factor"] == 0.5
    config = GainDropConfig.from_kwargs(gain_drop=True, gain_drop_window=[0.3, 0.4])
    assert config.gain_drop == GainDrop(window=(0.3, 0.4))
    with pytest.raises(ValueError, match="gain_drop_factor"):
        GainDropConfig.from_kwargs(gain_drop_factor=2.0)  # checked with the variant off


def test_the_variant_acts_and_reports_its_metric(contributed):
    env = gym.make(TASK_ID)
    assert env.unwrapped.config.gain_drop == GainDrop()
    plain = gym.make("MinJerk/PointReach2D-v0", action_scale=4.0)
    for seed in range(3):
        results = []
        for source in (env, plain):
            source.reset(seed=seed)
            done = False
            while not done:
                _, _, terminated, truncated, info = source.step(np.full(2, 0.1))
                done = terminated or truncated
            results.append(info["metrics"])
        dropped, nominal = results
        steps = env.unwrapped.batch.steps[0]
        onset = round((0.2 + 0.4 * env.unwrapped.batch.draws.onset[0]) * steps)
        assert dropped["gain_drop_time"] == pytest.approx(onset * 0.01)
        # the same reach (the same draws), less jerk after the drop
        assert dropped["amplitude"] == nominal["amplitude"]
        assert dropped["jerk_cost"] < nominal["jerk_cost"]
    copy = pickle_round_trip(env.unwrapped)
    assert copy.config == env.unwrapped.config


def pickle_round_trip(env):
    import pickle

    return pickle.loads(pickle.dumps(env))


def test_the_task_and_the_agent_run_through_the_benchmark_and_the_report(contributed, tmp_path):
    spec = task_spec(TASK_ID)
    assert spec.family == "point" and spec.variants == ("gain_drop",)
    assert AGENT in agents.agents_for(TASK_ID)
    assert AGENT not in agents.agents_for("MinJerk/ArmReach-v0")
    jobs = plan_jobs([TASK_ID], 3, 0, agent_names=[AGENT, "feedback", "zero"])
    assert sorted(job.agent for job in jobs) == sorted([AGENT, "feedback", "zero"])
    out = tmp_path / "bench"
    ran, skipped = run_jobs(jobs, out, workers=1, progress=False)
    assert len(ran) == 3 and not skipped
    results = load_results(jobs, out)
    by_agent = {r["job"]["agent"]: r for r in results}
    assert "gain_drop_time" in by_agent[AGENT]["summary"]
    build_report(results, jobs, out, readme=tmp_path / "README.md", model_root=tmp_path)
    table = (out / "benchmark.md").read_text()
    assert f"## {TASK_ID}" in table and f"| {AGENT} |" in table
    data = json.loads((out / "benchmark.json").read_text())
    assert TASK_ID in json.dumps(data)

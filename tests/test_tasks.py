"""The task table (``envs.tasks``): every decision about a task reads its spec, not its id.

The tasks registered here have ids that name nothing (or the wrong family), so a decision
that read an id, a folder name or a class name would get them wrong.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import agents.report as report
import envs
from agents.benchmark import plan_jobs
from agents.report.manifest import FigureRecord
from agents.training import bars_for, preset_bars
from envs import registration
from envs.tasks import (
    TASKS,
    Bar,
    Preset,
    TaskSpec,
    register_task,
    task_spec,
    unregister_task,
    variants_of,
)

POINT_AGENTS = ("optimal", "feedback", "min_jerk", "ppo", "zero")
ARM_AGENTS = ("informed", "feedback", "min_jerk", "ppo", "zero")
#: A point-mass task whose id says "arm" and "jump" but whose kwargs push: its spec decides.
ODD_POINT = TaskSpec(
    "Oddities/ArmReach-TargetJump-v7",
    "point",
    "envs.point_reach:PointReachEnv",
    {"dim": 2, "perturbation": True, "action_scale": 4.0},
    "envs.point_reach_vector:PointReachVectorEnv",
    bars=(Bar("success", 0.5, at_least=True), Bar("endpoint_error", 0.02, name="error_m")),
    presets=(Preset("-wide", (Bar("jerk_ratio", 3.0),)), Preset("-first", stage=True)),
)
#: An arm task whose id says "point" and names no variant, with a target jump.
ODD_ARM = TaskSpec(
    "Oddities/PointReach1D-v0",
    "arm",
    "envs.arm_reach:ArmReachEnv",
    {"target_jump": True},
    figures=("arm_centre_out",),
)


@pytest.fixture
def odd_tasks():
    for spec in (ODD_POINT, ODD_ARM):
        register_task(spec)
    yield ODD_POINT, ODD_ARM
    for spec in (ODD_POINT, ODD_ARM):
        unregister_task(spec.id)


def test_the_tables_of_ids_and_kwargs_are_read_off_the_task_table():
    assert envs.ENV_IDS == registration.ENV_IDS == tuple(spec.id for spec in TASKS)
    assert registration.POINT_ENV_IDS == tuple(s.id for s in TASKS if s.family == "point")
    assert registration.ARM_ENV_IDS == tuple(s.id for s in TASKS if s.family == "arm")
    for spec in TASKS:
        family = registration.POINT_TASKS if spec.family == "point" else registration.ARM_TASKS
        assert family[spec.name] == spec.kwargs == gym.spec(spec.id).kwargs
        assert gym.spec(spec.id).entry_point == spec.entry_point
        assert gym.spec(spec.id).vector_entry_point == spec.vector_entry_point
        assert task_spec(spec.id) is spec


def test_the_suite_keeps_its_ids_kwargs_and_variants():
    variants = {spec.name: spec.variants for spec in TASKS}
    assert variants == {
        "PointReach1D-v0": (),
        "PointReach2D-v0": (),
        "PointReach3D-v0": (),
        "PointReach2D-TargetJump-v0": ("target_jump",),
        "PointReach2D-Perturbed-v0": ("perturbation",),
        "ArmReach-v0": (),
        "ArmReach-TargetJump-v0": ("target_jump",),
        "ArmReach-Perturbed-v0": ("perturbation",),
        "PointReach1D-Variance-v0": (),
        "ArmReach-TorqueChange-v0": (),
    }
    assert gym.spec("MinJerk/PointReach2D-TargetJump-v0").kwargs == {
        "dim": 2,
        "target_jump": True,
        "action_scale": 8.0,
    }
    assert gym.spec("MinJerk/ArmReach-TorqueChange-v0").kwargs == {"cost": "torque_change"}


def test_variants_follow_the_kwargs_a_task_is_made_with():
    spec = task_spec("MinJerk/PointReach2D-v0", perturbation=True)
    assert spec.variants == ("perturbation",) and spec.kwargs["perturbation"] is True
    assert task_spec("MinJerk/PointReach2D-TargetJump-v0", target_jump=False).variants == ()
    assert task_spec("MinJerk/PointReach2D-v0").variants == ()  # the table is not changed
    assert variants_of({"target_jump": True, "perturbation": True}) == (
        "target_jump",
        "perturbation",
    )


def test_the_quality_bars_of_the_suite():
    summary = {"endpoint_error_rel": 0.0, "terminal_speed_rel": 0.0, "success": 1.0}
    summary.update(jerk_ratio=1.0, endpoint_error=0.0)

    def limits(name):
        return {k: (b["limit"], "at_least" in b) for k, b in bars_for(name, summary).items()}

    nominal = {
        "endpoint_error_rel": (0.01, False),
        "terminal_speed_rel": (0.05, False),
        "success": (0.95, True),
        "jerk_ratio": (1.10, False),
    }
    arm = {"endpoint_error_m": (0.005, False), "success": (0.90, True), "jerk_ratio": (1.5, False)}
    for name in ("PointReach1D-v0", "PointReach2D-v0", "PointReach3D-v0"):
        assert limits(name) == nominal
    for name in ("PointReach2D-TargetJump-v0", "PointReach2D-Perturbed-v0"):
        assert limits(name) == {"success": (0.90, True)}
    for name in ("ArmReach-v0", "ArmReach-TargetJump-v0", "ArmReach-Perturbed-v0"):
        assert limits(name) == arm
    for name in ("ArmReach-v0-stage1", "ArmReach-TargetJump-v0-stage1"):
        assert limits(name) == arm
    for name in (
        "PointReach1D-v0-order2",
        "PointReach1D-v0-order4-stage1",
        "PointReach1D-v0-order4",
    ):
        assert limits(name) == {"endpoint_error_rel": (0.01, False)}
    for name in ("PointReach1D-v0-stage1", "PointReach2D-TargetJump-v0-stage1", "SlowReach-v0"):
        assert limits(name) == {}
    assert all(b["pass"] for b in bars_for("PointReach2D-v0", summary).values())


def test_a_registered_task_is_placed_by_its_spec_not_its_id(odd_tasks):
    point, arm = odd_tasks
    assert agents.agents_for(point.id) == POINT_AGENTS
    assert agents.agents_for(arm.id) == ARM_AGENTS
    assert agents.agents_for(gym.make(point.id)) == POINT_AGENTS
    assert type(agents.make("feedback", arm.id)).__module__ == "agents.arm_baselines"
    assert task_spec(point.id).variants == ("perturbation",)
    assert task_spec(arm.id).variants == ("target_jump",)
    jobs = plan_jobs([point.id], 1, 0)
    assert [job.agent for job in jobs] == ["optimal", "feedback", "min_jerk", "zero"]


def test_a_registered_task_has_the_bars_of_its_spec_and_presets(odd_tasks):
    summary = {"success": 0.6, "endpoint_error": 0.03, "jerk_ratio": 2.0}
    bars = bars_for("ArmReach-TargetJump-v7", summary)
    assert {k: b["pass"] for k, b in bars.items()} == {"success": True, "error_m": False}
    assert bars_for("ArmReach-TargetJump-v7-wide", summary)["jerk_ratio"]["pass"] is True
    assert preset_bars("ArmReach-TargetJump-v7-first") == ()
    # the suite's task of the same name keeps its own bars (the suite is looked up first)
    assert preset_bars("PointReach1D-v0")[0].name == "endpoint_error_rel"


def _trajectories(dim=2, episodes=8):
    t = np.tile(np.linspace(0.0, 0.5, 6), (episodes, 1))
    pos = np.zeros((episodes, 6, dim)) + np.linspace(0, 0.1, 6)[None, :, None]
    return {"t": t, "pos": pos, "vel": pos * 2, "target": np.full((episodes, 6, dim), 0.1)}


def test_the_report_draws_a_registered_task_by_its_spec(odd_tasks, tmp_path, monkeypatch):
    point, arm = odd_tasks
    drawn = {}

    def capture(name):
        def draw(data, path):
            drawn[name] = data
            return None

        return draw

    monkeypatch.setattr(report, "figure_responses", capture("responses"))
    monkeypatch.setattr(report, "figure_arm", capture("arm"))
    monkeypatch.setattr(report, "figure_agents", lambda task, shown, path: None)
    trajectories = {
        "MinJerk/PointReach2D-v0": {"feedback": _trajectories()},
        point.id: {"feedback": _trajectories()},
        arm.id: {"min_jerk": _trajectories()},
    }
    report._make_trajectory_figures(FigureRecord(tmp_path), trajectories)
    assert list(drawn["responses"]) == [point.name, arm.name]
    assert list(drawn["arm"]) == ["min_jerk"] and drawn["arm"]["min_jerk"]["pos"].shape[0] == 8
    folders = {folder.name for folder in report.gain_folders(tmp_path)}
    assert {"ArmReach-TargetJump-v7", "ArmReach-TargetJump-v7-wide"} <= folders
    assert not {"ArmReach-TargetJump-v7-first", "PointReach1D-v0-stage1"} & folders
    assert "ArmReach-v0" not in folders


class _SlowReachEnv(gym.Env):
    """A task outside the table (registered with Gymnasium only) with a point-mass config."""

    def __init__(self, **kwargs):
        from envs.point_reach import PointReachEnv

        self._env = PointReachEnv(**{"dim": 2, "target_jump": True, **kwargs})
        self.config = self._env.config
        self.action_space, self.observation_space = (
            self._env.action_space,
            self._env.observation_space,
        )


def test_a_gymnasium_id_outside_the_table_gets_a_spec_from_its_configuration():
    env_id = "Oddities/Unlisted-v0"
    gym.register(env_id, entry_point=_SlowReachEnv)
    try:
        spec = task_spec(env_id)
        assert (spec.family, spec.variants, spec.bars) == ("point", ("target_jump",), ())
        assert task_spec(env_id, target_jump=False).variants == ()
        assert agents.agents_for(env_id) == POINT_AGENTS
    finally:
        gym.registry.pop(env_id)
    pendulum = task_spec("Pendulum-v1")
    assert (pendulum.family, pendulum.variants) == (None, ())


def test_register_task_refuses_a_taken_id_and_unregister_keeps_the_suite(odd_tasks):
    with pytest.raises(ValueError, match="already registered"):
        register_task(ODD_POINT)
    with pytest.raises(ValueError, match="already registered"):
        register_task(TASKS[0])
    with pytest.raises(ValueError, match="suite's own"):
        unregister_task(TASKS[0].id)
    assert gym.spec(ODD_POINT.id).kwargs == ODD_POINT.kwargs

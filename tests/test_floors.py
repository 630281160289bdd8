"""The variants' jerk floors: closed forms where they exist, and every agent above them."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import envs  # noqa: F401  (registers the suite)
from agents.floors import jump_floor, push_onset_floor
from agents.training import run_episodes
from envs.analytic import discrete_min_jerk_cost


def mean_ratio(env_id: str, name: str, episodes: int, seed: int) -> float:
    agent = agents.make(name, env_id)
    return float(np.mean([r["jerk_ratio"] for r in run_episodes(agent, env_id, episodes, seed)]))


@pytest.mark.parametrize("fraction, angle", [(0.3, 60.0), (0.1, 90.0)])
def test_jump_floor_is_the_closed_form_when_only_the_side_is_unknown(fraction, angle):
    # Jump time tau and angle a known, side unknown: the optimum heads for the mean target
    # (cos a of the way), then moves sin a A sideways in the N - k steps left, so its jerk
    # is cos^2 a C_N(A, D) + sin^2 a C_{N-k}(A, D - tau), C the discrete least cost (in
    # continuous time cos^2 a + sin^2 a (D / (D - tau))^5 J*), on both sides alike.
    floors = jump_floor(
        "MinJerk/PointReach2D-TargetJump-v0",
        4,
        0,
        jump_window=(fraction, fraction),
        jump_angle_range_deg=(angle, angle),
    )
    a, duration, steps = np.deg2rad(angle), 0.5, 50
    k = round(fraction * steps)
    cost = np.cos(a) ** 2 * discrete_min_jerk_cost(1.0, duration, steps)
    cost += np.sin(a) ** 2 * discrete_min_jerk_cost(1.0, duration * (1 - fraction), steps - k)
    # The terminal weight 1e6 makes landing a near-constraint: 1e-5 relative.
    np.testing.assert_allclose(floors, cost / (720.0 / duration**5), rtol=1e-4)


def test_jump_floor_lies_below_every_arm_agent_that_reaches_the_target():
    floor = jump_floor("MinJerk/ArmReach-TargetJump-v0", 40, 0).mean()
    assert 2.0 < floor < 8.0
    for name in ("feedback", "ppo"):
        assert mean_ratio("MinJerk/ArmReach-TargetJump-v0", name, 40, 0) > floor, name


def test_push_onset_floor_of_the_point_mass_is_the_pulse_ramp():
    # 1 N on 1 kg ramping over 0.02 s: jerk 50 m/s^3 over the first 0.01 s step, 25 m^2/s^5.
    env_id = "MinJerk/PointReach2D-Perturbed-v0"
    floors = push_onset_floor(env_id, 4, 0, postures=1)
    env = gym.make(env_id)
    for j, floor in enumerate(floors):
        env.reset(seed=j)
        while True:
            _, _, terminated, truncated, info = env.step(np.zeros(2))
            if terminated or truncated:
                break
        m = info["metrics"]
        star = 720.0 * m["amplitude"] ** 2 / m["duration"] ** 5
        assert floor == pytest.approx(1.0 + 25.0 / star, rel=1e-9)


def test_push_onset_floor_of_the_arm_lies_below_every_agent():
    env_id = "MinJerk/ArmReach-Perturbed-v0"
    floors = push_onset_floor(env_id, 12, 0)
    assert np.all(floors > 1.0)
    for name in ("min_jerk", "feedback", "informed", "ppo"):
        assert mean_ratio(env_id, name, 12, 0) > floors.mean(), name


def test_floors_refuse_tasks_without_the_variant():
    with pytest.raises(ValueError, match="perturbation"):
        push_onset_floor("MinJerk/ArmReach-v0", 1, 0)
    with pytest.raises(ValueError, match="target_jump"):
        jump_floor("MinJerk/PointReach2D-v0", 1, 0)
    with pytest.raises(ValueError, match="episodes"):
        jump_floor("MinJerk/ArmReach-TargetJump-v0", 0, 0)


def test_floors_script_writes_its_table_and_refuses_bad_arguments(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "floors.py"
    out = tmp_path / "floors.json"
    done = subprocess.run(
        [sys.executable, str(script), "--episodes", "2", "--json", str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = json.loads(out.read_text())["rows"]
    assert [row["env"] for row in rows] == [
        "MinJerk/PointReach2D-TargetJump-v0",
        "MinJerk/ArmReach-TargetJump-v0",
        "MinJerk/PointReach2D-Perturbed-v0",
        "MinJerk/ArmReach-Perturbed-v0",
    ]
    assert all(row["median"] > 1.0 and row["episodes"] == 2 for row in rows)
    assert "ArmReach-Perturbed-v0" in done.stdout
    bad = subprocess.run(
        [sys.executable, str(script), "--episodes", "-1"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and "--episodes" in bad.stderr

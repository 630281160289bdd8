"""The variant comparison: PPO beside the analytic agents and the floor on the same episodes."""

from __future__ import annotations

import json

import pytest

from agents.cli import variant_bars
from agents.training.variants import VARIANT_BARS, variant_comparison

PUSH = "MinJerk/PointReach2D-Perturbed-v0"


@pytest.mark.parametrize(
    "argv",
    [
        ["--episodes", "0"],
        ["--seed", "-1"],
        ["--env", "MinJerk/PointReach1D-v0"],
        ["--model", "models/PointReach2D-Perturbed-v0"],
        ["--env", PUSH, "--model", "no/such/folder"],
    ],
)
def test_a_bad_command_line_exits_2_before_any_work(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        variant_bars.main(argv)
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip()


def test_every_variant_task_of_the_suite_has_its_bars():
    assert len(variant_bars.VARIANT_TASKS) == 4
    assert set(VARIANT_BARS) == {
        (family, variant)
        for family in ("point", "arm")
        for variant in ("target_jump", "perturbation")
    }


@pytest.mark.slow
def test_the_comparison_runs_every_agent_on_the_same_episodes(tmp_path):
    out = tmp_path / "variants.json"
    assert variant_bars.main(["--env", PUSH, "--episodes", "3", "--json", str(out)]) == 0
    result = json.loads(out.read_text())["results"][0]
    assert result["reference"] == "optimal" and set(result["agents"]) == {
        "optimal",
        "feedback",
        "floor",
    }
    # the floor bounds the optimum's cost, which bounds what the others pay on average
    agents = result["agents"]
    assert agents["floor"]["jerk_ratio_mean"] <= agents["optimal"]["jerk_ratio_mean"] + 1e-9
    assert set(result["bars"]) == {"jerk_ratio_to_optimal", "success"}
    again = variant_comparison(PUSH, ["models/PointReach2D-Perturbed-v0"], episodes=3)
    assert again["ppo"][0]["jerk_ratio"] == result["ppo"][0]["jerk_ratio"]  # same seed, same


def test_a_task_without_variants_is_refused():
    with pytest.raises(ValueError, match="no variant with bars"):
        variant_comparison("MinJerk/PointReach1D-v0", ["models/PointReach1D-v0"], episodes=1)

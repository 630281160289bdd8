"""Each task parameter is written once: the configuration dataclass is the list.

The environments' constructors, their docstrings' argument lists and the registered
``gym.make`` kwargs are held to :meth:`envs.task_config.KeywordConfig.parameters`.
"""

from __future__ import annotations

import inspect
import re

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.arm_reach import ArmReachConfig, ArmReachEnv
from envs.point_reach import PointReachConfig, PointReachEnv
from envs.task_config import RENDER_ARGUMENTS
from envs.variants import ForcePulse, TargetJump

FAMILIES = [(PointReachEnv, PointReachConfig), (ArmReachEnv, ArmReachConfig)]


def _constructor(env_class) -> dict:
    parameters = inspect.signature(env_class.__init__).parameters
    return {
        name: p.default
        for name, p in parameters.items()
        if name != "self" and name not in RENDER_ARGUMENTS and p.kind is not p.VAR_KEYWORD
    }


@pytest.mark.parametrize("env_class, config_class", FAMILIES)
def test_the_constructor_takes_the_configuration_parameters_with_their_defaults(
    env_class, config_class
):
    expected = config_class.parameters()
    assert list(_constructor(env_class)) == list(expected)
    assert _constructor(env_class) == expected


@pytest.mark.parametrize("env_class, config_class", FAMILIES)
def test_the_docstring_lists_every_parameter_with_its_default(env_class, config_class):
    arguments = env_class.__doc__.split("## Arguments", 1)[1].split("\n    ## ", 1)[0]
    listed = dict(re.findall(r"``(\w+)=([^`]+)``", arguments))
    for name, default in config_class.parameters().items():
        assert name in listed, f"{env_class.__name__}'s docstring does not list {name}"
        assert listed[name] == repr(default), (name, listed[name], default)
    assert set(listed) <= set(config_class.parameters()) | set(RENDER_ARGUMENTS)


def test_registered_kwargs_are_parameters_of_their_family():
    for env_id in envs.ENV_IDS:
        spec = gym.spec(env_id)
        config_class = PointReachConfig if "point_reach" in spec.entry_point else ArmReachConfig
        assert set(spec.kwargs) <= set(config_class.parameters()), env_id


@pytest.mark.parametrize("env_class, config_class", FAMILIES)
def test_the_config_of_the_default_env_is_the_default_config(env_class, config_class):
    if env_class is ArmReachEnv:
        pytest.importorskip("mujoco")
    env = env_class()
    assert env.config == config_class()
    assert env.config.weights == config_class.WEIGHTS
    env.close()


def test_variants_are_objects_with_the_family_defaults():
    point = PointReachConfig.from_kwargs(target_jump=True, perturbation=True, action_scale=8.0)
    arm = ArmReachConfig.from_kwargs(target_jump=True, perturbation=True)
    assert point.target_jump == arm.target_jump == TargetJump()
    assert point.perturbation == ForcePulse(force=1.0)
    assert arm.perturbation == ForcePulse(force=4.0)
    assert PointReachConfig.from_kwargs().target_jump is None
    custom = ArmReachConfig.from_kwargs(
        target_jump=True, jump_window=[0.2, 0.3], jump_probability=0.5
    )
    assert custom.target_jump == TargetJump(window=(0.2, 0.3), probability=0.5)


@pytest.mark.parametrize("config_class", [PointReachConfig, ArmReachConfig])
@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"jump_window": (0.5, 0.2)}, "jump_window"),
        ({"jump_probability": 1.5}, "jump_probability"),
        ({"perturbation_force": -1.0}, "perturbation_force"),
        ({"perturbation_window": (0.2, 1.2)}, "perturbation_window"),
    ],
)
def test_a_variant_parameter_is_checked_even_with_the_variant_off(config_class, kwargs, name):
    with pytest.raises(ValueError, match=name):
        config_class.from_kwargs(**kwargs)


@pytest.mark.parametrize("config_class", [PointReachConfig, ArmReachConfig])
def test_an_unknown_keyword_is_a_type_error(config_class):
    with pytest.raises(TypeError, match="jump_windw"):
        config_class.from_kwargs(jump_windw=(0.1, 0.2))
    with pytest.raises(TypeError, match="model_path"):  # fixed by the family
        ArmReachConfig.from_kwargs(model_path="other.xml")


def test_the_arm_jump_probability_keeps_some_targets():
    pytest.importorskip("mujoco")
    env = gym.make("MinJerk/ArmReach-TargetJump-v0", jump_probability=0.5)
    times = []
    for seed in range(16):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(2))
            done = terminated or truncated
        times.append(info["metrics"]["jump_time"])
    jumped = np.isfinite(times)
    assert 0 < jumped.sum() < len(times)
    env.close()

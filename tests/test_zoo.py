"""rl-baselines3-zoo trains every task from ``hyperparams/ppo.yml`` as it is, and the project's
recipes (``ppo.yml`` with ``recipes.yml`` merged over it) resolve to the configurations that
trained the shipped policies."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import torch
import yaml

import envs
from agents import training

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parent.parent
CONF_FILE = "hyperparams/ppo.yml"
#: Flags that keep a zoo run to a few seconds: 2 copies, one short update, no evaluation.
SHORT_RUN = (
    *("-n", "300", "--seed", "0", "--eval-freq", "-1", "--num-threads", "1"),
    *("--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"),
)


def zoo_arguments(env_id: str, log_folder: Path, with_wrapper: bool = False):
    """What the zoo passes to ``PPO(env=..., **arguments)`` for ``env_id``: its own reading
    and preprocessing of the block (schedules, normalize, policy class, policy_kwargs, ...);
    with ``with_wrapper`` also the wrapper it puts around every env copy (``env_wrapper``)."""
    from rl_zoo3.exp_manager import ExperimentManager

    manager = ExperimentManager(
        argparse.Namespace(), "ppo", env_id, str(log_folder), config=str(ROOT / CONF_FILE)
    )
    hyperparams, _ = manager.read_hyperparameters()
    arguments, wrapper, *_ = manager._preprocess_hyperparams(hyperparams)
    return (arguments, wrapper) if with_wrapper else arguments


@pytest.mark.filterwarnings("ignore:You have specified a mini-batch size")  # one env copy
def test_ppo_yml_has_one_block_per_env_id_that_the_zoo_builds(tmp_path):
    """Every block holds only keys the zoo accepts: the zoo's preprocessed arguments build
    SB3's PPO (an unknown key is a TypeError there) with the policy class the block names."""
    pytest.importorskip("rl_zoo3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    table = yaml.safe_load((ROOT / CONF_FILE).read_text())
    assert set(table) == {"default", *envs.ENV_IDS}
    for env_id in envs.ENV_IDS:
        assert not set(table[env_id]) & set(training.PROJECT_KEYS), env_id
        arguments, wrapper = zoo_arguments(env_id, tmp_path, with_wrapper=True)
        wrap = wrapper or (lambda env: env)
        venv = DummyVecEnv([lambda env_id=env_id, wrap=wrap: wrap(gym.make(env_id))])
        try:
            model = PPO(env=venv, device="cpu", **arguments)
        finally:
            venv.close()
        name = table[env_id]["policy"]
        assert model.policy_class is PPO.policy_aliases.get(name, training.resolve_policy(name))


def test_recipes_add_only_project_keys_to_the_zoo_blocks():
    """So the zoo and scripts/train.py train an env id with the same PPO settings; presets
    (not env ids) name their env id."""
    recipes = yaml.safe_load(training.RECIPES_PATH.read_text())
    for name, block in recipes.items():
        if name in envs.ENV_IDS:
            assert set(block) <= set(training.PROJECT_KEYS) - {"env_id"}, name
        else:
            assert block["env_id"] in envs.ENV_IDS, name


#: The PPO settings of the ``default`` block, which every frozen configuration below shares.
PPO_DEFAULT = {
    "n_envs": 64,
    "normalize": "{'norm_obs': False, 'norm_reward': True}",
    "n_steps": 125,
    "batch_size": 2000,
    "n_epochs": 10,
    "gamma": 1.0,
    "gae_lambda": 0.98,
    "learning_rate": "lin_1e-3",
    "clip_range": 0.2,
    "ent_coef": 0.0,
    "vf_coef": 0.5,
    "max_grad_norm": 0.5,
}
AXES_POLICY = (
    "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, "
    "state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)"
)
#: Training configurations (what scripts/train.py --env ID [--preset NAME] builds) of presets
#: of each kind: a stage 1 with kicks, a stage with the event memory on another task's variant,
#: a warm-started stage 2 with the event memory, a zoo-only recipe, an arm stage 2.
FROZEN = {
    "PointReach1D-v0-stage1": {
        **PPO_DEFAULT,
        "policy": "agents.policies.AxisSharedPolicy",
        "policy_kwargs": AXES_POLICY,
        "n_timesteps": 6e6,
        "env_id": "MinJerk/PointReach1D-v0",
        "train_env_kwargs": {
            "terminal_weight": 100.0,
            "kick_spread": 0.3,
            "kick_window": [0.0, 0.6],
        },
    },
    "PointReach1D-v0-pushes": {
        **PPO_DEFAULT,
        "policy": "agents.policies.AxisSharedPolicy",
        "env_wrapper": "envs.memory.EventFeatures",
        "policy_kwargs": AXES_POLICY[:-1] + ", memory_powers=(0,))",
        "n_timesteps": 9e6,
        "learning_rate": "lin_3e-4",
        "env_id": "MinJerk/PointReach1D-v0",
        "env_kwargs": {"perturbation": True},
        "init_from": "models/PointReach1D-v0",
        "critic_warmup": 5e5,
    },
    "MinJerk/PointReach2D-TargetJump-v0": {
        **PPO_DEFAULT,
        "policy": "agents.policies.AxisSharedPolicy",
        "env_wrapper": "envs.memory.EventFeatures",
        "policy_kwargs": AXES_POLICY[:-1] + ", memory_powers=(3,), memory_globals=1)",
        "n_timesteps": 3e6,
        "env_id": "MinJerk/PointReach2D-TargetJump-v0",
        "init_from": "models/PointReach2D-TargetJump-v0-stage1",
        "init_statistics": False,
        "critic_warmup": 5e5,
        "lr_warmup": 5e5,
        "train_env_kwargs": {"terminal_weight": 10000.0},
    },
    "PointReach1D-v0-order2": {
        **PPO_DEFAULT,
        "policy": "MlpPolicy",
        "policy_kwargs": "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)",
        "n_timesteps": 12e6,
        "env_id": "MinJerk/PointReach1D-v0",
        "env_kwargs": {"cost_order": 2},
    },
    "MinJerk/ArmReach-TargetJump-v0": {
        **PPO_DEFAULT,
        "policy": "agents.policies.ArmGainPolicy",
        "policy_kwargs": "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, "
        "state_dependent_std=True, time_features=16, time_scaling=1.0, "
        "memory=('hedge', 'jumped'))",
        "env_wrapper": "envs.arm_memory.ArmEventFeatures",
        "n_timesteps": 1e6,
        "n_envs": 16,
        "n_steps": 128,
        "batch_size": 512,
        "learning_rate": "lin_5e-5",
        "env_id": "MinJerk/ArmReach-TargetJump-v0",
        "init_from": "models/ArmReach-TargetJump-v0-stage1",
        "critic_warmup": 2e5,
        "lr_warmup": 2e5,
        "train_env_kwargs": {"terminal_weight": 1000.0},
    },
}


@pytest.mark.parametrize("preset", sorted(FROZEN))
def test_training_configuration_of_a_preset_is_frozen(preset):
    """Every preset is also checked against its shipped model's config.yml
    (tests/test_ppo.py, test_shipped_policy_was_trained_with_the_committed_recipe)."""
    config = training.load_hyperparams(preset)
    config.setdefault("env_id", preset)  # as training.train does for an env id
    assert config == FROZEN[preset]
    assert {key: type(value) for key, value in config.items()} == {
        key: type(value) for key, value in FROZEN[preset].items()
    }


@pytest.mark.slow
@pytest.mark.parametrize(
    "env_id, policy",
    [
        ("MinJerk/PointReach1D-v0", "AxisSharedPolicy"),
        ("MinJerk/ArmReach-TargetJump-v0", "ArmGainPolicy"),
    ],
)
def test_zoo_train_runs_from_the_project_yaml(tmp_path, env_id, policy):
    pytest.importorskip("rl_zoo3")
    from stable_baselines3 import PPO

    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id]
    command += ["--gym-packages", "envs", "--conf-file", CONF_FILE, "--log-folder", str(tmp_path)]
    done = subprocess.run(
        [*command, *SHORT_RUN], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    name = env_id.replace("/", "-")  # the zoo's folder and file name of a namespaced id
    model_file = tmp_path / "ppo" / f"{name}_1" / f"{name}.zip"
    assert model_file.is_file()
    model = PPO.load(model_file, device="cpu")
    assert type(model.policy).__name__ == policy and model.num_timesteps >= 300

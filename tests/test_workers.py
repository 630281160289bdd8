"""The suite's ids in worker processes started by a ``python -c`` script.

A worker started with the forkserver or spawn method imports nothing of ``__main__`` (a
``python -c`` script, a notebook), so an id looked up in the worker's own registry needs the
``module:id`` form, which imports the module first: ``"envs:MinJerk/ArmReach-v0"``.
stable-baselines3's ``make_vec_env`` with ``SubprocVecEnv`` looks the id up in each worker;
Gymnasium's ``make_vec(..., vectorization_mode="async")`` looks it up in the parent and sends
the spec, so there the plain id works too once ``envs`` is imported.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "env_id",
    ["MinJerk/ArmReach-v0", "MinJerk/PointReach1D-v0"],
)
def test_sb3_subprocess_workers_make_the_module_id_form(env_id):
    done = _run(
        f"""
        import sys
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv

        venv = make_vec_env(
            "envs:{env_id}", n_envs=2, vec_env_cls=SubprocVecEnv,
            vec_env_kwargs={{"start_method": "forkserver"}},
        )
        obs = venv.reset()
        obs, rewards, dones, infos = venv.step([venv.action_space.sample() for _ in range(2)])
        venv.close()
        assert obs.shape[0] == 2 and rewards.shape == (2,)
        print("envs in the parent:", "envs" in sys.modules)
        """
    )
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env_id", "prelude"),
    [
        ("envs:MinJerk/ArmReach-v0", ""),
        ("envs:MinJerk/PointReach1D-v0", ""),
        ("MinJerk/PointReach2D-v0", "import envs"),
    ],
)
def test_gymnasium_async_workers_make_the_id(env_id, prelude):
    done = _run(
        f"""
        import gymnasium as gym
        {prelude}

        venv = gym.make_vec(
            "{env_id}", num_envs=2, vectorization_mode="async",
            vector_kwargs={{"context": "forkserver"}},
        )
        assert type(venv).__name__ == "AsyncVectorEnv"
        obs, _ = venv.reset(seed=0)
        obs, rewards, terminated, truncated, infos = venv.step(venv.action_space.sample())
        venv.close()
        assert obs.shape[0] == 2 and rewards.shape == (2,)
        """
    )
    assert done.returncode == 0, done.stderr[-3000:]

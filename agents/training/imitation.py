"""Behaviour cloning before PPO (``imitate``): a baseline agent's commands, fitted by the actor.

A block with ``imitate: <agent>`` has that agent drive the training env for
``imitate_episodes`` episodes with Gaussian noise on its commands (:func:`imitation_data`);
the policy's mean action is then regressed on the agent's commands (:func:`imitate`) before
PPO starts. The run writes the result to ``imitation.json``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

#: Parameters of the actor (the mean action and its noise) in SB3's and this project's policies.
ACTOR_PARAMETER_PREFIXES = ("mlp_extractor.actor.", "mlp_extractor.policy_net.", "action_net.")

#: Seed of the first imitation episode (``imitate``): IMITATION_SEED + the training seed; the
#: later ones continue that env's generator. For training seeds in [0, 980000) neither the
#: periodic evaluation's episodes (``TRAINING_EVAL_SEED``) nor the held-out ones
#: (``BENCHMARK_SEED``) are among them.
IMITATION_SEED = 20_000
#: Defaults of the imitation options: episodes of the teacher, Adam iterations (full batch,
#: the rate decaying linearly to 0 from IMITATION_RATE) and the noise added to the teacher's
#: commands as they drive the env (so that the data holds states off its path).
IMITATION_DEFAULTS = {"imitate_episodes": 100, "imitate_iterations": 2000, "imitate_noise": 0.05}
IMITATION_RATE = 3e-3


def imitation_options(hyperparams: Mapping[str, Any], env_id: str) -> dict[str, Any] | None:
    """The block's ``imitate`` options, checked; None if the block does not imitate."""
    teacher = hyperparams.get("imitate")
    # None (YAML null) means unset, as for the other options
    extra = [k for k in IMITATION_DEFAULTS if hyperparams.get(k) is not None]
    if teacher is None:
        if extra:
            raise ValueError(f"{', '.join(extra)} need imitate (an agent name)")
        return None
    from agents.registry import agents_for
    from envs import checks

    names = [n for n in agents_for(env_id) if n != "ppo"]
    if teacher not in names:
        raise ValueError(f"imitate must be one of {names} for {env_id}, got {teacher!r}")
    if hyperparams.get("init_from"):
        raise ValueError("imitate and init_from both initialise the policy: set one of them")
    options: dict[str, Any] = {"imitate": teacher}
    for key, most in (("imitate_episodes", 100_000), ("imitate_iterations", 1_000_000)):
        value = hyperparams.get(key)
        value = IMITATION_DEFAULTS[key] if value is None else value
        number = _number(value)
        if not (number.is_integer() and 1 <= number <= most):  # NaN and inf fail too
            raise ValueError(f"{key} must be a whole number in [1, {most}], got {value!r}")
        options[key] = int(number)
    noise = hyperparams.get("imitate_noise")
    noise = IMITATION_DEFAULTS["imitate_noise"] if noise is None else noise
    options["imitate_noise"] = checks.probability("imitate_noise", noise)
    return options


def _number(value: Any) -> float:
    """A YAML count as a float (so that 2e3 and 2000 both pass); NaN for anything that is not a
    number (True, "3", None, [3])."""
    if isinstance(value, (bool, str)):
        return float("nan")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return float("nan")


def imitation_data(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None,
    teacher: str,
    episodes: int,
    noise: float,
    seed: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Drive the task with agent ``teacher`` (plus Gaussian ``noise`` on its commands) for
    ``episodes`` episodes; returns the observations it saw and its commands there (clipped to
    the action space), each (samples, size), float32. The observations are the env's own: a run
    that imitates does not normalise them (``norm_obs`` False)."""
    import gymnasium as gym

    from agents.registry import make

    env = gym.make(env_id, **dict(env_kwargs or {}))
    try:
        agent = make(teacher, env)
        space = env.action_space
        rng = np.random.default_rng(IMITATION_SEED + seed)
        states, commands = [], []
        obs, _ = env.reset(seed=IMITATION_SEED + seed)
        for _ in range(episodes):
            done = False
            while not done:
                command = np.clip(agent.predict(obs, deterministic=True)[0], space.low, space.high)
                states.append(obs)
                commands.append(command)
                action = np.clip(
                    command + noise * rng.normal(size=command.shape), space.low, space.high
                )
                obs, _, terminated, truncated, _ = env.step(action.astype(space.dtype))
                done = terminated or truncated
            obs, _ = env.reset()
    finally:
        env.close()
    return np.asarray(states, dtype=np.float32), np.asarray(commands, dtype=np.float32)


def imitate(policy, observations: np.ndarray, commands: np.ndarray, iterations: int) -> dict:
    """Regress the policy's mean action on ``commands`` (behaviour cloning, mean squared
    error, full-batch Adam at IMITATION_RATE decaying linearly to 0). Only the actor's
    parameters (ACTOR_PARAMETER_PREFIXES) move: the critic and ``log_std`` keep their
    initialisation (with state-dependent noise the std moves a little with the hidden layers it
    shares with the mean). ``observations`` are the env's own (a run that imitates does not
    normalise them). Returns the loss before and after and the commands' variance (per
    component, averaged). ValueError for a policy this cannot fit (no actor parameters under
    those names, SB3's gSDE or squashed actions); FloatingPointError if the fit diverges."""
    import torch as th

    if getattr(policy, "use_sde", False) or getattr(policy, "squash_output", False):
        raise ValueError("imitate needs a Gaussian policy without use_sde or squashed actions")
    params = [
        p for name, p in policy.named_parameters() if name.startswith(ACTOR_PARAMETER_PREFIXES)
    ]
    if not params:
        raise ValueError(
            f"imitate: {type(policy).__name__} has no actor parameters named "
            f"{', '.join(ACTOR_PARAMETER_PREFIXES)}*"
        )
    obs = th.as_tensor(observations, dtype=th.float32)
    target = th.as_tensor(commands, dtype=th.float32)
    optimizer = th.optim.Adam(params, lr=IMITATION_RATE)

    def squared_error() -> th.Tensor:
        return ((policy.get_distribution(obs).distribution.mean - target) ** 2).mean()

    with th.no_grad():
        initial = float(squared_error())
    for i in range(iterations):
        for group in optimizer.param_groups:
            group["lr"] = IMITATION_RATE * (1.0 - i / iterations)
        loss = squared_error()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    with th.no_grad():
        final = float(squared_error())
    if not math.isfinite(final):
        raise FloatingPointError(
            f"imitate: the fit diverged (loss {final} after {iterations} steps)"
        )
    return {
        "samples": int(obs.shape[0]),
        "initial_loss": initial,
        "loss": final,
        "command_variance": float(target.var(dim=0).mean()),
    }

"""The arm's gain actor: a feedback law with posture- and time-varying gains, SB3-compatible."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import envs  # noqa: F401
from envs import arm_reach as ar

pytest.importorskip("stable_baselines3")
pytest.importorskip("mujoco")
from stable_baselines3 import PPO  # noqa: E402

from agents.arm_policy import ArmGainPolicy  # noqa: E402

ARM = "MinJerk/ArmReach-TargetJump-v0"
STATE = [*range(ar.OBS_ACTIVATION.start, ar.OBS_HAND_ACCELERATION.stop)]  # acts, hand errors


def make_model(env_id: str = ARM, **policy_kwargs) -> PPO:
    return PPO(
        ArmGainPolicy,
        gym.make(env_id),
        n_steps=64,
        batch_size=32,
        seed=0,
        device="cpu",
        policy_kwargs=policy_kwargs,
    )


def observations(count: int, seed: int = 0) -> np.ndarray:
    """Observations of the arm task at rest on reset, moved about at random."""
    env = gym.make(ARM)
    rng = np.random.default_rng(seed)
    rows = []
    obs, _ = env.reset(seed=seed)
    for _ in range(count):
        obs, _, term, trunc, _ = env.step(rng.uniform(-0.3, 0.3, 2))
        rows.append(obs)
        if term or trunc:
            obs, _ = env.reset()
    return np.array(rows, dtype=np.float32)


def randomise(model: PPO) -> None:
    with th.no_grad():
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)


def test_mean_command_is_affine_in_the_state_with_gains_of_the_context():
    model = make_model(time_features=4, time_scaling=1.0)
    assert not model.policy.mlp_extractor.actor[-1].weight[:16].any()  # starts as `zero`
    randomise(model)
    ext = model.policy.mlp_extractor
    obs = th.as_tensor(observations(6))
    other = obs.clone()
    noise = np.random.default_rng(3).normal(size=(6, len(STATE)))
    other[:, STATE] = th.as_tensor(noise, dtype=th.float32)
    with th.no_grad():
        mean = lambda o: ext.forward_actor(o)[:, :2]  # noqa: E731
        mix = 0.3 * obs + 0.7 * other  # same context: only the state entries differ
        np.testing.assert_allclose(mean(mix), 0.3 * mean(obs) + 0.7 * mean(other), atol=1e-5)
        moved = obs.clone()
        moved[:, ar.OBS_JOINT_ANGLE] += 0.2  # another posture: other gains
        assert not th.allclose(mean(moved), mean(obs), rtol=1e-3)


def test_hand_gains_scale_with_the_amplitude_and_the_time_to_go(tmp_path):
    plain = make_model(time_features=2)
    scaled = make_model(time_features=2, time_scaling=0.5)
    randomise(scaled)
    plain.policy.load_state_dict(scaled.policy.state_dict())  # same MLP: the factor differs
    obs = th.as_tensor(observations(5))
    with th.no_grad():
        g_plain, rest_plain = plain.policy.mlp_extractor.gains(obs)
        g_scaled, rest_scaled = scaled.policy.mlp_extractor.gains(obs)
    tau = obs[:, ar.OBS_TIME_TO_GO, None].numpy()
    powers = np.array([0, 0, 3, 3, 2, 2, 1, 1], dtype=float)
    factor = (tau + 0.5) ** -powers  # (batch, 8)
    np.testing.assert_allclose(g_scaled.numpy(), g_plain.numpy() * factor[:, None, :], rtol=1e-5)
    np.testing.assert_allclose(rest_scaled, rest_plain)
    # the hand gains carry the amplitude, the activation gains do not
    bigger = obs.clone()
    bigger[:, ar.OBS_AMPLITUDE] *= 2.0
    with th.no_grad():
        model = plain.policy.mlp_extractor
        ratio = model.gains(bigger)[0] / model.gains(obs)[0]

        def raw(o):  # the MLP's gain outputs, before the amplitude and time factors
            context = [0, 1, 2, 3, ar.OBS_TIME_TO_GO, ar.OBS_STEP_FRACTION, ar.OBS_AMPLITUDE]
            inputs = th.cat([o[:, context], model.features(o)], 1)
            return model.actor(inputs)[:, :16].reshape(-1, 2, 8)

        expected = 2.0 * raw(bigger) / raw(obs)
    np.testing.assert_allclose(ratio[:, :, 2:], expected[:, :, 2:], rtol=1e-4)
    np.testing.assert_allclose(ratio[:, :, :2], expected[:, :, :2] / 2.0, rtol=1e-4)
    scaled.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, ArmGainPolicy) and loaded.policy.time_scaling == 0.5
    np.testing.assert_allclose(
        loaded.predict(obs.numpy(), deterministic=True)[0],
        scaled.predict(obs.numpy(), deterministic=True)[0],
        rtol=1e-6,
    )
    assert "mlp_extractor.negative_powers" not in scaled.policy.state_dict()  # derived, not saved


def test_state_dependent_noise_and_bad_settings():
    model = make_model(state_dependent_std=True, time_features=2, time_scaling=1.0)
    randomise(model)
    obs = th.as_tensor(observations(5))
    std = model.policy.get_distribution(obs).distribution.stddev.detach().numpy()
    assert std.shape == (5, 2) and np.ptp(std) > 1e-3
    with pytest.raises(ValueError, match="observation size 8 is not the arm's"):
        make_model("MinJerk/PointReach2D-v0")
    with pytest.raises(ValueError, match="time_scaling must be None or a number in"):
        make_model(time_scaling=-1.0)


@pytest.mark.slow
def test_gain_actor_can_represent_the_feedback_law():
    """Cloning the `feedback` agent's commands on target jumps into the gain actor (the
    training's own ``imitate`` path) gives a policy that reaches the jumped targets: the form
    holds the re-planning law."""
    from agents import training

    x, y = training.imitation_data(ARM, {}, "feedback", episodes=30, noise=0.05, seed=0)
    model = make_model(time_features=16, time_scaling=1.0)
    critic = {k: v.clone() for k, v in model.policy.state_dict().items() if "critic" in k}
    result = training.imitate(model.policy, x, y, iterations=2000)
    assert result["samples"] == len(x) and result["loss"] < 0.05 * result["command_variance"]
    assert result["loss"] < 0.05 * result["initial_loss"]
    state = model.policy.state_dict()
    assert critic and all(th.equal(state[k], v) for k, v in critic.items())  # actor only
    env = gym.make(ARM)
    errors = []
    for episode in range(10):
        obs, _ = env.reset(seed=1000 + episode)
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(model.predict(obs, deterministic=True)[0])
            done = term or trunc
        errors.append(info["metrics"]["endpoint_error"])
    assert np.median(errors) < ar.POSITION_TOLERANCE


def test_the_policy_path_the_shipped_arm_folders_name_resolves_to_the_arm_module():
    """Configurations and the shipped arm folders (their pickles too) name
    ``agents.policies.ArmGainPolicy``: that path is the class of ``agents.arm_policy``, and an
    unknown name of ``agents.policies`` still raises AttributeError."""
    import pickle

    import agents.policies as policies
    from agents.zoo_format import resolve_policy

    assert resolve_policy("agents.policies.ArmGainPolicy") is ArmGainPolicy
    assert pickle.loads(b"cagents.policies\nArmGainPolicy\n.") is ArmGainPolicy  # old zips
    assert policies.ArmGainPolicy.__module__ == "agents.arm_policy"
    with pytest.raises(AttributeError, match="Nope"):
        policies.Nope  # noqa: B018

"""The axis-shared PPO policy: one law per axis, SB3-compatible, saved and loaded."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import envs  # noqa: F401
from agents.point_baselines import optimal_action_gains
from agents.policies import AxisSharedPolicy, axis_layout
from agents.training import resolve_policy

pytest.importorskip("stable_baselines3")
from stable_baselines3 import PPO  # noqa: E402


def make_model(env_id: str, **policy_kwargs) -> PPO:
    env = gym.make(env_id)
    return PPO(
        AxisSharedPolicy,
        env,
        n_steps=64,
        batch_size=32,
        seed=0,
        device="cpu",
        policy_kwargs=policy_kwargs,
    )


def permute_axes(obs: np.ndarray, dim: int, order: int, perm: list[int]) -> np.ndarray:
    blocks = obs[..., : order * dim].reshape(*obs.shape[:-1], order, dim)[..., perm]
    return np.concatenate([blocks.reshape(*obs.shape[:-1], order * dim), obs[..., -2:]], -1)


@pytest.mark.parametrize("actor", ["mlp", "gain"])
@pytest.mark.parametrize(
    "env_id, dim", [("MinJerk/PointReach2D-v0", 2), ("MinJerk/PointReach3D-v0", 3)]
)
def test_permuting_the_axes_permutes_the_action(env_id, dim, actor):
    model = make_model(env_id, actor=actor)
    with th.no_grad():  # away from the near-zero initial output
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)
    space = model.observation_space
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, size=(16, space.shape[0])).astype(np.float32)
    perm = list(rng.permutation(dim))
    if perm == list(range(dim)):
        perm = perm[::-1]
    order = axis_layout(space.shape[0], dim)
    action, _ = model.predict(obs, deterministic=True)
    permuted, _ = model.predict(permute_axes(obs, dim, order, perm), deterministic=True)
    np.testing.assert_allclose(permuted, action[:, perm], rtol=1e-5, atol=1e-7)


def test_each_axis_sees_only_its_own_state_and_the_clock():
    model = make_model("MinJerk/PointReach2D-v0")
    obs = np.zeros((1, 8), np.float32)
    obs[0, -2:] = 0.7, 0.02
    changed = obs.copy()
    changed[0, [1, 3, 5]] = 0.4, -0.3, 0.2  # y position, velocity, acceleration
    a, _ = model.predict(obs, deterministic=True)
    b, _ = model.predict(changed, deterministic=True)
    assert a[0, 0] == pytest.approx(b[0, 0], abs=1e-7) and abs(a[0, 1] - b[0, 1]) > 1e-6


def test_critic_is_not_constrained_to_be_separable():
    model = make_model("MinJerk/PointReach2D-v0")
    assert model.policy.mlp_extractor.critic_full[0].in_features == 8
    value = model.policy.predict_values(th.zeros(3, 8))
    assert value.shape == (3, 1)


def test_last_layers_start_small_and_the_optimizer_holds_every_parameter():
    model = make_model("MinJerk/PointReach2D-v0", net_arch=[32])
    extractor = model.policy.mlp_extractor
    assert extractor.actor[0].out_features == 32
    assert float(extractor.actor[-1].weight.detach().abs().max()) < 0.05
    in_optimizer = {id(p) for g in model.policy.optimizer.param_groups for p in g["params"]}
    assert {id(p) for p in model.policy.parameters()} <= in_optimizer


def test_trains_saves_and_loads(tmp_path):
    model = make_model("MinJerk/PointReach2D-v0")
    obs = np.random.default_rng(1).uniform(-1, 1, (4, 8)).astype(np.float32)
    before, _ = model.predict(obs, deterministic=True)
    model.learn(128)
    after, _ = model.predict(obs, deterministic=True)
    assert not np.allclose(before, after)
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, AxisSharedPolicy)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], after, rtol=1e-6)


@pytest.mark.parametrize("actor", ["mlp", "gain"])
def test_net_arch_dict_sizes_the_actor_and_the_critic_apart(tmp_path, actor):
    def hidden(net):
        return [m.out_features for m in net if isinstance(m, th.nn.Linear)][:-1]

    model = make_model(
        "MinJerk/PointReach2D-v0", actor=actor, net_arch=dict(pi=[16, 8], vf=[48, 48, 48])
    )
    extractor = model.policy.mlp_extractor
    assert hidden(extractor.actor) == [16, 8]
    assert hidden(extractor.critic_axis) == hidden(extractor.critic_full) == [48, 48, 48]
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu").policy.mlp_extractor
    assert hidden(loaded.critic_full) == [48, 48, 48] and hidden(loaded.actor) == [16, 8]
    # one key names both; a list is both
    only_vf = make_model("MinJerk/PointReach2D-v0", net_arch=dict(vf=[24])).policy.mlp_extractor
    assert hidden(only_vf.actor) == hidden(only_vf.critic_axis) == [24]
    plain = make_model("MinJerk/PointReach2D-v0", net_arch=[32]).policy.mlp_extractor
    assert hidden(plain.actor) == hidden(plain.critic_full) == [32]


def test_observation_that_does_not_fit_the_layout_is_refused():
    with pytest.raises(ValueError, match="order \\* dim \\+ 2"):
        axis_layout(7, 2)
    with pytest.raises(ValueError, match="observation size"):
        make_model("MinJerk/ArmReach-v0")


def test_resolve_policy_names_and_paths():
    assert resolve_policy("MlpPolicy") == "MlpPolicy"
    assert resolve_policy("agents.policies.AxisSharedPolicy") is AxisSharedPolicy
    with pytest.raises(ValueError, match="agents.policies.Nope"):
        resolve_policy("agents.policies.Nope")


def test_state_dependent_std_varies_with_the_state_and_survives_save(tmp_path):
    model = make_model("MinJerk/PointReach2D-v0", state_dependent_std=True, log_std_init=-2.0)
    with th.no_grad():
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 1.0)
    obs = th.as_tensor(np.random.default_rng(2).uniform(-1, 1, (5, 8)).astype(np.float32))
    std = model.policy.get_distribution(obs).distribution.stddev.detach().numpy()
    assert std.shape == (5, 2) and np.ptp(std) > 1e-3
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert loaded.policy.state_dependent_std
    again = loaded.policy.get_distribution(obs).distribution.stddev.detach().numpy()
    np.testing.assert_allclose(again, std, rtol=1e-6)


def test_state_std_mlp_policy_starts_as_sb3_and_learns_a_varying_noise(tmp_path):
    from agents.policies import StateStdMlpPolicy

    env = gym.make("MinJerk/ArmReach-v0")
    model = PPO(
        StateStdMlpPolicy,
        env,
        n_steps=64,
        batch_size=32,
        seed=0,
        device="cpu",
        policy_kwargs=dict(log_std_init=-3.0),
    )
    obs, _ = env.reset(seed=0)
    batch = th.as_tensor(np.stack([obs, obs * 0.5]))
    std = model.policy.get_distribution(batch).distribution.stddev.detach().numpy()
    np.testing.assert_allclose(std, np.exp(-3.0), rtol=0.05)  # offsets start near 0
    with th.no_grad():
        model.policy.action_net.weight.normal_(0.0, 1.0)
    std = model.policy.get_distribution(batch).distribution.stddev.detach().numpy()
    assert std.shape == (2, 2) and np.ptp(std) > 1e-4
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, StateStdMlpPolicy)
    np.testing.assert_allclose(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_log_std_floor_holds_and_bad_floor_is_refused():
    model = make_model("MinJerk/PointReach2D-v0", log_std_init=-8.0, log_std_min=-4.0)
    std = model.policy.get_distribution(th.zeros(2, 8)).distribution.stddev.detach().numpy()
    np.testing.assert_allclose(std, np.exp(-4.0), rtol=1e-6)
    with pytest.raises(ValueError, match="log_std_min must be in \\[-20, 2\\)"):
        make_model("MinJerk/PointReach2D-v0", log_std_min=3.0)


@pytest.mark.parametrize("actor", ["mlp", "gain"])
def test_scale_actions_scales_the_mean_and_the_noise(actor):
    model = make_model(
        "MinJerk/PointReach2D-v0", state_dependent_std=True, log_std_init=-2.0, actor=actor
    )
    with th.no_grad():
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)
    obs = th.as_tensor(np.random.default_rng(3).uniform(-1, 1, (4, 8)).astype(np.float32))
    before = model.policy.get_distribution(obs).distribution
    mean, std = before.mean.detach().numpy(), before.stddev.detach().numpy()
    model.policy.scale_actions(0.25)
    after = model.policy.get_distribution(obs).distribution
    np.testing.assert_allclose(after.mean.detach().numpy(), 0.25 * mean, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(after.stddev.detach().numpy(), 0.25 * std, rtol=1e-5)
    with pytest.raises(ValueError, match="factor must be > 0"):
        model.policy.scale_actions(0.0)


@pytest.mark.parametrize("state_dependent_std", [False, True])
def test_gain_actor_is_a_linear_feedback_law_with_time_varying_gains(state_dependent_std):
    model = make_model(
        "MinJerk/PointReach2D-v0", actor="gain", state_dependent_std=state_dependent_std
    )
    with th.no_grad():
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)
        model.policy.mlp_extractor.actor[-1].bias.normal_(0.0, 0.5)
    rng = np.random.default_rng(4)
    obs = rng.uniform(-1, 1, (6, 8)).astype(np.float32)
    obs[:, -2], obs[:, -1] = rng.uniform(0.02, 1, 6), 0.02

    def mean(o):
        return model.policy.get_distribution(th.as_tensor(o)).distribution.mean.detach().numpy()

    scaled, flipped, still = obs.copy(), obs.copy(), obs.copy()
    scaled[:, :-2] *= 3.0
    flipped[:, :-2] *= -1.0
    still[:, :-2] = 0.0
    np.testing.assert_allclose(mean(scaled), 3.0 * mean(obs), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(mean(flipped), -mean(obs), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(mean(still), 0.0, atol=1e-7)  # no error, no command
    later = obs.copy()
    later[:, -2] *= 0.5  # same state, other time to go: other gains
    assert not np.allclose(mean(later), mean(obs), rtol=1e-3)


def test_gain_actor_can_represent_the_optimal_law():
    """Regressing the gain MLP on the LQ gains gives the ``optimal`` agent's movement."""
    from agents import make
    from agents.point_baselines import lq_solution

    model = make_model("MinJerk/PointReach1D-v0", actor="gain")
    steps = 50
    gains, _ = lq_solution(3, steps, 1.0, 1000.0)
    target = th.as_tensor(-gains / 120.0, dtype=th.float32)  # action unit 2 * 60 A / D^3
    k = np.arange(steps)
    clock = np.stack([1.0 - k / steps, np.full(steps, 1.0 / steps)], 1)
    clock = th.as_tensor(clock, dtype=th.float32)
    actor = model.policy.mlp_extractor.actor
    optimizer = th.optim.Adam(actor.parameters(), lr=3e-3)
    # a linear decay to 0 converges the regression (mean squared error ~2e-5); at a constant
    # rate the last iterate, and so the movement, depends on the thread count (1.07 J* on 1)
    iterations = 8000
    decay = th.optim.lr_scheduler.LambdaLR(optimizer, lambda i: 1.0 - i / iterations)
    th.manual_seed(0)
    for _ in range(iterations):
        optimizer.zero_grad()
        loss = ((actor(clock) - target) ** 2).mean()
        loss.backward()
        optimizer.step()
        decay.step()

    def movement(agent):
        env = gym.make("MinJerk/PointReach1D-v0")
        obs, _ = env.reset(seed=5)
        done = False
        while not done:
            obs, _, done, _, info = env.step(agent.predict(obs, deterministic=True)[0])
        return info["metrics"]

    ours, theirs = movement(model), movement(make("optimal", gym.make("MinJerk/PointReach1D-v0")))
    assert ours["jerk_ratio"] == pytest.approx(theirs["jerk_ratio"], rel=0.01)
    assert ours["endpoint_error"] < 0.01 * ours["amplitude"]
    # and gain_schedule reads the regressed gains back in the optimum's layout
    config = gym.make("MinJerk/PointReach1D-v0").unwrapped.config
    learned, optimal = model.policy.gain_schedule(steps), optimal_action_gains(config, steps)
    assert learned.shape == optimal.shape == (steps, 3)
    scale = np.abs(optimal).max(axis=0)
    assert np.abs(learned - optimal).max(axis=0) == pytest.approx(0.0, abs=0.05 * scale.max())


@pytest.mark.parametrize("time_scaling", [None, 0.3])
@pytest.mark.parametrize("env_id", ["MinJerk/PointReach1D-v0", "MinJerk/PointReach2D-v0"])
def test_gain_schedule_gives_the_mean_action(env_id, time_scaling):
    model = make_model(env_id, actor="gain", time_features=4, time_scaling=time_scaling)
    with th.no_grad():
        model.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)
    env = gym.make(env_id)
    dim, steps = env.unwrapped.config.dim, 50
    gains = model.policy.gain_schedule(steps)
    rng = np.random.default_rng(2)
    for k in (0, 17, 49):
        obs = np.zeros(3 * dim + 2, dtype=np.float32)
        obs[:-2] = rng.uniform(-0.3, 0.3, 3 * dim)
        obs[-2], obs[-1] = 1.0 - k / steps, 1.0 / steps
        mean = model.policy.get_distribution(th.as_tensor(obs[None])).distribution.mean
        expected = gains[k] @ obs[: 3 * dim].reshape(3, dim)
        np.testing.assert_allclose(mean.detach().numpy()[0], expected, rtol=1e-4, atol=1e-6)


def test_optimal_action_gains_are_the_optimal_agents_law():
    from agents import make

    # action_scale 8; without the jump, whose optimum hedges (tests/test_point_agents.py)
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0", target_jump=False)
    config, steps = env.unwrapped.config, 50
    agent = make("optimal", env)
    gains = optimal_action_gains(config, steps)
    rng = np.random.default_rng(3)
    for k in (0, 25, 49):
        obs = np.zeros(8)
        obs[:6] = rng.uniform(-0.01, 0.01, 6)  # small: no clipping
        obs[-2], obs[-1] = 1.0 - k / steps, 1.0 / steps
        action, _ = agent.predict(obs, deterministic=True)
        np.testing.assert_allclose(action, gains[k] @ obs[:6].reshape(3, 2), rtol=1e-9)


def test_gain_schedule_needs_the_gain_actor_and_whole_steps():
    with pytest.raises(ValueError, match="actor='gain'"):
        make_model("MinJerk/PointReach1D-v0").policy.gain_schedule(50)
    policy = make_model("MinJerk/PointReach1D-v0", actor="gain").policy
    config = gym.make("MinJerk/PointReach1D-v0").unwrapped.config
    for bad in (0, -3, 2.5, True, float("nan")):
        with pytest.raises(ValueError, match="steps must be an integer >= 1"):
            policy.gain_schedule(bad)
        with pytest.raises(ValueError, match="steps must be an integer >= 1"):
            optimal_action_gains(config, bad)


def test_unknown_actor_is_refused():
    with pytest.raises(ValueError, match="actor must be one of"):
        make_model("MinJerk/PointReach2D-v0", actor="lstm")


def test_time_features_encode_the_clock_and_survive_save(tmp_path):
    model = make_model("MinJerk/PointReach2D-v0", actor="gain", time_features=3)
    extractor = model.policy.mlp_extractor
    obs = th.zeros(2, 8)
    obs[:, -2] = th.tensor([1.0, 0.25])
    obs[:, -1] = 0.02
    clock = extractor.clock(obs).numpy()
    tau = np.array([[1.0], [0.25]])
    f = np.arange(1, 4)
    expected = np.hstack(
        [tau, np.full((2, 1), 0.02), np.sin(np.pi * f * tau), np.cos(np.pi * f * tau)]
    )
    np.testing.assert_allclose(clock, expected, atol=1e-6)
    assert extractor.actor[0].in_features == 8 and extractor.critic_full[0].in_features == 14
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert loaded.policy.time_features == 3
    x = th.as_tensor(np.random.default_rng(6).uniform(-1, 1, (3, 8)).astype(np.float32))
    np.testing.assert_allclose(
        loaded.policy.predict_values(x).detach().numpy(),
        model.policy.predict_values(x).detach().numpy(),
        rtol=1e-6,
    )
    assert "mlp_extractor.frequencies" not in model.policy.state_dict()  # derived, not saved
    old_style = {**model.policy.state_dict(), "mlp_extractor.frequencies": extractor.frequencies}
    model.policy.load_state_dict(old_style)  # saved while it was a persistent buffer
    for bad in (-1, 65, 2.5, float("nan"), True, "3"):
        with pytest.raises(ValueError, match="time_features must be an integer in \\[0, 64\\]"):
            make_model("MinJerk/PointReach2D-v0", time_features=bad)


def test_time_scaling_divides_the_gains_by_powers_of_the_time_to_go(tmp_path):
    plain = make_model("MinJerk/PointReach2D-v0", actor="gain", time_features=2)
    scaled = make_model("MinJerk/PointReach2D-v0", actor="gain", time_features=2, time_scaling=0.3)
    # the scaled actor starts from zero gains: its first policy is the `zero` agent
    assert not scaled.policy.mlp_extractor.actor[-1].weight[:3].any()
    assert plain.policy.mlp_extractor.actor[-1].weight[:3].abs().min() > 0
    scaled.policy.load_state_dict(plain.policy.state_dict())  # same MLP: the factor differs
    with th.no_grad():
        scaled.policy.mlp_extractor.actor[-1].weight.normal_(0.0, 0.5)
    plain.policy.load_state_dict(scaled.policy.state_dict())
    steps = 50
    tau = 1.0 - np.arange(steps) / steps
    factor = (tau[:, None] + 0.3) ** -np.array([3.0, 2.0, 1.0])
    np.testing.assert_allclose(
        scaled.policy.gain_schedule(steps), plain.policy.gain_schedule(steps) * factor, rtol=1e-5
    )
    scaled.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert loaded.policy.time_scaling == 0.3
    np.testing.assert_allclose(
        loaded.policy.gain_schedule(steps), scaled.policy.gain_schedule(steps), rtol=1e-6
    )
    assert "mlp_extractor.powers" not in scaled.policy.state_dict()  # derived, not saved
    message = "time_scaling must be None or a number in \\[0, 10\\]"
    for bad in (-0.1, 11.0, float("nan"), True, "0.3", [0.3]):
        with pytest.raises(ValueError, match=message):
            make_model("MinJerk/PointReach2D-v0", actor="gain", time_scaling=bad)
    with pytest.raises(ValueError, match="time_scaling needs actor='gain'"):
        make_model("MinJerk/PointReach2D-v0", actor="mlp", time_scaling=0.3)


def test_report_reads_the_gains_of_the_shipped_gain_policies():
    from pathlib import Path

    from agents.point_baselines import lq_solution
    from agents.report import gain_schedules

    schedules = gain_schedules(Path(__file__).resolve().parents[1] / "models")
    assert {"PointReach2D-v0", "PointReach2D-TargetJump-v0", "PointReach1D-v0-order4"} <= set(
        schedules
    )
    assert not any(name.endswith("-stage1") for name in schedules)
    for name, item in schedules.items():
        order = 4 if name.endswith("-order4") else 3
        optimal, _ = lq_solution(order, 50, 1.0, 1000.0)
        assert item["learned"].shape == (50, order) and np.isfinite(item["learned"]).all()
        np.testing.assert_allclose(item["optimal"], optimal, rtol=1e-12)  # K, units of A and D
        assert item["t"][0] == 0.0 and item["t"][-1] == pytest.approx(0.98)


def test_gain_figure_keeps_to_the_policies_of_its_optimum(tmp_path):
    from agents.report import comparable_schedules, figure_gains

    t = np.arange(50) / 50
    ones = {"t": t, "learned": np.ones((50, 4)), "optimal": np.full((50, 4), 2.0)}
    other = {"t": t, "learned": np.ones((50, 3)), "optimal": np.zeros((50, 3))}
    same = dict(ones, learned=np.zeros((50, 4)))
    schedules = {"snap": ones, "jerk": other, "snap2": same}
    assert list(comparable_schedules(schedules)) == ["snap", "snap2"]
    assert list(comparable_schedules({"jerk": other, "snap": ones})) == ["jerk"]
    assert figure_gains(schedules, tmp_path / "gains.png").stat().st_size > 1000  # 4 panels
    assert figure_gains({}, tmp_path / "none.png") is None

"""Every task with the field's clients as they are: SB3, RecordVideo, CleanRL-style vector envs,
Gymnasium's vector modes, pickling and copying, JSON, and the episode horizon in the spec.

Sanity notes (not tests; a 2-core machine shared with other jobs): a point-mass frame
(256 x 256) costs about 40 us to render when the path has not grown and about 100 us at each
step of an episode (the new path segment drawn); computing an episode's metrics costs about
1.3-1.9 ms, more than the 50 steps of a point-mass episode (about 1 ms through ``gym.make``),
which is why ``info["metrics"]`` stays a lazy dict.
"""

from __future__ import annotations

import copy
import json
import math
import pickle
import subprocess
import sys

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import envs
from envs.reaching import LazyDict
from envs.registration import ARM_ENV_IDS, max_episode_steps

POINT_IDS = envs.POINT_ENV_IDS
ALL_IDS = envs.ENV_IDS


def _rollout(env, actions, seed=None):
    """(obs, reward, terminated, truncated) of each step, the reset observations between."""
    out = []
    if seed is not None:
        out.append(env.reset(seed=seed)[0])
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        out.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            out.append(env.reset()[0])
    return out


def _assert_same_rollout(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, tuple):
            np.testing.assert_array_equal(x[0], y[0])
            assert x[1:] == y[1:]
        else:
            np.testing.assert_array_equal(x, y)


def _episode(env, seed, action=None, options=None):
    """Step one episode with a constant (or seeded random) action: (steps, last info)."""
    env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    steps, done = 0, False
    while not done:
        a = rng.uniform(-1, 1, env.action_space.shape) if action is None else action
        _, _, terminated, truncated, info = env.step(a)
        steps += 1
        done = terminated or truncated
    return steps, info, terminated, truncated


# --------------------------------------------------------------------------------------------
# Stable-baselines3
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_make_vec_env_from_the_id(env_id):
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(env_id, n_envs=2, seed=0)  # asks for render_mode="rgb_array"
    assert venv.render_mode == "rgb_array"
    obs = venv.reset()
    assert obs.shape == (2,) + venv.observation_space.shape
    dones = np.zeros(2, dtype=bool)
    for _ in range(50):
        obs, _, dones, infos = venv.step(np.array([venv.action_space.sample() for _ in range(2)]))
    assert dones.all()  # every episode lasts 50 steps
    assert all(isinstance(info["metrics"], dict) for info in infos)
    assert all(0 <= info["metrics"]["success"] <= 1 for info in infos)
    assert all(info["episode"]["l"] == 50 for info in infos)  # SB3's Monitor
    if env_id in POINT_IDS:  # SB3's VecVideoRecorder reads these
        assert [image.shape for image in venv.get_images()] == [(256, 256, 3)] * 2
    venv.close()


# PPO from the id on one point-mass task and one arm task by default, on all when slow.
_PPO_DEFAULT = ("MinJerk/PointReach2D-v0", "MinJerk/ArmReach-v0")


@pytest.mark.parametrize(
    "env_id",
    [
        env_id if env_id in _PPO_DEFAULT else pytest.param(env_id, marks=pytest.mark.slow)
        for env_id in ALL_IDS
    ],
)
def test_sb3_ppo_learns_from_the_id(env_id):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", env_id, n_steps=64, batch_size=64, device="cpu", seed=0)
    assert model.get_env().render_mode == "rgb_array"
    model.learn(128)
    assert model.num_timesteps == 128


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


def _hand_centre(frame):
    """Centroid (x, y) of the hand's red pixels."""
    red = (frame[..., 0] == 215) & (frame[..., 1] == 50) & (frame[..., 2] == 40)
    ys, xs = np.nonzero(red)
    assert xs.size > 0, "no hand in the frame"
    return np.array([xs.mean(), ys.mean()])


def _blue(frame):
    return int(((frame[..., 0] == 40) & (frame[..., 1] == 90) & (frame[..., 2] == 210)).sum())


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_point_mass_renders_a_frame_that_follows_the_hand(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    assert env.metadata["render_fps"] == 100  # 1 / control step
    assert set(env.metadata["render_modes"]) == {"human", "rgb_array"}
    dim = env.action_space.shape[0]
    # A target right of and above the start in every view (3-D: y and z of the projection).
    target = np.full(dim, 0.1)
    if dim == 3:
        target[0] = 0.0
    env.reset(seed=0, options={"start": np.zeros(dim), "target": target})
    first = env.render()
    assert first.shape == (256, 256, 3) and first.dtype == np.uint8
    assert _blue(first) == 0  # no path yet
    # A constant jerk towards the target: the hand covers about 0.6 A in 20 steps.
    towards = (np.sign(target) * 0.6 / env.unwrapped.config.action_scale).astype(np.float32)
    centres = [_hand_centre(first)]
    for _ in range(20):
        env.step(towards)
        frame = env.render()
        centres.append(_hand_centre(frame))
    assert not np.array_equal(first, frame)
    assert _blue(frame) > 20  # the path so far
    centres = np.array(centres)
    assert (np.diff(centres[:, 0]) >= 0).all() and centres[-1, 0] - centres[0, 0] > 20
    if dim >= 2:
        assert centres[-1, 1] - centres[0, 1] < -10  # up the frame (y up)
    env.close()


def test_point_mass_frame_sizes_and_before_reset():
    env = envs.point_reach.PointReachEnv(render_mode="rgb_array", width=64, height=48)
    blank = env.render()  # before the first reset: an empty view
    assert blank.shape == (48, 64, 3) and (blank == 255).all()
    env.reset(seed=1)
    assert env.render().shape == (48, 64, 3)


def test_target_jump_frame_keeps_the_pre_jump_target_as_a_ring():
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0", render_mode="rgb_array")
    env.reset(seed=4)

    def pale(frame):
        return int(((frame[..., 0] == 160) & (frame[..., 1] == 215)).sum())

    jumped = False
    while not jumped:
        assert pale(env.render()) == 0
        _, _, _, _, info = env.step(np.zeros(2))
        jumped = info["target_jumped"]
    assert pale(env.render()) > 10


def test_perturbation_frame_shows_the_push_while_it_lasts():
    env = gym.make("MinJerk/PointReach2D-Perturbed-v0", render_mode="rgb_array")
    env.reset(seed=5)
    pushed = []
    done = False
    while not done:
        _, _, done, _, info = env.step(np.zeros(2))
        frame = env.render()
        pushed.append(int(((frame[..., 0] == 120) & (frame[..., 1] == 20)).sum()) > 0)
    onset = round(info["metrics"]["perturbation_time"] / 0.01)
    pulse = len(env.unwrapped._pulse)  # 7 steps: ramp, hold, ramp
    shown = [k for k, p in enumerate(pushed, start=1) if p]
    assert shown == list(range(onset + 1, onset + 1 + pulse))


def test_render_mode_none_renders_nothing():
    env = gym.make("MinJerk/PointReach2D-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    assert env.unwrapped._canvas is None


def test_point_mass_human_mode_needs_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is Linux's")
    env = gym.make("MinJerk/PointReach2D-v0", render_mode="human")
    with pytest.raises(RuntimeError, match="needs a display"):
        env.reset(seed=0)


def test_point_mass_human_mode_needs_an_interactive_backend(monkeypatch):
    import matplotlib

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    env = gym.make("MinJerk/PointReach2D-v0", render_mode="human")
    with pytest.raises(RuntimeError, match="interactive matplotlib backend"):
        env.reset(seed=0)


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_record_video_writes_a_video(env_id, tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy: pip install '.[video]'")
    from gymnasium.wrappers import RecordVideo

    env = gym.make(env_id, render_mode="rgb_array")
    folder = tmp_path / "videos"
    env = RecordVideo(env, str(folder), episode_trigger=lambda e: True, disable_logger=True)
    steps, _, _, _ = _episode(env, seed=0)
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert steps == 50 and len(videos) == 1 and videos[0].stat().st_size > 1000


def test_cleanrl_style_capture_video(tmp_path):
    """CleanRL's make_env: RecordVideo on copy 0 inside a SyncVectorEnv, episode statistics."""
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy: pip install '.[video]'")
    env_id = "MinJerk/PointReach2D-v0"

    def make_env(idx):
        def thunk():
            if idx == 0:
                env = gym.make(env_id, render_mode="rgb_array")
                env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), disable_logger=True)
            else:
                env = gym.make(env_id)
            return gym.wrappers.RecordEpisodeStatistics(env)

        return thunk

    vector = gym.vector.SyncVectorEnv([make_env(i) for i in range(2)])
    vector.reset(seed=1)
    for _ in range(50):
        _, _, terminations, _, infos = vector.step(vector.action_space.sample())
    assert terminations.all()
    assert (infos["episode"]["l"] == 50).all()
    assert infos["metrics"]["success"].shape == (2,)
    vector.close()
    assert len(list((tmp_path / "videos").glob("*.mp4"))) == 1


@pytest.mark.parametrize("env_id", ARM_ENV_IDS)
def test_arm_renders_small_frames_that_change(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=96, height=72)
    env.reset(seed=0)
    try:
        first = env.render()
    except RuntimeError as error:  # as tests/test_arm_env.py: no headless OpenGL here
        pytest.skip(f"no headless OpenGL backend on this machine: {error}")
    assert first.shape == (72, 96, 3) and first.dtype == np.uint8
    for _ in range(20):
        env.step(np.array([0.4, 0.3]))
    assert (env.render() != first).any()
    env.close()


# --------------------------------------------------------------------------------------------
# Copies: pickle, deepcopy, cloudpickle
# --------------------------------------------------------------------------------------------

COPIERS = {
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
    "deepcopy": copy.deepcopy,
    "cloudpickle": lambda env: cloudpickle.loads(cloudpickle.dumps(env)),
}


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_copies_continue_the_episode_exactly(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
    actions = [rng.uniform(-1, 1, env.action_space.shape) for _ in range(70)]  # into episode 2
    copies = {name: copier(env) for name, copier in COPIERS.items()}
    expected = _rollout(env, actions)
    for name, copied in copies.items():
        assert copied is not env and copied.unwrapped is not env.unwrapped, name
        _assert_same_rollout(_rollout(copied, actions), expected)


def test_arm_copy_continues_through_a_push_and_the_joint_limit_solver():
    """Copied mid-push (xfrc_applied, constraint solver on): the same steps, bit for bit."""
    env = gym.make("MinJerk/ArmReach-Perturbed-v0")
    env.reset(seed=6)
    raw = env.unwrapped
    while raw._k not in raw._pulse_forces:
        env.step(np.array([0.8, -0.6]))
    env.step(np.array([0.8, -0.6]))  # inside the pulse
    assert raw._k in raw._pulse_forces and raw._constraints_on
    actions = [np.array([0.8, -0.6])] * 30
    copied = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(copied.unwrapped.data.xfrc_applied, raw.data.xfrc_applied)
    _assert_same_rollout(_rollout(copied, actions), _rollout(env, actions))


def test_arm_copy_has_working_mujoco_views():
    """The copy's cached views point into its own MjData (no detached ctrl)."""
    env = gym.make("MinJerk/ArmReach-v0")
    env.reset(seed=3)
    for _ in range(5):
        env.step(np.array([0.5, 0.5]))
    copied = cloudpickle.loads(cloudpickle.dumps(env)).unwrapped
    assert np.shares_memory(copied._ctrl, copied.data.ctrl)
    assert not np.shares_memory(copied.data.qpos, env.unwrapped.data.qpos)
    velocity = copied.data.qvel.copy()
    copied.step(np.array([1.0, -1.0]))
    assert (copied.data.qvel != velocity).all()
    np.testing.assert_array_equal(copied.data.ctrl, [1.0, -1.0])


def test_copies_of_rendering_envs_render_the_same_frames():
    for env_id in ("MinJerk/PointReach3D-v0", "MinJerk/PointReach2D-TargetJump-v0"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=2)
        for k in range(30):
            env.step(np.full(env.action_space.shape, 0.3))
            if k % 7 == 0:
                env.render()
        copied = copy.deepcopy(env)
        np.testing.assert_array_equal(copied.render(), env.render())
        copied.step(np.zeros(env.action_space.shape))
        env.step(np.zeros(env.action_space.shape))
        np.testing.assert_array_equal(copied.render(), env.render())


def test_arm_copy_after_rendering():
    env = gym.make("MinJerk/ArmReach-v0", render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    try:
        env.render()
    except RuntimeError as error:
        pytest.skip(f"no headless OpenGL backend on this machine: {error}")
    copied = copy.deepcopy(env)
    assert copied.unwrapped._renderer is None  # not copied; made again at the next render
    assert copied.render().shape == (48, 64, 3)


@pytest.mark.parametrize("env_id", POINT_IDS[:2])
def test_native_vector_env_copies_continue_every_copy(env_id):
    vector = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    vector.reset(seed=2)
    rng = np.random.default_rng(1)
    for _ in range(10):
        vector.step(rng.uniform(-1, 1, vector.action_space.shape))
    actions = [rng.uniform(-1, 1, vector.action_space.shape) for _ in range(60)]
    copies = [copier(vector) for copier in COPIERS.values()]
    expected = [vector.step(a)[:4] for a in actions]
    for copied in copies:
        got = [copied.step(a)[:4] for a in actions]
        for x, y in zip(got, expected):
            for u, v in zip(x, y):
                np.testing.assert_array_equal(u, v)


# --------------------------------------------------------------------------------------------
# info["metrics"] and info["trajectory"]: plain dicts
# --------------------------------------------------------------------------------------------


def _same_with_nan(a, b):
    assert a.keys() == b.keys()
    for key in a:
        assert a[key] == b[key] or (math.isnan(a[key]) and math.isnan(b[key])), key


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_metrics_are_a_json_serialisable_dict_of_python_numbers(env_id):
    env = gym.make(env_id)
    _, info, _, _ = _episode(env, seed=0)
    metrics = info["metrics"]
    assert isinstance(metrics, dict)
    assert all(type(value) is float for value in metrics.values())
    _same_with_nan(json.loads(json.dumps(metrics)), dict(metrics))
    _same_with_nan(pickle.loads(pickle.dumps(metrics)), metrics)
    assert type(pickle.loads(pickle.dumps(metrics))) is dict
    trajectory = info["trajectory"]
    assert isinstance(trajectory, dict)
    assert all(isinstance(value, np.ndarray) for value in trajectory.values())
    assert trajectory["pos"].shape[0] == 51 and trajectory["t"][-1] == pytest.approx(0.5)


def test_metrics_are_computed_only_when_read():
    env = gym.make("MinJerk/PointReach2D-v0")
    _, info, _, _ = _episode(env, seed=0)
    metrics = info["metrics"]
    assert not metrics.computed
    assert "success" in metrics and len(metrics) >= 15 and "jerk_ratio" in list(metrics)
    assert not metrics.computed  # keys need no computation
    assert metrics["jerk_ratio"] > 1.0
    assert metrics.computed


def test_lazy_dict_gives_its_values_to_every_reader():
    calls = []
    nan = float("nan")  # one object: == compares it by identity

    def compute():
        calls.append(1)
        return {"a": 1.5, "b": nan}

    def fresh():
        return LazyDict(("a", "b"), compute)

    assert json.loads(json.dumps(fresh()))["a"] == 1.5  # the C encoder
    assert json.loads(json.dumps(fresh(), indent=2))["a"] == 1.5  # the Python encoder
    assert dict(fresh())["a"] == 1.5 and {**fresh()}["a"] == 1.5
    assert fresh().copy()["a"] == 1.5 and type(fresh().copy()) is dict
    assert (fresh() | {"c": 2})["a"] == 1.5 and ({"c": 2} | fresh())["a"] == 1.5
    for copier in (copy.copy, copy.deepcopy, *COPIERS.values()):
        copied = copier(fresh())
        assert type(copied) is dict and copied["a"] == 1.5 and math.isnan(copied["b"])
    assert fresh() == {"a": 1.5, "b": nan} and fresh() != {"a": 1.5}
    assert list(fresh().items())[0] == ("a", 1.5) and list(fresh().values())[0] == 1.5
    assert fresh().get("a") == 1.5 and repr(fresh()).startswith("{'a': 1.5")
    changed = fresh()
    changed["c"] = 3
    assert changed == {"a": 1.5, "b": nan, "c": 3}
    popped = fresh()
    assert popped.pop("a") == 1.5 and list(popped) == ["b"]
    # Gymnasium's vector environments merge dict infos key by key.
    class Vector(VectorEnv):
        num_envs = 3

    vector = Vector()
    merged = vector._add_info({}, {"metrics": fresh()}, 1)
    np.testing.assert_array_equal(merged["metrics"]["a"], [0.0, 1.5, 0.0])
    np.testing.assert_array_equal(merged["metrics"]["_a"], [False, True, False])
    np.testing.assert_array_equal(merged["_metrics"], [False, True, False])
    counted = len(calls)
    lazy = fresh()
    assert len(lazy) == 2 and "a" in lazy and list(lazy) == ["a", "b"]
    assert len(calls) == counted  # keys, len and membership compute nothing
    wrong = LazyDict(("a",), lambda: {"z": 1.0})
    with pytest.raises(RuntimeError, match="keys"):
        wrong["a"]


def _vector_episode(env_id, mode, seed=7, copies=3, **kwargs):
    vector = gym.make_vec(env_id, num_envs=copies, vectorization_mode=mode, **kwargs)
    vector.reset(seed=seed)
    rng = np.random.default_rng(seed)
    try:
        for _ in range(50):
            _, _, terminations, _, infos = vector.step(
                rng.uniform(-1, 1, vector.action_space.shape)
            )
    finally:
        vector.close()
    assert terminations.all()
    return infos


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_sync_async_and_native_vector_envs_give_the_same_metrics(env_id):
    sync = _vector_episode(env_id, "sync")
    asynchronous = _vector_episode(env_id, "async")
    native = _vector_episode(env_id, "vector_entry_point")
    for infos in (sync, asynchronous, native):
        np.testing.assert_array_equal(infos["_metrics"], [True, True, True])
        metrics = infos["metrics"]
        assert isinstance(metrics, dict)
        assert metrics["success"].shape == (3,)
        assert metrics.keys() == sync["metrics"].keys()  # every key with its mask "_key"
        for key in metrics:
            if key.startswith("_"):
                np.testing.assert_array_equal(metrics[key], [True, True, True])
    for key, value in sync["metrics"].items():
        np.testing.assert_array_equal(asynchronous["metrics"][key], value)
        if not key.startswith("_"):
            # the batched and the scalar arithmetic of the same episodes
            np.testing.assert_allclose(native["metrics"][key], value, rtol=1e-9, atol=1e-12)
    # The single envs' trajectories stack: (copies, T, dim).
    assert sync["trajectory"]["pos"].shape[:2] == (3, 51)


@pytest.mark.parametrize("env_id", ARM_ENV_IDS)
def test_arm_sync_and_async_vector_envs_give_the_same_metrics(env_id):
    sync = _vector_episode(env_id, "sync", copies=2)
    asynchronous = _vector_episode(env_id, "async", copies=2)
    assert sync["metrics"]["success"].shape == (2,)
    assert sync["metrics"].keys() == asynchronous["metrics"].keys()
    for key, value in sync["metrics"].items():
        np.testing.assert_array_equal(asynchronous["metrics"][key], value)
    assert sync["trajectory"]["pos"].shape == (2, 51, 2)


def test_sync_vector_env_with_varied_durations_stacks_trajectories():
    """Episodes of different lengths ending at one step: trajectories of one shape (NaN after)."""
    vector = gym.make_vec(
        "MinJerk/PointReach1D-v0", num_envs=4, vectorization_mode="sync", duration_range=(0.1, 0.3)
    )
    vector.reset(seed=0)
    ended = 0
    for _ in range(60):
        _, _, terminations, _, infos = vector.step(np.zeros((4, 1)))
        if terminations.any():
            pos = infos["trajectory"]["pos"]
            assert pos.shape == (4, 31, 1)
            for i in np.flatnonzero(terminations):
                steps = round(infos["metrics"]["duration"][i] / 0.01)
                assert np.isfinite(pos[i, : steps + 1]).all()
                assert np.isnan(pos[i, steps + 1 :]).all()
            ended += terminations.sum()
    assert ended >= 8


def test_sb3_adapter_gives_dicts_without_masks():
    from agents.vec_env import make_sb3_vec_env

    venv = make_sb3_vec_env("MinJerk/PointReach2D-v0", num_envs=2, seed=0)
    venv.reset()
    for _ in range(50):
        _, _, dones, infos = venv.step(np.zeros((2, 2)))
    assert dones.all()
    for info in infos:
        metrics = info["metrics"]
        assert isinstance(metrics, dict) and not any(key.startswith("_") for key in metrics)
        assert json.loads(json.dumps(metrics)).keys() == metrics.keys()
    venv.close()


# --------------------------------------------------------------------------------------------
# The horizon: spec.max_episode_steps
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_spec_max_episode_steps_is_the_longest_episode(env_id):
    env = gym.make(env_id)
    longest = max(_episode(env, seed=s)[0] for s in range(3))
    assert env.spec.max_episode_steps == longest == 50
    assert env.unwrapped.max_episode_steps == longest
    assert max_episode_steps(env_id) == longest
    # No TimeLimit of a registered length sits above the env (it would cut longer durations).
    assert gym.spec(env_id).max_episode_steps is None
    assert not any(isinstance(w, gym.wrappers.TimeLimit) for w in _wrappers(env))


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


@pytest.mark.parametrize(
    "env_id,kwargs,longest",
    [
        ("MinJerk/PointReach2D-v0", {"duration_range": (0.5, 1.2)}, 120),
        ("MinJerk/PointReach1D-v0", {"duration_range": (2.0, 2.0), "control_step": 0.02}, 100),
        ("MinJerk/ArmReach-v0", {"duration_range": (0.4, 0.8)}, 80),
        ("MinJerk/ArmReach-v0", {"hold_duration": 0.2}, 70),
    ],
)
def test_a_longer_duration_given_to_gym_make_is_not_cut(env_id, kwargs, longest):
    env = gym.make(env_id, **kwargs)
    assert env.spec.max_episode_steps == longest == max_episode_steps(env_id, **kwargs)
    duration = kwargs.get("duration_range", (0.5, 0.5))[1]
    steps, _, terminated, truncated = _episode(
        env, seed=0, action=np.zeros(env.action_space.shape), options={"duration": duration}
    )
    assert steps == longest and terminated and not truncated
    # The vector env's spec says the same; a TimeLimit asked for in gym.make still applies.
    if env_id in POINT_IDS:
        assert gym.make_vec(env_id, num_envs=2, **kwargs).spec.max_episode_steps == longest
    limited = gym.make(env_id, max_episode_steps=7, **kwargs)
    steps, _, terminated, truncated = _episode(limited, seed=0)
    assert steps == 7 and truncated and not terminated
    assert limited.spec.max_episode_steps == 7


def test_max_episode_steps_refuses_bad_input():
    with pytest.raises(ValueError, match="env_id must be one of"):
        max_episode_steps("CartPole-v1")
    with pytest.raises(ValueError, match="duration_range"):
        max_episode_steps("MinJerk/PointReach2D-v0", duration_range=(0.5, 0.505))
    with pytest.raises(TypeError):
        max_episode_steps("MinJerk/ArmReach-v0", not_a_parameter=1)


def test_native_vector_env_refuses_render_mode_by_name():
    assert gym.make_vec("MinJerk/PointReach2D-v0", num_envs=2).render_mode is None
    with pytest.raises(ValueError, match="render_mode must be None"):
        gym.make_vec("MinJerk/PointReach2D-v0", num_envs=2, render_mode="rgb_array")
    sync = gym.make_vec(
        "MinJerk/PointReach2D-v0", num_envs=2, vectorization_mode="sync", render_mode="rgb_array"
    )
    sync.reset(seed=0)
    frames = sync.render()
    assert len(frames) == 2 and frames[0].shape == (256, 256, 3)
    sync.close()


def test_import_envs_stays_light():
    code = (
        "import sys, envs, gymnasium as gym; gym.spec('MinJerk/ArmReach-v0');"
        "print(sorted(m for m in ('mujoco', 'torch', 'stable_baselines3', 'matplotlib')"
        " if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_same_step_autoreset_vector_env_final_info_metrics():
    vector = gym.make_vec(
        "MinJerk/PointReach2D-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    vector.reset(seed=0)
    for _ in range(50):
        _, _, terminations, _, infos = vector.step(np.zeros((2, 2)))
    assert terminations.all()
    final = infos["final_info"]["metrics"]
    assert final["endpoint_error"].shape == (2,) and final["_endpoint_error"].all()

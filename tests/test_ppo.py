"""PPO pipeline: hyperparameters, tiny training runs, resume, Ctrl-C, the ``ppo`` agent and the
shipped reference policies (each must reach its endpoint-error bar on 20 fixed episodes)."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import agents
import envs
from agents import training
from agents.ppo import PPOAgent, default_model_dir

ROOT = Path(__file__).resolve().parent.parent
TRAIN = ROOT / "scripts" / "train.py"

#: A network and budget small enough to train in about a second.
TINY = {
    # the shipped point-mass blocks use the axis-shared gain policy; the tiny runs a plain MLP
    "policy": "MlpPolicy",
    "n_envs": 4,
    "n_steps": 64,
    "batch_size": 128,
    "n_epochs": 1,
    "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.Tanh, log_std_init=-1.0)",
    # the shipped point-mass and arm blocks start from another policy (init_from): the tiny
    # runs start fresh
    "init_from": None,
    "critic_warmup": None,
}
#: Endpoint-error bars (docs/training.md#bars): 1% of the amplitude for the point mass, 5 mm for
#: the arm.
POINT_RELATIVE_ERROR_BAR = 0.01
ARM_ERROR_BAR_M = 0.005


def tiny_run(
    tmp_path: Path,
    name: str = "run",
    timesteps: int = 512,
    env_id: str = "MinJerk/PointReach1D-v0",
    seed: int = 0,
    **overrides,
) -> Path:
    return training.train(
        env_id,
        timesteps=timesteps,
        seed=seed,
        out=tmp_path / name,
        overrides={**TINY, **overrides},
        eval_freq=256,
        eval_episodes=8,
        checkpoint_freq=256,
        progress_bar=False,
        evaluate=False,
        argv=["test"],
    )


# ---- hyperparameters --------------------------------------------------------------------------


def test_every_env_id_has_a_preset_that_parses():
    for env_id in envs.ENV_IDS:
        block = training.load_hyperparams(env_id)
        arguments = training.ppo_arguments(block)
        assert "policy_kwargs" in arguments and "n_timesteps" not in arguments
        assert training.parse_normalize(block.get("normalize")) is not None


def test_zoo_syntax_schedule_policy_kwargs_normalize():
    from torch import nn

    schedule = training.parse_schedule("lin_3e-4")
    assert schedule(1.0) == pytest.approx(3e-4) and schedule(0.5) == pytest.approx(1.5e-4)
    assert training.parse_schedule(0.2) == 0.2
    kwargs = training.parse_policy_kwargs("dict(net_arch=[64, 64], activation_fn=nn.Tanh)")
    assert kwargs == {"net_arch": [64, 64], "activation_fn": nn.Tanh}
    assert training.parse_normalize("{'norm_obs': False}") == {"norm_obs": False}
    assert training.parse_normalize(True) == {} and training.parse_normalize(False) is None


def test_a_users_file_inherits_the_project_default_block(tmp_path):
    """A block of another file is merged over the project's ``default``, then the file's."""
    project_default = yaml.safe_load(training.HYPERPARAMS_PATH.read_text())["default"]
    path = tmp_path / "hp.yml"
    path.write_text(
        "default: &d\n  gamma: 0.99\n  n_envs: 8\nA-v0:\n  <<: *d\n  n_envs: 2\n"
        "B:\n  env_id: A-v0\n  env_kwargs: {cost_order: 4}\nC: {n_steps: 64}\n"
    )
    assert training.load_hyperparams("A-v0", path) == {
        **project_default,
        "gamma": 0.99,
        "n_envs": 2,
    }
    assert training.load_hyperparams("B", path)["env_kwargs"] == {"cost_order": 4}
    assert training.load_hyperparams("C", path) == {
        **project_default,
        "gamma": 0.99,
        "n_envs": 8,
        "n_steps": 64,
    }
    assert training.presets(path) == ["A-v0", "B", "C"]
    with pytest.raises(KeyError, match="presets"):
        training.load_hyperparams("D", path)


def test_recipes_merge_over_the_zoo_blocks_and_presets_over_their_base(tmp_path):
    project_default = yaml.safe_load(training.HYPERPARAMS_PATH.read_text())["default"]
    zoo, recipes = tmp_path / "zoo.yml", tmp_path / "recipes.yml"
    zoo.write_text("default: {gamma: 0.9}\nA-v0: {gamma: 0.9, n_steps: 32}\n")
    recipes.write_text(
        "A-v0: {init_from: models/x, critic_warmup: 100}\n"
        "A-stage1: {env_id: A-v0, n_timesteps: 1000}\n"
        "A-plain: {env_id: A-v0, base: default, env_kwargs: {cost_order: 2}}\n"
    )

    def load(preset):
        return training.load_hyperparams(preset, zoo, recipes_path=recipes)

    base = {**project_default, "gamma": 0.9}
    assert load("A-v0") == {**base, "n_steps": 32, "init_from": "models/x", "critic_warmup": 100}
    assert load("A-stage1") == {**base, "n_steps": 32, "env_id": "A-v0", "n_timesteps": 1000}
    assert load("A-plain") == {**base, "env_id": "A-v0", "env_kwargs": {"cost_order": 2}}
    assert training.presets(zoo, recipes) == ["A-v0", "A-stage1", "A-plain"]
    for block, message in [
        ("A-v0: {base: default}", "only a preset"),
        ("P: {n_steps: 8}", "needs an env_id"),
        ("P: {env_id: B-v0}", "base 'B-v0'"),
        ("P: [1, 2]", "must be a mapping"),
    ]:
        recipes.write_text(block + "\n")
        with pytest.raises(ValueError, match=message):
            load(block.split(":")[0])


def test_project_presets_live_in_the_recipes():
    """ppo.yml holds the env ids; the stage-1 and cost-order presets come from recipes.yml."""
    order4 = training.load_hyperparams("PointReach1D-v0-order4")
    assert order4["env_id"] == "MinJerk/PointReach1D-v0" and order4["env_kwargs"]["cost_order"] == 4
    zoo_keys = yaml.safe_load(training.HYPERPARAMS_PATH.read_text())
    assert "PointReach1D-v0-order4" not in zoo_keys
    assert set(training.presets()) >= {*envs.ENV_IDS, "PointReach1D-v0-order4"}


# ---- command line -----------------------------------------------------------------------------


def test_train_script_help_and_unknown_env():
    done = subprocess.run(
        [sys.executable, str(TRAIN), "--help"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and "--resume" in done.stdout
    done = subprocess.run(
        [sys.executable, str(TRAIN), "--env", "MinJerk/NoSuchTask-v0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    for env_id in envs.ENV_IDS:
        assert env_id in done.stderr


# ---- a tiny run: save, load, evaluate ---------------------------------------------------------


def test_tiny_training_run_saves_loads_and_evaluates(tmp_path):
    run = tiny_run(tmp_path)
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "config.yml",
        "command.txt",
        "git_revision.txt",
        "curve.csv",
        "training.json",
    ):
        assert (run / name).is_file(), name
    assert list((run / "checkpoints").glob("step_*/model.zip"))
    assert list((run / "tb").rglob("events.out.tfevents.*"))
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_id"] == "MinJerk/PointReach1D-v0" and config["seed"] == 0
    curve = training.read_curve(run / "curve.csv")
    assert list(curve[0])[:5] == ["steps", "jerk_ratio", "endpoint_error", "success", "return"]
    assert int(curve[-1]["steps"]) == 512
    info = json.loads((run / "training.json").read_text())
    assert info["finished"] is True
    # the machine the timing and the bits belong to
    assert info["machine"]["torch"] == torch.__version__ and info["machine"]["torch_threads"] == 1
    assert info["machine"]["cores"] == os.cpu_count() and info["machine"]["cpu"]
    assert not [p for p in run.rglob(".*tmp*")]  # no temp file left behind
    env = gym.make("MinJerk/PointReach1D-v0")
    agent = agents.make("ppo", env, model=run)
    obs, _ = env.reset(seed=3)
    first, _ = agent.predict(obs)
    again, _ = agent.predict(obs)
    assert first.shape == (1,) and np.array_equal(first, again)  # deterministic
    records = training.run_episodes(agent, "MinJerk/PointReach1D-v0", 4, seed=7)
    assert len(records) == 4 and all("jerk_ratio" in r for r in records)
    result = training.evaluate_bars(run, episodes=4)
    assert (run / "evaluation.json").is_file() and "endpoint_error_rel" in result["bars"]


@pytest.mark.parametrize(
    "env_id, overrides",
    [
        ("MinJerk/PointReach1D-v0", {}),
        (
            "MinJerk/PointReach2D-v0",
            {
                "policy": "agents.policies.AxisSharedPolicy",
                "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.Tanh, "
                "state_dependent_std=True)",
            },
        ),
        ("MinJerk/ArmReach-v0", {"normalize": "{'norm_obs': True, 'norm_reward': True}"}),
    ],
    ids=["point-1d", "point-2d-axis", "arm"],
)
def test_same_seed_trains_the_same_policy(tmp_path, env_id, overrides):
    """Same seed, same result: two runs of one recipe end with identical parameters."""

    def run(name: str, seed: int) -> dict:
        folder = tiny_run(tmp_path, name, env_id=env_id, seed=seed, **overrides)
        return PPOAgent.load(folder).model.policy.state_dict()

    first, again, other = run("a", 0), run("b", 0), run("c", 1)
    assert first.keys() == again.keys()
    for key in first:
        assert torch.equal(first[key], again[key]), key
    assert any(not torch.equal(first[k], other[k]) for k in first)  # the seed matters


def test_agent_applies_saved_observation_statistics(tmp_path):
    run = tiny_run(tmp_path, normalize="{'norm_obs': True, 'norm_reward': True}")
    agent = PPOAgent.load(run)
    with open(run / "vecnormalize.pkl", "rb") as handle:
        stats = pickle.load(handle)
    assert stats.norm_obs and stats.obs_rms.count > 1
    obs = np.stack([gym.make("MinJerk/PointReach1D-v0").reset(seed=s)[0] for s in range(3)])
    expected, _ = agent.model.predict(stats.normalize_obs(obs), deterministic=True)
    np.testing.assert_array_equal(agent.predict(obs)[0], expected)


def test_resume_continues_from_checkpoint_with_its_statistics(tmp_path):
    run = tiny_run(tmp_path, timesteps=512)
    checkpoint = training.latest_checkpoint(run)
    with open(checkpoint / "vecnormalize.pkl", "rb") as handle:
        before = pickle.load(handle).ret_rms.count
    # Make it look like a run stopped at its last checkpoint (no final model).
    (run / "model.zip").unlink()
    info = json.loads((run / "training.json").read_text())
    (run / "training.json").write_text(json.dumps({**info, "finished": False}))
    training.train(resume=run, timesteps=1024, progress_bar=False, evaluate=False, argv=["t"])
    done = json.loads((run / "training.json").read_text())
    assert done["steps"] == 1024 and done["finished"]
    with open(run / "vecnormalize.pkl", "rb") as handle:
        after = pickle.load(handle).ret_rms.count
    assert after > before  # the statistics continued rather than restarting from zero
    assert int(training.read_curve(run / "curve.csv")[-1]["steps"]) == 1024
    assert len((run / "command.txt").read_text().splitlines()) == 2


def test_a_signal_asks_training_to_stop_and_a_second_stops_at_once():
    from agents.training.callbacks import StopOnRequestCallback, StopRequest

    stop = StopRequest()
    before = signal.getsignal(signal.SIGINT)
    with stop.handling(signal.SIGINT, signal.SIGTERM):
        assert signal.getsignal(signal.SIGTERM) == stop._handle
        callback = StopOnRequestCallback(stop)
        assert callback._on_step()  # training goes on until a signal comes
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)  # Python runs the handler between bytecodes
        assert stop.requested and not callback._on_step()
        with pytest.raises(KeyboardInterrupt):
            stop._handle(signal.SIGINT, None)
    assert signal.getsignal(signal.SIGINT) == before  # handlers restored


@pytest.mark.slow
def test_ctrl_c_leaves_a_loadable_checkpoint_and_resume_finishes(tmp_path):
    out = tmp_path / "interrupted"
    hp = tmp_path / "hp.yml"
    block = {**training.load_hyperparams("MinJerk/PointReach1D-v0"), **TINY}
    hp.write_text(yaml.safe_dump({"MinJerk/PointReach1D-v0": block}))
    command = [
        sys.executable,
        str(TRAIN),
        "--env",
        "MinJerk/PointReach1D-v0",
        "--timesteps",
        "1e7",
        "--out",
        str(out),
        "--hyperparams",
        str(hp),
        "--no-progress",
        "--eval-freq",
        "2048",
        "--checkpoint-freq",
        "100000000",
    ]
    # started with SIGINT ignored, as a shell's background job (`train.py &`) is: Python then
    # raises no KeyboardInterrupt, so the run must install its own handler
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    deadline = time.time() + 60
    while not (out / "curve.csv").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=60) == 130, process.stdout.read().decode()
    assert "stopping at the next step" in process.stdout.read().decode()  # not mid-update
    assert not (out / "model.zip").exists()
    agent = agents.make("ppo", "MinJerk/PointReach1D-v0", model=out)  # its latest checkpoint
    stopped = json.loads((out / "training.json").read_text())
    assert stopped["interrupted"] and 0 < stopped["steps"] < 1e7
    assert agent.model_dir.parent.name == "checkpoints"
    target = stopped["steps"] + 256
    done = subprocess.run(
        [
            sys.executable,
            str(TRAIN),
            "--resume",
            str(out),
            "--timesteps",
            str(target),
            "--no-progress",
            "--no-evaluate",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "training.json").read_text())["steps"] >= target


# ---- errors -----------------------------------------------------------------------------------


def test_missing_or_corrupt_model_folder_names_the_path(tmp_path):
    missing = tmp_path / "nothing"
    with pytest.raises(FileNotFoundError, match="nothing"):
        agents.make("ppo", "MinJerk/PointReach1D-v0", model=missing)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match="empty"):
        PPOAgent.load(empty)
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "model.zip").write_bytes(b"not a zip file")
    (corrupt / "config.yml").write_text("env_id: MinJerk/PointReach1D-v0\n")
    with pytest.raises(ValueError, match="corrupt"):
        PPOAgent.load(corrupt)
    (corrupt / "config.yml").write_text(": [unclosed\n")
    with pytest.raises(ValueError, match="corrupt"):
        PPOAgent.load(corrupt)


def test_policy_of_another_task_is_refused(tmp_path):
    run = tiny_run(tmp_path)
    with pytest.raises(ValueError, match="trained on"):
        PPOAgent.load(run, env_id="MinJerk/PointReach2D-v0")


# ---- shipped reference policies ---------------------------------------------------------------


def shipped() -> list[Path]:
    return sorted(p for p in training.MODELS_DIR.glob("*") if (p / "model.zip").is_file())


def test_every_task_has_a_shipped_reference_policy():
    missing = [env_id for env_id in envs.ENV_IDS if not default_model_dir(env_id).is_dir()]
    assert not missing, f"no models/<id>/ for {missing}"


#: Shipped policies known to miss the endpoint-error bar (median on the 100 benchmark
#: episodes, see docs/training.md); strict, so a retrained policy that passes is noticed.
SHORT_OF_THE_BAR = {
    # Training stages: trained with terminal_weight 100, whose optimum stops about 1% short;
    # the shipped policy of the task starts from them.
    "PointReach1D-v0-stage1": "stage 1 (terminal_weight 100): 1.5% of A",
    "PointReach1D-v0-order4-stage1": "stage 1 of order 4 (terminal_weight 100): 2.5% of A",
    "PointReach2D-TargetJump-v0-stage1": "stage 1 (terminal_weight 300): 2.0% of A",
    "PointReach1D-Variance-v0-stage1": "stage 1 (terminal_weight 100): 3.2% of A",
}


def shipped_params() -> list:
    return [
        pytest.param(
            p,
            id=p.name,
            marks=[pytest.mark.xfail(reason=SHORT_OF_THE_BAR[p.name], strict=True)]
            if p.name in SHORT_OF_THE_BAR
            else [],
        )
        for p in shipped()
    ]


@pytest.mark.parametrize("folder", shipped_params())
def test_shipped_policy_reaches_its_endpoint_error_bar(folder):
    """20 fixed episodes (seeds 1_000_000 + j, held out of training), deterministic policy."""
    agent = PPOAgent.load(folder)
    records = training.run_episodes(agent, agent.env_id, 20, 1_000_000, agent.env_kwargs)
    error = np.array([r["endpoint_error"] for r in records])
    amplitude = np.array([r["amplitude"] for r in records])
    if agent.env_id.startswith("MinJerk/ArmReach"):
        assert np.median(error) <= ARM_ERROR_BAR_M
    else:
        assert np.median(error / amplitude) <= POINT_RELATIVE_ERROR_BAR


@pytest.mark.parametrize("env_id", ["MinJerk/PointReach2D-v0", "MinJerk/PointReach3D-v0"])
def test_shipped_multi_axis_policy_moves_every_axis_as_the_1d_policy(env_id):
    """The 2-D and 3-D reference policies are the 1-D one (hyperparams/ppo.yml): a linear law
    shared by the axes moves each axis as the 1-D reach scaled by its share of the amplitude,
    so every episode has the 1-D policy's jerk_ratio and relative endpoint error."""
    one_d = PPOAgent.load(default_model_dir("MinJerk/PointReach1D-v0"))
    reference = training.run_episodes(one_d, one_d.env_id, 1, 1_000_000, one_d.env_kwargs)[0]
    agent = PPOAgent.load(default_model_dir(env_id))
    records = training.run_episodes(agent, env_id, 5, 1_000_000, agent.env_kwargs)
    for record in records:
        assert record["jerk_ratio"] == pytest.approx(reference["jerk_ratio"], rel=1e-5)
        assert record["endpoint_error"] / record["amplitude"] == pytest.approx(
            reference["endpoint_error"] / reference["amplitude"], rel=1e-3
        )


@pytest.mark.parametrize("folder", shipped(), ids=lambda p: p.name)
def test_shipped_policy_is_small_and_documented(folder):
    for file in ("config.yml", "curve.csv", "evaluation.json", "training.json", "command.txt"):
        assert (folder / file).is_file(), file
    assert not (folder / "checkpoints").exists() and not (folder / "tb").exists()
    size = sum(p.stat().st_size for p in folder.iterdir())
    assert size < 1_000_000, f"{folder} is {size} bytes"


def test_default_model_is_the_shipped_folder():
    assert default_model_dir("MinJerk/PointReach1D-v0") == ROOT / "models" / "PointReach1D-v0"
    if not (default_model_dir("MinJerk/PointReach1D-v0") / "model.zip").exists():
        pytest.skip("no shipped PointReach1D-v0 policy")
    agent = agents.make("ppo", gym.make("MinJerk/PointReach1D-v0"))
    assert agent.model_dir == default_model_dir("MinJerk/PointReach1D-v0")


# ---- warm start (init_from) -------------------------------------------------------------------


def test_init_from_copies_an_axis_policy_into_more_axes(tmp_path):
    axis = {"policy": "agents.policies.AxisSharedPolicy"}
    source = tiny_run(tmp_path, "src", **axis)
    run = training.train(
        "MinJerk/PointReach2D-v0",
        timesteps=256,
        seed=0,
        out=tmp_path / "dst",
        overrides={**TINY, **axis, "init_from": str(source), "learning_rate": 0.0},
        eval_freq=256,
        eval_episodes=4,
        checkpoint_freq=256,
        progress_bar=False,
        evaluate=False,
        argv=["test"],
    )
    from stable_baselines3 import PPO

    theirs = PPO.load(source / "model.zip", device="cpu").policy.state_dict()
    ours = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    for name in ("mlp_extractor.actor.0.weight", "mlp_extractor.actor.2.bias"):
        np.testing.assert_array_equal(ours[name].numpy(), theirs[name].numpy())
    assert ours["log_std"].shape == (2,)
    np.testing.assert_allclose(ours["log_std"].numpy(), float(theirs["log_std"].mean()))
    assert yaml.safe_load((run / "config.yml").read_text())["hyperparams"]["init_from"]


def test_init_from_refuses_a_missing_or_unrelated_policy(tmp_path):
    from stable_baselines3 import PPO

    from agents.policies import AxisSharedPolicy

    model = PPO(AxisSharedPolicy, gym.make("MinJerk/PointReach2D-v0"), device="cpu")
    with pytest.raises(FileNotFoundError, match="nowhere"):
        training.warm_start(model.policy, tmp_path / "nowhere")
    mlp = tiny_run(tmp_path, "mlp")  # MlpPolicy: no tensor of the same name
    with pytest.raises(ValueError, match="no parameter"):
        training.warm_start(model.policy, mlp)
    # the same weights under another time-to-go factor would be another law
    kwargs = dict(actor="gain", time_features=16, state_dependent_std=True)  # time_scaling None
    plain = PPO(AxisSharedPolicy, gym.make("MinJerk/PointReach2D-v0"), policy_kwargs=kwargs)
    with pytest.raises(ValueError, match="time_scaling=1.0, this one None"):
        training.warm_start(plain.policy, training.MODELS_DIR / "PointReach2D-v0")


def test_init_from_rescales_to_the_variants_action_unit():
    from stable_baselines3 import PPO

    from agents.policies import AxisSharedPolicy

    source = training.MODELS_DIR / "PointReach2D-v0"
    theirs = PPO.load(source / "model.zip", device="cpu")
    kwargs = dict(theirs.policy_kwargs)  # the shipped architecture (the gain actor)
    model = PPO(
        AxisSharedPolicy,
        gym.make("MinJerk/PointReach2D-TargetJump-v0"),
        device="cpu",
        policy_kwargs=kwargs,
    )
    scale = training.action_scale_of("MinJerk/PointReach2D-TargetJump-v0")
    assert (scale, training.action_scale_of("MinJerk/PointReach2D-v0")) == (8.0, 2.0)
    copied = training.warm_start(model.policy, source, scale)
    assert copied[-1] == "actions scaled by 0.25"
    # observations a movement meets (errors of a few % of A, time to go in (0, 1], step 1/50),
    # where the source's actions are not clipped, so the rescaled ones are exactly a quarter
    rng = np.random.default_rng(0)
    obs = np.concatenate(
        [rng.uniform(-0.05, 0.05, (5, 6)), rng.uniform(0.2, 1.0, (5, 1)), np.full((5, 1), 0.02)],
        axis=1,
    ).astype(np.float32)
    source_actions = theirs.predict(obs, deterministic=True)[0]
    assert np.abs(source_actions).max() < 1.0
    np.testing.assert_allclose(
        model.predict(obs, deterministic=True)[0], 0.25 * source_actions, rtol=1e-5, atol=1e-7
    )


def test_critic_warmup_keeps_the_warm_started_actor(tmp_path):
    from stable_baselines3 import PPO

    source = tiny_run(tmp_path, "src")
    run = tiny_run(tmp_path, "dst", init_from=str(source), critic_warmup=10_000, learning_rate=1e-3)
    theirs = PPO.load(source / "model.zip", device="cpu").policy.state_dict()
    ours = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    for name in ours:
        same = np.array_equal(ours[name].numpy(), theirs[name].numpy())
        if name == "log_std" or name.startswith(training.ACTOR_PARAMETER_PREFIXES):
            assert same, name
        elif name.startswith("mlp_extractor.value_net.0."):
            assert not same, name


def test_init_statistics_false_starts_a_fresh_reward_scale(tmp_path):
    source = tiny_run(tmp_path, "src")

    def reward_count(run: Path) -> float:
        with open(run / "vecnormalize.pkl", "rb") as handle:
            return float(pickle.load(handle).ret_rms.count)

    copied = tiny_run(tmp_path, "copied", init_from=str(source))
    fresh = tiny_run(tmp_path, "fresh", init_from=str(source), init_statistics=False)
    # 512 steps of 4 copies add 512 samples of the return to the running moments
    assert reward_count(source) == pytest.approx(512, abs=1)
    assert reward_count(copied) == pytest.approx(1024, abs=1)
    assert reward_count(fresh) == pytest.approx(512, abs=1)
    with pytest.raises(ValueError, match="init_statistics must be true or false, got 'no'"):
        tiny_run(tmp_path, "bad", init_from=str(source), init_statistics="no")


def test_lr_warmup_ramps_the_rate_from_zero_after_the_critic_warmup():
    base = training.parse_schedule("lin_1e-3")
    schedule = training.WarmupSchedule(base, start=200, ramp=400, total=1000)

    def rate(step: int) -> float:  # the rate SB3 asks for after ``step`` of 1000 steps
        return schedule(1.0 - step / 1000)

    assert rate(0) == pytest.approx(1e-3) and rate(199) == pytest.approx(1e-3 * 0.801)
    assert rate(200) == 0.0
    assert rate(400) == pytest.approx(base(0.6) * 0.5)
    assert rate(600) == pytest.approx(base(0.4)) and rate(900) == pytest.approx(base(0.1))
    constant = training.WarmupSchedule(3e-4, start=0, ramp=100, total=1000)
    assert constant(1.0) == 0.0 and constant(0.95) == pytest.approx(1.5e-4)
    assert constant(0.5) == pytest.approx(3e-4)


def test_lr_warmup_holds_the_first_updates_back(tmp_path):
    from stable_baselines3 import PPO

    source = tiny_run(tmp_path, "src")
    theirs = PPO.load(source / "model.zip", device="cpu").policy.state_dict()

    def largest_change(run: Path) -> float:
        ours = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
        return max(float((ours[k] - theirs[k]).abs().max()) for k in ours)

    plain = tiny_run(tmp_path, "plain", init_from=str(source), learning_rate=1e-3)
    ramped = tiny_run(tmp_path, "ramped", init_from=str(source), learning_rate=1e-3, lr_warmup=1e9)
    assert largest_change(plain) > 1e-4
    assert largest_change(ramped) < 1e-8
    config = yaml.safe_load((ramped / "config.yml").read_text())
    assert config["hyperparams"]["lr_warmup"] == 1e9


@pytest.mark.parametrize("value", [-1, "soon", float("nan")])
@pytest.mark.parametrize("key", ["lr_warmup", "critic_warmup"])
def test_bad_warmup_names_the_parameter(tmp_path, key, value):
    with pytest.raises(ValueError, match=f"{key} must be a number of steps >= 0"):
        tiny_run(tmp_path, **{key: value})


@pytest.mark.parametrize("folder", shipped(), ids=lambda p: p.name)
def test_shipped_policy_was_trained_with_the_committed_recipe(folder):
    """`scripts/train.py --env ID` (or `--preset`) reproduces it: same hyperparameters, seed 0."""
    config = yaml.safe_load((folder / "config.yml").read_text())
    committed = training.load_hyperparams(config["preset"])
    committed.setdefault("env_id", config["env_id"])
    assert config["hyperparams"] == committed and config["seed"] == 0


def test_imitate_clones_the_teacher_before_ppo(tmp_path):
    """``imitate: feedback`` fits the actor to the agent's commands before PPO; with the actor
    frozen by a critic warm-up the saved policy still commands what the teacher does."""
    from stable_baselines3 import PPO

    options = dict(
        imitate="feedback",
        imitate_episodes=4,
        imitate_iterations=300,
        critic_warmup=10_000,
        policy_kwargs="dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)",
        train_env_kwargs={},  # the clone of rest-to-rest reaches, without the recipe's kicks
    )
    run = tiny_run(tmp_path, "bc", timesteps=256, **options)
    result = json.loads((run / "imitation.json").read_text())
    assert result["imitate"] == "feedback" and result["imitate_episodes"] == 4
    assert result["loss"] < 0.05 * result["initial_loss"]
    env = gym.make("MinJerk/PointReach1D-v0")
    student, teacher = agents.make("ppo", env, model=run), agents.make("feedback", env)
    obs, _ = env.reset(seed=123)
    gaps, sizes, done = [], [], False
    while not done:
        command = teacher.predict(obs)[0]
        gaps.append(np.abs(student.predict(obs)[0] - command).max())
        sizes.append(np.abs(command).max())
        obs, _, terminated, truncated, _ = env.step(command)
        done = terminated or truncated
    assert np.median(gaps) < 0.2 * np.median(sizes)
    # same seed, same clone
    again = tiny_run(tmp_path, "bc2", timesteps=256, **options)
    ours = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    theirs = PPO.load(again / "model.zip", device="cpu").policy.state_dict()
    assert all(np.array_equal(ours[k].numpy(), theirs[k].numpy()) for k in ours)
    # --resume continues the run: it does not clone again (the actor, frozen by the critic
    # warm-up, keeps the first clone's parameters, and imitation.json is the first one's)
    written = (run / "imitation.json").read_text()
    training.train(resume=run, timesteps=512, progress_bar=False, evaluate=False, argv=["t"])
    assert json.loads((run / "training.json").read_text())["steps"] == 512
    resumed = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    actor = [k for k in ours if k.startswith(training.ACTOR_PARAMETER_PREFIXES)]
    assert actor and all(np.array_equal(ours[k].numpy(), resumed[k].numpy()) for k in actor)
    assert (run / "imitation.json").read_text() == written


@pytest.mark.parametrize(
    "options, message",
    [
        ({"imitate": "optimum"}, "imitate must be one of"),
        ({"imitate": "ppo"}, "imitate must be one of"),
        ({"imitate": "feedback", "init_from": "models/PointReach1D-v0"}, "imitate and init_from"),
        ({"imitate": "feedback", "imitate_episodes": 0}, "imitate_episodes must be a whole"),
        ({"imitate": "feedback", "imitate_episodes": [3]}, r"in \[1, 100000\], got \[3\]"),
        ({"imitate": "feedback", "imitate_episodes": 1e300}, "imitate_episodes must be"),
        ({"imitate": "feedback", "imitate_iterations": "many"}, "imitate_iterations must be"),
        ({"imitate": "feedback", "imitate_noise": [0.1]}, "imitate_noise must be"),
        ({"imitate": "feedback", "imitate_iterations": 2.5}, "imitate_iterations must be"),
        ({"imitate": "feedback", "imitate_episodes": "10"}, "imitate_episodes must be"),
        (
            {"imitate": "feedback", "imitate_noise": -0.1},
            r"imitate_noise must be in \[0, 1\]",
        ),
        ({"imitate": "feedback", "imitate_noise": float("nan")}, "imitate_noise must be"),
        ({"imitate_episodes": 10}, "imitate_episodes need imitate"),
        (
            {"imitate": "feedback", "normalize": "{'norm_obs': True}"},
            "imitate needs normalize with norm_obs False",
        ),
    ],
)
def test_bad_imitation_options_name_the_parameter(tmp_path, options, message):
    with pytest.raises(ValueError, match=message):
        tiny_run(tmp_path, **options)

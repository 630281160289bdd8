"""The generic agents (``generic_ppo``, ``sac``): each shipped zoo run loads, acts
deterministically with the task's action shape, reaches what it was measured to reach on fixed
episodes, and the benchmark plans it on the tasks with a shipped run and nowhere else."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

import agents
import envs
from agents.benchmark import plan_jobs
from agents.evaluation import evaluate
from agents.generic import GENERIC_ALGOS, check_zoo_run, read_zoo_yaml, shipped_folder

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = [
    (agent, env_id)
    for agent in GENERIC_ALGOS
    for env_id in envs.ENV_IDS
    if shipped_folder(agent, env_id) is not None
]
#: The success rate each run reaches on episodes 0-19 (seed 0), at least; runs that do not
#: land are held only to loading and acting.
MIN_SUCCESS = {("generic_ppo", "MinJerk/PointReach1D-v0"): 0.9}
EPISODES = 20


def test_the_generic_runs_are_shipped():
    assert ("generic_ppo", "MinJerk/PointReach1D-v0") in SHIPPED
    assert ("sac", "MinJerk/PointReach1D-v0") in SHIPPED


@pytest.mark.parametrize(("agent", "env_id"), SHIPPED)
def test_a_shipped_run_loads_and_acts_deterministically(agent, env_id):
    import gymnasium as gym

    folder = shipped_folder(agent, env_id)
    record = yaml.safe_load((folder / "training.yml").read_text())
    assert (record["env_id"], record["agent"], record["seed"]) == (env_id, agent, 0)
    assert record["steps"] > 0 and record["wall_s"] > 0
    policy = agents.make(agent, env_id)
    env = gym.make(env_id)
    obs, _ = env.reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == env.action_space.shape
    batch, _ = policy.predict(np.stack([obs, obs]))
    assert batch.shape == (2, *env.action_space.shape)
    np.testing.assert_allclose(batch[0], action, rtol=1e-5, atol=1e-6)  # batched float32

    def actions(seed: int) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        taken, done = [], False
        while not done:
            act, _ = policy.predict(obs, deterministic=True)
            taken.append(act)
            obs, _, terminated, truncated, _ = env.step(act)
            done = terminated or truncated
        return np.array(taken)

    np.testing.assert_array_equal(actions(7), actions(7))


@pytest.mark.parametrize(("agent", "env_id"), sorted(MIN_SUCCESS))
def test_a_shipped_run_reaches_its_measured_success(agent, env_id):
    policy = agents.make(agent, env_id)
    result = evaluate(policy, env_id, EPISODES, 0, agent_name=agent)
    success = np.mean([episode["success"] for episode in result.episodes])
    assert success >= MIN_SUCCESS[agent, env_id]


def test_the_benchmark_plans_generic_agents_only_where_shipped():
    jobs = plan_jobs(list(envs.ENV_IDS), 1, 0)
    planned = {(job.agent, job.env_id) for job in jobs if job.agent in GENERIC_ALGOS}
    assert planned == set(SHIPPED)
    for job in jobs:
        if job.agent in GENERIC_ALGOS:
            assert job.model == str(shipped_folder(job.agent, job.env_id))
            assert job.model_digest
    for env_id in envs.ENV_IDS:
        names = agents.agents_for(env_id)
        for agent in GENERIC_ALGOS:
            assert (agent in names) == ((agent, env_id) in SHIPPED), (agent, env_id)


def test_a_zoo_run_folder_loads_as_the_zoo_wrote_it(tmp_path):
    """``model=DIR`` also takes the zoo's own layout: ``<Env-Id>.zip`` beside ``<Env-Id>/``."""
    agent, env_id = "generic_ppo", "MinJerk/PointReach1D-v0"
    shipped = shipped_folder(agent, env_id)
    run = tmp_path / "MinJerk-PointReach1D-v0_1"
    (run / "MinJerk-PointReach1D-v0").mkdir(parents=True)
    shutil.copy(shipped / "model.zip", run / "MinJerk-PointReach1D-v0.zip")
    for name in ("config.yml", "args.yml", "vecnormalize.pkl"):
        shutil.copy(shipped / name, run / "MinJerk-PointReach1D-v0" / name)
    obs = np.zeros(agents.make(agent, env_id).observation_space.shape, dtype=np.float32)
    np.testing.assert_array_equal(
        agents.make(agent, env_id, model=run).predict(obs)[0],
        agents.make(agent, env_id).predict(obs)[0],
    )


def test_a_users_own_zoo_run_evaluates_on_its_task_without_a_shipped_run(tmp_path, capsys):
    """``model=DIR`` (and ``--model``) makes a generic agent apply to the task its run's
    records name, here one with no shipped run; without it, or on another task, it is refused
    (exit status 2 on the command line, naming the reason)."""
    from agents.cli import evaluate as cli

    agent, env_id = "generic_ppo", "MinJerk/PointReach1D-Variance-v0"  # the 1-D observation
    assert agent not in agents.agents_for(env_id)
    run = tmp_path / "run"
    shutil.copytree(shipped_folder(agent, "MinJerk/PointReach1D-v0"), run)
    records = (run / "args.yml").read_text()  # the zoo's layout: "- - env" then the id
    assert records.count("    - MinJerk/PointReach1D-v0\n") == 1
    (run / "args.yml").write_text(records.replace("- MinJerk/PointReach1D-v0\n", f"- {env_id}\n"))
    obs = np.zeros(agents.make(agent, env_id, model=run).observation_space.shape, np.float32)
    assert agents.make(agent, env_id, model=run).predict(obs)[0].shape == (1,)
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make(agent, env_id)
    out = tmp_path / "own.json"
    command = ["--env", env_id, "--agent", agent, "--model", str(run), "--episodes", "2"]
    assert cli.main([*command, "--out", str(out)]) == 0
    assert len(yaml.safe_load(out.read_text())["episodes"]) == 2
    for argv, reason in (
        (["--env", "MinJerk/PointReach2D-v0", "--agent", agent, "--model", str(run)], "trained"),
        (["--env", env_id, "--agent", "min_jerk", "--model", str(run)], "--model applies to"),
    ):
        with pytest.raises(SystemExit) as caught:
            cli.main([*argv, "--out", str(tmp_path / "no.json")])
        assert caught.value.code == 2
        assert reason in capsys.readouterr().err
    assert not (tmp_path / "no.json").exists()
    relabelled = tmp_path / "relabelled"
    shutil.copytree(run, relabelled)
    records = (relabelled / "args.yml").read_text()
    (relabelled / "args.yml").write_text(records.replace(env_id, "MinJerk/PointReach2D-v0"))
    with pytest.raises(ValueError, match="observation_space of shape"):
        agents.make(agent, "MinJerk/PointReach2D-v0", model=relabelled)
    pairs = "  - - env_kwargs\n    - null\n"
    assert records.count(pairs) == 1
    (relabelled / "args.yml").write_text(records.replace(pairs, "  - - env_kwargs\n    - {k: 1}\n"))
    with pytest.raises(ValueError, match="trained with env_kwargs"):
        agents.make(agent, env_id, model=relabelled)


def test_bad_input_is_refused_naming_it(tmp_path):
    with pytest.raises(ValueError, match="agent must be one of"):
        shipped_folder("td3", "MinJerk/PointReach1D-v0")
    with pytest.raises(ValueError, match="takes model=DIR"):
        agents.make("generic_ppo", "MinJerk/PointReach1D-v0", colour="red")
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make("generic_ppo", "MinJerk/PointReach2D-TargetJump-v0")
    shipped = shipped_folder("generic_ppo", "MinJerk/PointReach1D-v0")
    with pytest.raises(ValueError, match="not 'MinJerk/PointReach2D-v0'"):
        check_zoo_run(shipped, "generic_ppo", "MinJerk/PointReach2D-v0")
    with pytest.raises(ValueError, match="not 'sac'"):
        check_zoo_run(shipped, "sac", "MinJerk/PointReach1D-v0")
    with pytest.raises(FileNotFoundError, match="neither model.zip"):
        check_zoo_run(tmp_path, "sac", "MinJerk/PointReach1D-v0")
    (tmp_path / "config.yml").write_text("[unclosed")
    with pytest.raises(ValueError, match="corrupt zoo record"):
        read_zoo_yaml(tmp_path / "config.yml")


def test_the_zoo_files_hold_one_block_per_shipped_task():
    for agent, spec in GENERIC_ALGOS.items():
        table = yaml.safe_load((ROOT / spec.conf_file).read_text())
        shipped = {env_id for name, env_id in SHIPPED if name == agent}
        assert shipped <= set(table), agent
        for env_id in set(table) - {"default"}:
            assert table[env_id]["policy"] == "MlpPolicy", (agent, env_id)


def _train_generic_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "train_generic", ROOT / "scripts/train_generic.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def test_shipping_a_zoo_run_copies_what_loading_needs(tmp_path):
    script = _train_generic_script()
    agent, env_id = "generic_ppo", "MinJerk/PointReach1D-v0"
    source = shipped_folder(agent, env_id)
    with pytest.raises(ValueError, match="wall_s"):
        script.ship(source, agent, env_id, 0, 0.0, "cmd", models=tmp_path)
    target = script.ship(source, agent, env_id, 0, 10.0, "cmd", models=tmp_path)
    assert target == tmp_path / agent / "PointReach1D-v0"
    assert (target / "model.zip").read_bytes() == (source / "model.zip").read_bytes()
    record = yaml.safe_load((target / "training.yml").read_text())
    shipped = yaml.safe_load((source / "training.yml").read_text())
    assert (record["steps"], record["wall_s"], record["command"]) == (shipped["steps"], 10.0, "cmd")
    assert sorted(p.name for p in target.iterdir()) == sorted(p.name for p in source.iterdir())


def test_a_task_of_another_namespace_with_the_same_name_gets_no_generic_run():
    assert shipped_folder("generic_ppo", "Oddities/PointReach1D-v0") is None
    assert shipped_folder("generic_ppo", "MinJerk/PointReach1D-v0") is not None


def _monitor(path, t_start, rows):
    lines = [f'#{{"t_start": {t_start}, "env_id": "MinJerk/PointReach1D-v0"}}', "r,l,t"]
    path.write_text("\n".join([*lines, *(f"{r},{n},{t}" for r, n, t in rows)]) + "\n")


def test_a_monitor_curve_bins_every_copys_episodes_in_time_order(tmp_path):
    from agents.generic import monitor_curve, monitor_curve_text, monitor_episodes

    # two copies started 1 s apart; episodes of 50 steps (r, l, t since the copy's start)
    _monitor(tmp_path / "0.monitor.csv", 100.0, [(-9.0, 50, 1.0), (-3.0, 50, 3.0)])
    _monitor(tmp_path / "1.monitor.csv", 101.0, [(-7.0, 50, 1.0), (-1.0, 50, 3.0)])
    assert [e[2] for e in monitor_episodes(tmp_path)] == [-9.0, -7.0, -3.0, -1.0]
    rows = monitor_curve(tmp_path, bins=2)
    assert [r["steps"] for r in rows] == [100, 200]
    assert [r["episodes"] for r in rows] == [2, 2]
    assert [r["return_median"] for r in rows] == [-8.0, -2.0]
    assert [r["return_mean"] for r in rows] == [-8.0, -2.0]
    assert [r["wall_time"] for r in rows] == [2.0, 4.0]
    assert len(monitor_curve(tmp_path, bins=64)) == 4  # empty spans are left out
    text = monitor_curve_text(rows)
    assert text.splitlines()[0] == "steps,episodes,return_median,return_mean,wall_time"
    assert text.splitlines()[2] == "200,2,-2,-2,4"
    with pytest.raises(FileNotFoundError, match="monitor"):
        monitor_curve(tmp_path / "none")


def test_shipping_a_zoo_run_writes_its_curve_from_its_monitor_files(tmp_path):
    script = _train_generic_script()
    agent, env_id = "generic_ppo", "MinJerk/PointReach1D-v0"
    run = tmp_path / "run"
    shutil.copytree(shipped_folder(agent, env_id), run)
    (run / "curve.csv").unlink()
    _monitor(run / "0.monitor.csv", 0.0, [(-5.0, 50, 1.0), (-4.0, 50, 2.0)])
    target = script.ship(run, agent, env_id, 0, 10.0, "cmd", models=tmp_path / "models")
    lines = (target / "curve.csv").read_text().splitlines()
    header = "steps,episodes,return_median,return_mean,wall_time"
    assert lines == [header, "50,1,-5,-5,1", "100,1,-4,-4,2"]


def test_a_reach_frame_run_is_scored_on_the_raw_task_as_through_the_wrapper(tmp_path):
    """A run trained with ``env_wrapper: envs.wrappers.ReachFrame``: the agent keeps the frame
    itself, so on the raw task it runs the episodes that the model's own ``predict`` runs
    through the wrapper (exactly in 1-D, where the frame is a sign); ``frame_stack`` or any
    other wrapper is still refused."""
    import gymnasium as gym

    from envs.wrappers import ReachFrame

    env_id = "MinJerk/PointReach1D-v0"
    run = tmp_path / "run"
    shutil.copytree(shipped_folder("generic_ppo", env_id), run)
    config = (run / "config.yml").read_text()
    (run / "config.yml").write_text(config + "  - - env_wrapper\n    - envs.wrappers.ReachFrame\n")
    agent = agents.make("generic_ppo", env_id, model=run)
    assert agent.frame_layout == (1, 3)
    framed = ReachFrame(gym.make(env_id))
    for seed in (0, 1, 2, 3):
        obs, _ = framed.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = framed.step(
                agent.model.predict(obs, deterministic=True)[0]
            )
            done = terminated or truncated
        through_wrapper = info["metrics"]
        scored = evaluate(agents.make("generic_ppo", env_id, model=run), env_id, 1, seed=seed)
        assert scored.episodes[0]["return"] == through_wrapper["return"]
        assert scored.episodes[0]["jerk_ratio"] == through_wrapper["jerk_ratio"]
    (run / "config.yml").write_text(
        config + "  - - env_wrapper\n    - envs.wrappers.ActionFraction\n"
    )
    with pytest.raises(ValueError, match="trained on a wrapped task"):
        agents.make("generic_ppo", env_id, model=run)

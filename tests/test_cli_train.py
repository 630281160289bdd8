"""The training command line and run folders as a user meets them: every bad option refused
before anything is written (status 2, one line naming the option), run folders never
overwritten or half-written, ``--resume`` of a finished run a no-op, ``--force`` a replacement,
no pass claimed without a bar, and model folders checked before they are loaded."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

import agents
from agents import training
from agents.cli import bench_envs as bench_envs_cli
from agents.cli import evaluate as evaluate_cli
from agents.cli import floors as floors_cli
from agents.cli import seed_example as seed_example_cli
from agents.cli import train as train_cli
from agents.ppo import PPOAgent, check_model_folder

ROOT = Path(__file__).resolve().parent.parent
ENV = "MinJerk/PointReach1D-v0"

#: A block that trains in about a second: 2 copies, rollouts of 128 steps, a tiny MLP, VecNormalize
#: of observations and rewards (so a run folder has vecnormalize.pkl with norm_obs).
TINY_HYPERPARAMS = """
default: &default
  policy: MlpPolicy
  n_envs: 2
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  learning_rate: lin_1e-3
  normalize: true
  policy_kwargs: "dict(net_arch=[8], activation_fn=nn.Tanh)"
  init_from: null
  critic_warmup: null
MinJerk/PointReach1D-v0:
  <<: *default
  n_timesteps: 256
Tiny-no-bars:
  <<: *default
  env_id: MinJerk/PointReach1D-v0
  n_timesteps: 128
"""
QUIET = ["--no-progress", "--eval-freq", "128", "--eval-episodes", "2"]


def run_main(main, argv: list[str], capsys) -> tuple[int, str, str]:
    """``main(argv)`` in this process: (exit status, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_refused(code: int, err: str, option: str) -> None:
    """Status 2 and one line on stderr that names ``option``."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert "error:" in lines[0] and option in lines[0], err
    assert "Traceback" not in err


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file below ``folder``: its bytes and modification time (ns)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def tiny_files(tmp_path_factory) -> dict[str, Path]:
    """The tiny hyperparameters file and a finished run of its block (256 steps, no
    evaluation), trained once through the command line; tests work on copies."""
    root = tmp_path_factory.mktemp("tiny")
    hyperparams = root / "tiny.yml"
    hyperparams.write_text(TINY_HYPERPARAMS)
    run = root / "run"
    argv = ["--env", ENV, "--hyperparams", str(hyperparams), "--out", str(run), *QUIET]
    assert train_cli.main([*argv, "--no-evaluate"]) == 0
    return {"hyperparams": hyperparams, "run": run}


@pytest.fixture
def finished_run(tiny_files, tmp_path) -> Path:
    copy = tmp_path / "run"
    shutil.copytree(tiny_files["run"], copy)
    return copy


# ---- bad command lines: status 2, one line naming the option, nothing written ----------------


def _hyperparams_file(folder: Path, text: str) -> str:
    path = folder / "hp.yml"
    path.write_text(text)
    return str(path)


BLOCK = (
    "MinJerk/PointReach1D-v0:\n  n_envs: 2\n  n_steps: 64\n  batch_size: 64\n  n_timesteps: 256\n"
)

#: (arguments, the option the message names); ``{tmp}`` is the test's folder, ``{hp:TEXT}`` a
#: hyperparameters file holding TEXT.
TRAIN_BAD = [
    (["--env", ENV, "--timesteps", "0"], "--timesteps"),
    (["--env", ENV, "--timesteps", "-100"], "--timesteps"),
    (["--env", ENV, "--timesteps", "inf"], "--timesteps"),
    (["--env", ENV, "--timesteps", "nan"], "--timesteps"),
    (["--env", ENV, "--timesteps", "2.5"], "--timesteps"),
    (["--env", ENV, "--timesteps", "1e13"], "--timesteps"),
    (["--env", ENV, "--timesteps", "many"], "--timesteps"),
    (["--env", ENV, "--timesteps"], "--timesteps"),
    (["--env", ENV, "--seed", "-1"], "--seed"),
    (["--env", ENV, "--seed", str(2**31)], "--seed"),
    (["--env", ENV, "--seed", "one"], "--seed"),
    (["--env", ENV, "--eval-freq", "0"], "--eval-freq"),
    (["--env", ENV, "--eval-freq", "inf"], "--eval-freq"),
    (["--env", ENV, "--eval-episodes", "0"], "--eval-episodes"),
    (["--env", ENV, "--eval-episodes", "100000"], "--eval-episodes"),
    (["--env", ENV, "--checkpoint-freq", "-5"], "--checkpoint-freq"),
    (["--env", ENV, "--checkpoint-freq", "0"], "--checkpoint-freq"),
    (["--env", ENV, "--hyperparams", "/nonexistent.yml"], "--hyperparams"),
    (["--env", ENV, "--hyperparams", "{tmp}"], "--hyperparams"),
    (["--env", ENV, "--hyperparams", "{hp:: [unclosed}"], "--hyperparams"),
    (["--env", ENV, "--hyperparams", "{hp:MinJerk/PointReach1D-v0: [1, 2]}"], "--hyperparams"),
    (["--env", ENV, "--hyperparams", "{hp:- a list}"], "--hyperparams"),
    (["--env", "MinJerk/NoSuchTask-v0"], "--env"),
    ([], "--env"),
    (["--env", ENV, "--preset", "no-such-preset"], "--preset"),
    (["--env", "MinJerk/ArmReach-v0", "--preset", "PointReach1D-v0-order2"], "--preset"),
    (["--env", ENV, "--gym-packages", "no_such_module_here"], "--gym-packages"),
    (["--env", ENV, "--out", "{tmp}/file"], "--out"),
    (["--env", ENV, "--out", "{tmp}/file/below"], "--out"),
    (["--env", ENV, "--out", "{tmp}", "--force"], "--force"),
    (["--resume", "{tmp}/nothing"], "--resume"),
    (["--resume", "{tmp}"], "--resume"),
    (["--resume", "{tmp}", "--seed", "1"], "--seed"),
    (["--resume", "{tmp}", "--force"], "--force"),
    (["--resume", "{tmp}", "--out", "{tmp}/x"], "--out"),
    (["--env", ENV, "--bogus"], "--bogus"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  n_timesteps: inf}"], "n_timesteps"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK.replace("256", "-5") + "}"], "n_timesteps"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  n_step: 64}"], "n_step"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  n_envs: 0}"], "n_envs"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  learning_rate: lin_x}"], "learning_rate"),
    (
        ["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  policy_kwargs: 'dict(net_arch=[8]'}"],
        "policy_kwargs",
    ),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  policy: NoPolicy}"], "policy"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  normalize: 3}"], "normalize"),
    (
        ["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  normalize: \"{'norm_ob': True}\"}"],
        "normalize",
    ),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  init_from: /nowhere}"], "init_from"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  critic_warmup: -1}"], "critic_warmup"),
    (["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  imitate: nobody}"], "imitate"),
    (
        ["--env", ENV, "--hyperparams", "{hp:" + BLOCK + "  env_kwargs: {no_such_kwarg: 1}}"],
        "env_kwargs",
    ),
]


def _fill(argv: list[str], tmp: Path) -> list[str]:
    out = []
    for arg in argv:
        if arg.startswith("{hp:"):
            arg = _hyperparams_file(tmp, arg[4:-1])
        out.append(arg.replace("{tmp}", str(tmp)))
    return out


@pytest.mark.parametrize(
    "argv, option", TRAIN_BAD, ids=[f"{i}-{option}" for i, (_, option) in enumerate(TRAIN_BAD)]
)
def test_train_refuses_a_bad_option_before_writing(tmp_path, capsys, argv, option):
    (tmp_path / "file").write_text("")
    argv = _fill(argv, tmp_path)
    before = sorted(tmp_path.rglob("*"))
    out = [] if "--out" in argv or "--resume" in argv else ["--out", str(tmp_path / "run")]
    code, _, err = run_main(train_cli.main, [*argv, *out, "--no-progress"], capsys)
    assert_refused(code, err, option)
    assert sorted(tmp_path.rglob("*")) == before  # no run folder, no file


def test_train_refuses_bad_options_in_a_subprocess_without_traceback(tmp_path):
    for argv, option in [
        (["--env", ENV, "--timesteps", "inf"], "--timesteps"),
        (["--env", ENV, "--hyperparams", "/nonexistent.yml"], "--hyperparams"),
        (["--env", ENV, "--preset", "no-such-preset"], "--preset"),
    ]:
        done = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "train.py"), *argv],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
            env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl"},
        )
        assert_refused(done.returncode, done.stderr, option)
        assert done.stdout == ""
    assert not list(tmp_path.iterdir())


FLOORS_BAD = [
    (["--episodes", "0"], "--episodes"),
    (["--episodes", "-3"], "--episodes"),
    (["--episodes", "many"], "--episodes"),
    (["--seed", "-1"], "--seed"),
    (["--seed", "x"], "--seed"),
    (["--json", "{tmp}"], "--json"),
    (["--json", "{tmp}/file/below.json"], "--json"),
    (["--bogus"], "--bogus"),
]
BENCH_ENVS_BAD = [
    (["--seconds", "0"], "--seconds"),
    (["--seconds", "-1"], "--seconds"),
    (["--seconds", "inf"], "--seconds"),
    (["--seconds", "nan"], "--seconds"),
    (["--seconds", "4000"], "--seconds"),
    (["--seconds", "soon"], "--seconds"),
    (["--rounds", "0"], "--rounds"),
    (["--rounds", "2.5"], "--rounds"),
    (["--json", "{tmp}"], "--json"),
    (["--json", "{tmp}/file/below.json"], "--json"),
]


@pytest.mark.parametrize(
    "main, argv, option",
    [(floors_cli.main, a, o) for a, o in FLOORS_BAD]
    + [(bench_envs_cli.main, a, o) for a, o in BENCH_ENVS_BAD]
    + [(seed_example_cli.main, ["--episodes", "3"], "--episodes")],
    ids=[f"floors {' '.join(a)}" for a, _ in FLOORS_BAD]
    + [f"bench_envs {' '.join(a)}" for a, _ in BENCH_ENVS_BAD]
    + ["seed_example --episodes"],
)
def test_other_commands_refuse_a_bad_option_before_work(tmp_path, capsys, main, argv, option):
    (tmp_path / "file").write_text("")
    before = sorted(tmp_path.rglob("*"))
    code, out, err = run_main(main, _fill(argv, tmp_path), capsys)
    assert_refused(code, err, option)
    assert out == ""  # no table started: nothing ran
    assert sorted(tmp_path.rglob("*")) == before


def test_floors_prints_the_absolute_path_it_wrote(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run_main(floors_cli.main, ["--episodes", "2", "--json", "f.json"], capsys)
    assert code == 0 and f"wrote {tmp_path / 'f.json'}" in out


# ---- run folders ------------------------------------------------------------------------------


@pytest.mark.slow
def test_resume_of_a_finished_run_writes_nothing(finished_run, capsys):
    before = snapshot(finished_run)
    for extra in ([], ["--timesteps", "256"], ["--timesteps", "100"]):
        code, out, err = run_main(train_cli.main, ["--resume", str(finished_run), *extra], capsys)
        assert code == 0, err
        assert "finished" in out and str(finished_run) in out
        assert snapshot(finished_run) == before  # same bytes, same modification times


@pytest.mark.slow
def test_resume_with_more_timesteps_continues(finished_run, capsys):
    argv = ["--resume", str(finished_run), "--timesteps", "512", *QUIET, "--no-evaluate"]
    code, out, err = run_main(train_cli.main, argv, capsys)
    assert code == 0, err
    assert f"wrote {finished_run}" in out
    info = json.loads((finished_run / "training.json").read_text())
    assert info["steps"] >= 512 and info["finished"]
    assert yaml.safe_load((finished_run / "config.yml").read_text())["n_timesteps"] == 512
    assert len((finished_run / "command.txt").read_text().splitlines()) == 2
    assert [p.name for p in (finished_run / "tb").iterdir()] == ["PPO_1"]  # one TensorBoard run


@pytest.mark.slow
def test_a_second_run_into_the_same_folder_is_refused(finished_run, tiny_files, capsys):
    before = snapshot(finished_run)
    argv = ["--env", ENV, "--hyperparams", str(tiny_files["hyperparams"])]
    code, _, err = run_main(train_cli.main, [*argv, "--out", str(finished_run), *QUIET], capsys)
    assert_refused(code, err, "--resume")
    assert "--force" in err and "256 of 256 steps, finished" in err
    assert snapshot(finished_run) == before


@pytest.mark.slow
def test_the_default_run_folder_is_not_overwritten(tiny_files, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # runs/ is in the current folder
    argv = ["--env", ENV, "--hyperparams", str(tiny_files["hyperparams"]), *QUIET]
    code, out, err = run_main(
        train_cli.main, [*argv, "--timesteps", "128", "--no-evaluate"], capsys
    )
    folder = tmp_path / "runs" / "PointReach1D-v0__seed0"
    assert code == 0, err
    assert f"-> {folder}" in out
    before = snapshot(folder)
    code, _, err = run_main(train_cli.main, argv, capsys)
    assert_refused(code, err, str(folder))
    assert snapshot(folder) == before


@pytest.mark.slow
def test_force_replaces_the_run(finished_run, tiny_files, capsys):
    argv = ["--env", ENV, "--hyperparams", str(tiny_files["hyperparams"]), "--timesteps", "128"]
    argv += ["--out", str(finished_run), "--force", *QUIET, "--no-evaluate"]
    code, out, err = run_main(train_cli.main, argv, capsys)
    assert code == 0, err
    assert "--force" in out and f"wrote {finished_run}" in out
    assert json.loads((finished_run / "training.json").read_text())["n_timesteps"] == 128
    assert len((finished_run / "command.txt").read_text().splitlines()) == 1
    assert [p.name for p in (finished_run / "tb").iterdir()] == ["PPO_1"]
    assert sorted(p.name for p in finished_run.parent.iterdir()) == ["run"]  # nothing aside


@pytest.mark.slow
def test_a_new_run_that_fails_before_its_first_model_leaves_no_folder(
    finished_run, tmp_path, capsys
):
    # an axis-shared policy cannot start from the tiny MLP: warm_start fails in build
    text = BLOCK.replace("PointReach1D", "PointReach2D") + (
        f"  policy: agents.policies.AxisSharedPolicy\n  init_from: {finished_run}\n"
        "  critic_warmup: null\n"
    )
    hyperparams = _hyperparams_file(tmp_path, text)
    argv = ["--env", "MinJerk/PointReach2D-v0", "--hyperparams", hyperparams, "--no-progress"]
    code, _, err = run_main(train_cli.main, [*argv, "--out", str(tmp_path / "new")], capsys)
    assert code == 1 and "no parameter" in err and "removed" in err
    assert not (tmp_path / "new").exists()
    # --force: the replaced run comes back as it was
    before = snapshot(finished_run)
    code, _, err = run_main(train_cli.main, [*argv, "--out", str(finished_run), "--force"], capsys)
    assert code == 1 and "put the run it replaced back" in err
    assert snapshot(finished_run) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hp.yml", "run"]


# ---- evaluation.json --------------------------------------------------------------------------


@pytest.mark.slow
def test_a_task_without_bars_claims_no_pass(tiny_files, tmp_path, capsys):
    folder = tmp_path / "nobars"
    argv = ["--env", ENV, "--hyperparams", str(tiny_files["hyperparams"]), "--preset"]
    argv += ["Tiny-no-bars", "--out", str(folder), *QUIET]
    code, out, err = run_main(train_cli.main, argv, capsys)
    assert code == 0, err
    assert f"wrote {folder / 'evaluation.json'}" in out
    result = json.loads((folder / "evaluation.json").read_text())
    assert result["bars"] == {} and result["all_bars_pass"] is None


@pytest.mark.slow
def test_a_task_with_bars_reports_each_and_their_verdict(finished_run):
    result = training.evaluate_bars(finished_run, episodes=4)
    assert set(result["bars"]) == {
        "endpoint_error_rel",
        "terminal_speed_rel",
        "success",
        "jerk_ratio",
    }
    assert result["all_bars_pass"] is all(b["pass"] for b in result["bars"].values())


# ---- model folders ----------------------------------------------------------------------------


@pytest.mark.slow
def test_missing_statistics_of_a_run_that_normalised_observations(finished_run, capsys):
    (finished_run / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl.*normalised observations"):
        agents.make("ppo", ENV, model=finished_run)
    argv = ["--env", ENV, "--agent", "ppo", "--model", str(finished_run), "--episodes", "2"]
    out = finished_run.parent / "e.json"
    code, _, err = run_main(evaluate_cli.main, [*argv, "--out", str(out)], capsys)
    assert code == 2 and "vecnormalize.pkl" in err and not out.exists()
    # --resume needs them too, and touches nothing
    before = snapshot(finished_run)
    code, _, err = run_main(
        train_cli.main, ["--resume", str(finished_run), "--timesteps", "512"], capsys
    )
    assert_refused(code, err, "vecnormalize.pkl")
    assert snapshot(finished_run) == before


@pytest.mark.slow
def test_truncated_or_incomplete_model_zip_is_named(finished_run, capsys):
    model = finished_run / "model.zip"
    data = model.read_bytes()
    model.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"corrupt PPO model .*model\.zip"):
        PPOAgent.load(finished_run)
    before = snapshot(finished_run)
    code, _, err = run_main(
        train_cli.main, ["--resume", str(finished_run), "--timesteps", "512"], capsys
    )
    assert_refused(code, err, "model.zip")
    assert snapshot(finished_run) == before
    # an archive without SB3's data member (the assertion SB3 would raise)
    model.write_bytes(data)
    with zipfile.ZipFile(model) as archive:
        members = {name: archive.read(name) for name in archive.namelist() if name != "data"}
    with zipfile.ZipFile(model, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match="no data in the archive"):
        PPOAgent.load(finished_run)
    model.write_bytes(data)
    (finished_run / "vecnormalize.pkl").write_bytes(b"\x80\x04 cut")
    with pytest.raises(ValueError, match="corrupt VecNormalize statistics"):
        PPOAgent.load(finished_run)


@pytest.mark.slow
def test_a_model_zip_path_stands_for_its_folder(finished_run, capsys):
    agent = agents.make("ppo", ENV, model=finished_run / "model.zip")
    assert agent.model_dir == finished_run
    with pytest.raises(ValueError, match="pass the folder"):
        PPOAgent.load(finished_run / "config.yml")
    out = finished_run.parent / "e.json"
    argv = ["--env", ENV, "--agent", "ppo", "--model", str(finished_run / "model.zip")]
    code, _, err = run_main(
        evaluate_cli.main, [*argv, "--episodes", "2", "--out", str(out)], capsys
    )
    assert code == 0, err
    assert out.is_file()


def test_a_config_without_its_task_is_refused(tmp_path):
    folder = tmp_path / "m"
    shutil.copytree(ROOT / "models" / "PointReach1D-v0", folder)
    assert check_model_folder(folder)[0] == folder
    (folder / "config.yml").write_text("seed: 0\n")
    with pytest.raises(ValueError, match=r"corrupt PPO config .*env_id"):
        check_model_folder(folder)


def test_a_new_run_stopped_during_set_up_leaves_no_folder(tmp_path, capsys, monkeypatch):
    """Ctrl-C (or SIGTERM) before training starts: status 130, the new folder removed."""

    def stopped(self, resume_from=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(training.TrainingRun, "build", stopped)
    hyperparams = _hyperparams_file(tmp_path, BLOCK)
    argv = ["--env", ENV, "--hyperparams", hyperparams, "--out", str(tmp_path / "run")]
    code, _, err = run_main(train_cli.main, [*argv, "--no-progress"], capsys)
    assert code == 130 and "removed" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hp.yml"]

"""Train a generic agent with rl-baselines3-zoo's own entry point and ship its run.

    python scripts/train_generic.py --agent generic_ppo --env MinJerk/PointReach1D-v0
    python scripts/train_generic.py --agent sac --env MinJerk/PointReach1D-v0 --seed 0
    python scripts/train_generic.py --agent sac --env MinJerk/PointReach1D-v0 \\
        --ship runs/zoo/sac/MinJerk-PointReach1D-v0_1 --wall-s 700   # ship a finished zoo run

Runs, on one torch thread,

    python -m rl_zoo3.train --algo <algo> --env <id> --gym-packages envs \\
        --conf-file hyperparams/<file>.yml -f <log folder> --seed <seed> --eval-freq -1 \\
        --num-threads 1

(``--eval-freq -1``: no periodic evaluation; the benchmark scores the policy), times it, and
copies what loading needs into ``models/<agent>/<id without namespace>/`` (``agents.generic``):
the model, its VecNormalize statistics, the zoo's ``config.yml`` and ``args.yml``, and
``training.yml`` (algo, env id, seed, steps, wall seconds, command), and ``curve.csv``, the
training curve from the run's monitor files (``agents.generic.monitor_curve``: median and mean
training-episode return over 64 spans of the run's steps). Each file is written atomically;
the zoo's own run folder (monitor logs) stays under ``--log-folder``.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from agents.generic import (  # noqa: E402
    GENERIC_ALGOS,
    TRAINING_RECORD_FILE,
    ZOO_ARGS_FILE,
    ZOO_CONFIG_FILE,
    check_zoo_run,
    monitor_curve,
    monitor_curve_text,
)
from agents.io import atomic_write, atomic_write_text  # noqa: E402
from agents.paths import CURVE_FILE, MODEL_FILE, MODELS_DIR, STATS_FILE, env_name  # noqa: E402
from agents.ppo import check_model_zip  # noqa: E402


def zoo_command(algo: str, env_id: str, conf_file: str, log_folder: str, seed: int) -> list[str]:
    """The zoo's command line that trains ``env_id`` from ``conf_file``."""
    return [
        *("python", "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id),
        *("--gym-packages", "envs", "--conf-file", conf_file, "-f", log_folder),
        *("--seed", str(seed), "--eval-freq", "-1", "--num-threads", "1"),
    ]


def latest_run(log_folder: Path, algo: str, env_id: str) -> Path:
    """The zoo's newest run folder of ``env_id`` under ``log_folder`` (``<Env-Id>_<n>``)."""
    prefix = env_id.replace("/", "-") + "_"
    runs = [
        path
        for path in (log_folder / algo).glob(prefix + "*")
        if path.name[len(prefix) :].isdigit()
    ]
    if not runs:
        raise FileNotFoundError(f"no zoo run of {env_id} under {log_folder / algo}")
    return max(runs, key=lambda path: int(path.name[len(prefix) :]))


def ship(
    run_dir: Path,
    agent: str,
    env_id: str,
    seed: int,
    wall_s: float,
    command: str,
    models: Path = MODELS_DIR,
) -> Path:
    """Copy a zoo run's model, statistics and records into ``models/<agent>/<task>/`` and
    write its ``training.yml`` and, from the run's monitor files, its ``curve.csv`` (a
    shipped folder's own ``curve.csv`` is copied; without either the target has none); the
    folder."""
    if not (wall_s > 0):
        raise ValueError(f"wall_s must be a positive number of seconds, got {wall_s}")
    run, _ = check_zoo_run(run_dir, agent, env_id)
    target = Path(models) / agent / env_name(env_id)
    copies = {MODEL_FILE: run.model, ZOO_CONFIG_FILE: run.config, ZOO_ARGS_FILE: run.args}
    if run.stats is not None:
        copies[STATS_FILE] = run.stats
    elif (target / STATS_FILE).exists():
        (target / STATS_FILE).unlink()
    for name, source in copies.items():
        data = source.read_bytes()
        atomic_write(target / name, lambda file, data=data: file.write(data), mode="wb")
    if any(Path(run_dir).glob("*.monitor.csv")):
        atomic_write_text(target / CURVE_FILE, monitor_curve_text(monitor_curve(run_dir)))
    elif (Path(run_dir) / CURVE_FILE).is_file():
        atomic_write_text(target / CURVE_FILE, (Path(run_dir) / CURVE_FILE).read_text())
    elif (target / CURVE_FILE).exists():
        (target / CURVE_FILE).unlink()
    steps = check_model_zip(target / MODEL_FILE)
    record = {
        "algo": GENERIC_ALGOS[agent].algo,
        "agent": agent,
        "env_id": env_id,
        "seed": seed,
        "steps": steps,
        "wall_s": round(float(wall_s), 1),
        "steps_per_s": round(steps / float(wall_s), 1),
        "command": command,
    }
    atomic_write_text(target / TRAINING_RECORD_FILE, yaml.safe_dump(record, sort_keys=False))
    return target


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--agent", required=True, choices=sorted(GENERIC_ALGOS))
    parser.add_argument("--env", required=True, help="a MinJerk id with a block in the file")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--log-folder", default="runs/zoo", help="the zoo's -f folder")
    parser.add_argument("--ship", type=Path, help="ship this finished zoo run (no training)")
    parser.add_argument("--wall-s", type=float, help="with --ship: the run's wall seconds")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    spec = GENERIC_ALGOS[args.agent]
    table = yaml.safe_load((ROOT / spec.conf_file).read_text())
    if args.env not in table:
        parser.error(f"--env {args.env!r} has no block in {spec.conf_file}")
    command = zoo_command(spec.algo, args.env, spec.conf_file, args.log_folder, args.seed)
    if args.ship is not None:
        if args.wall_s is None or not args.wall_s > 0:
            parser.error("--ship needs --wall-s, the run's positive wall time in seconds")
        run_dir, wall_s = args.ship, args.wall_s
    else:
        if args.wall_s is not None:
            parser.error("--wall-s goes with --ship")
        env = dict(os.environ, OMP_NUM_THREADS="1")
        started = time.perf_counter()
        subprocess.run([sys.executable, *command[1:]], cwd=ROOT, env=env, check=True)
        wall_s = time.perf_counter() - started
        run_dir = latest_run(ROOT / args.log_folder, spec.algo, args.env)
    target = ship(run_dir, args.agent, args.env, args.seed, wall_s, shlex.join(command))
    print(f"wrote {target.resolve()} ({wall_s:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

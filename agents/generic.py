"""Generic algorithms as agents: rl-baselines3-zoo runs of SB3's own policies.

``generic_ppo`` is SB3's ``PPO("MlpPolicy")`` and ``sac`` SB3's ``SAC("MlpPolicy")``, each
trained by the zoo from a file of zoo keys only (``hyperparams/generic_ppo.yml``,
``hyperparams/sac.yml``) with nothing of the project's policies or recipes. Their shipped runs
are ``models/<agent>/<id without namespace>/``:

=====================  =====================================================================
``model.zip``          the zoo's final model (``<Env-Id>.zip`` in the zoo's run folder)
``vecnormalize.pkl``   its VecNormalize statistics, when the block normalised
``config.yml``         the zoo's record of the block's hyperparameters
``args.yml``           the zoo's record of its command line (``env``, ``algo``, ``seed``)
``training.yml``       algo, env id, seed, steps, wall seconds and the command that trained it
``curve.csv``          the training curve from the zoo's monitor files (:func:`monitor_curve`)
=====================  =====================================================================

An agent applies to a task only where such a folder is shipped (:func:`shipped_folder`).
``agents.make("sac", env, model=DIR)`` loads another folder of that layout, or a zoo run folder
as the zoo writes it (``<log folder>/sac/<Env-Id>_<n>/``). The agent acts deterministically on
raw observations and applies the saved observation statistics itself when the run normalised
observations, as the ``ppo`` agent does (:class:`agents.ppo.PPOAgent`, whose ``predict`` it
shares). A run trained with ``env_wrapper: envs.wrappers.ReachFrame`` is scored on the raw
task too: the agent keeps each row's reach frame itself (fixed at the row's first step) and
reflects the observations it is given and the commands it returns. Model files are pickles:
load them only from trusted sources.
"""

from __future__ import annotations

import csv
import io
import json
import os
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from agents.paths import MODEL_FILE, MODELS_DIR, STATS_FILE, env_name
from agents.ppo import PPOAgent, check_model_zip, normalises_observations

#: The zoo's records of a run: its hyperparameters and its command line.
ZOO_CONFIG_FILE = "config.yml"
ZOO_ARGS_FILE = "args.yml"
#: The shipped run's training record (steps, wall time, command).
TRAINING_RECORD_FILE = "training.yml"
#: The columns of a shipped run's ``curve.csv``: the run's steps at the end of a bin, the
#: training episodes that ended in it, their median and mean return, the wall seconds.
MONITOR_CURVE_COLUMNS = ("steps", "episodes", "return_median", "return_mean", "wall_time")
#: Bins of a monitor curve: 64 equal spans of the run's steps (1.6% each).
MONITOR_CURVE_BINS = 64
#: The one ``env_wrapper`` a scored run may name: the agent applies it itself.
REACH_FRAME_WRAPPER = "envs.wrappers.ReachFrame"


@dataclass(frozen=True)
class GenericAlgo:
    """A generic agent: its zoo algorithm name, SB3 class and hyperparameter file."""

    agent: str
    algo: str
    sb3_class: str
    conf_file: str


#: The generic agents, in report order.
GENERIC_ALGOS = {
    spec.agent: spec
    for spec in (
        GenericAlgo("generic_ppo", "ppo", "PPO", "hyperparams/generic_ppo.yml"),
        GenericAlgo("sac", "sac", "SAC", "hyperparams/sac.yml"),
    )
}


def generic_algo(agent: str) -> GenericAlgo:
    """The :class:`GenericAlgo` of agent ``agent``; ValueError naming the valid ones."""
    if agent not in GENERIC_ALGOS:
        raise ValueError(f"agent must be one of {sorted(GENERIC_ALGOS)}, got {agent!r}")
    return GENERIC_ALGOS[agent]


def shipped_folder(agent: str, env_id: str | None, root: Path | None = None) -> Path | None:
    """``models/<agent>/<task>/`` when it holds a ``model.zip`` of a run on ``env_id`` itself
    (its ``args.yml`` names the id: another namespace's task of the same name gets none),
    else None."""
    generic_algo(agent)
    if not env_id:
        return None
    folder = Path(root if root is not None else MODELS_DIR) / agent / env_name(env_id)
    if not (folder / MODEL_FILE).is_file() or not (folder / ZOO_ARGS_FILE).is_file():
        return None
    try:
        trained_on = read_zoo_yaml(folder / ZOO_ARGS_FILE).get("env")
    except (OSError, ValueError):
        return None
    return folder if trained_on == env_id else None


class _ZooLoader(yaml.SafeLoader):
    """YAML's safe loader that also reads the zoo's ``OrderedDict`` records as dicts."""


_ZooLoader.add_constructor(
    "tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
    lambda loader, node: dict(loader.construct_sequence(node.value[0], deep=True)),
)


def read_zoo_yaml(path: str | os.PathLike) -> dict[str, Any]:
    """A zoo record (``config.yml``, ``args.yml``) as a dict; ValueError naming a bad file."""
    path = Path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_ZooLoader)  # noqa: S506 (safe loader)
    except (yaml.YAMLError, IndexError, TypeError, ValueError) as error:
        raise ValueError(f"corrupt zoo record {path}: {error}") from error
    if not isinstance(data, dict):
        raise ValueError(f"corrupt zoo record {path}: not a mapping")
    return data


@dataclass(frozen=True)
class ZooRun:
    """The files of one zoo run: model, statistics (or None), the two records."""

    model: Path
    stats: Path | None
    config: Path
    args: Path


def zoo_run_files(folder: str | os.PathLike, env_id: str) -> ZooRun:
    """The files of a run of ``env_id``: a shipped folder (``model.zip`` beside the records)
    or a zoo run folder (``<Env-Id>.zip`` beside ``<Env-Id>/``). FileNotFoundError naming
    what is missing."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"model folder {folder} does not exist")
    zoo_name = env_id.replace("/", "-")
    if (folder / MODEL_FILE).is_file():
        model, records = folder / MODEL_FILE, folder
    elif (folder / f"{zoo_name}.zip").is_file():
        model, records = folder / f"{zoo_name}.zip", folder / zoo_name
    else:
        raise FileNotFoundError(
            f"model folder {folder} has neither {MODEL_FILE} nor the zoo's {zoo_name}.zip"
        )
    for name in (ZOO_CONFIG_FILE, ZOO_ARGS_FILE):
        if not (records / name).is_file():
            raise FileNotFoundError(f"model folder {folder} has no {records / name}")
    stats = records / STATS_FILE
    return ZooRun(
        model,
        stats if stats.is_file() else None,
        records / ZOO_CONFIG_FILE,
        records / ZOO_ARGS_FILE,
    )


def check_zoo_run(folder: str | os.PathLike, agent: str, env_id: str) -> tuple[ZooRun, dict]:
    """The run's files and hyperparameters, checked before anything is unpickled: the records
    name ``env_id`` and the agent's algorithm, the archive is complete, and the statistics
    are there when the run normalised observations. FileNotFoundError / ValueError naming the
    file."""
    spec = generic_algo(agent)
    run = zoo_run_files(folder, env_id)
    args = read_zoo_yaml(run.args)
    if args.get("env") != env_id:
        raise ValueError(f"{run.args}: the run trained on {args.get('env')!r}, not {env_id!r}")
    if args.get("algo") != spec.algo:
        raise ValueError(f"{run.args}: the run is algo {args.get('algo')!r}, not {spec.algo!r}")
    if args.get("env_kwargs"):
        raise ValueError(
            f"{run.args}: the run trained with env_kwargs {args['env_kwargs']!r}; the agents "
            f"score the registered task, so a run must train on it as registered"
        )
    hyperparams = read_zoo_yaml(run.config)
    wrappers = ("env_wrapper", "frame_stack")
    wrapped = {key: hyperparams[key] for key in wrappers if key in hyperparams}
    if wrapped.get("env_wrapper") == REACH_FRAME_WRAPPER:
        wrapped.pop("env_wrapper")
    if any(value not in (None, False) for value in wrapped.values()):
        raise ValueError(
            f"{run.config}: the run trained on a wrapped task ({wrapped}); the agents act on "
            f"the registered task's own observations (or apply {REACH_FRAME_WRAPPER} "
            "themselves)"
        )
    check_model_zip(run.model)
    if normalises_observations(hyperparams) and run.stats is None:
        raise FileNotFoundError(
            f"model folder {folder} has no {STATS_FILE}, but its run normalised observations"
        )
    return run, hyperparams


def monitor_episodes(folder: str | os.PathLike) -> list[tuple[float, int, float]]:
    """(wall seconds, length, return) of every training episode in the SB3 Monitor files
    ``*.monitor.csv`` of ``folder`` (one per copy of the env), ordered by the time it ended;
    the seconds count from the first copy's start. FileNotFoundError / ValueError naming the
    folder or file."""
    files = sorted(Path(folder).glob("*.monitor.csv"))
    if not files:
        raise FileNotFoundError(f"{folder} has no *.monitor.csv files")
    ended = []
    starts = []
    for path in files:
        with path.open() as file:
            header = file.readline()
            if not header.startswith("#"):
                raise ValueError(f"{path}: not an SB3 Monitor file (no '#' header line)")
            starts.append(float(json.loads(header[1:])["t_start"]))
            for row in csv.DictReader(file):
                ended.append((starts[-1] + float(row["t"]), int(row["l"]), float(row["r"])))
    if not ended:
        raise ValueError(f"{folder}: its monitor files hold no finished episode")
    origin = min(starts)
    return sorted((t - origin, length, ret) for t, length, ret in ended)


def monitor_curve(
    folder: str | os.PathLike, bins: int = MONITOR_CURVE_BINS
) -> list[dict[str, float]]:
    """The training curve of a zoo run from its monitor files (:func:`monitor_episodes`): the
    steps of every copy together, cut into ``bins`` equal spans; per non-empty span the steps
    and wall seconds at its last episode's end and the median and mean return of its episodes
    (training episodes: the stochastic policy, exploration included)."""
    import numpy as np

    if bins < 1:
        raise ValueError(f"bins must be >= 1, got {bins}")
    wall, length, returns = (np.array(column) for column in zip(*monitor_episodes(folder)))
    steps = np.cumsum(length)
    which = np.minimum((steps * bins - 1) // steps[-1], bins - 1)
    rows = []
    for b in np.unique(which):
        inside = which == b
        last = np.flatnonzero(inside)[-1]
        rows.append(
            {
                "steps": int(steps[last]),
                "episodes": int(inside.sum()),
                "return_median": float(np.median(returns[inside])),
                "return_mean": float(np.mean(returns[inside])),
                "wall_time": float(wall[last]),
            }
        )
    return rows


def monitor_curve_text(rows: list[dict[str, float]]) -> str:
    """``rows`` of :func:`monitor_curve` as CSV text, numbers to 6 significant digits."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(MONITOR_CURVE_COLUMNS)
    for row in rows:
        writer.writerow(
            [row[k] if isinstance(row[k], int) else f"{row[k]:.6g}" for k in MONITOR_CURVE_COLUMNS]
        )
    return buffer.getvalue()


def _load_stats(path: Path, shape: tuple[int, ...]) -> Any:
    """The VecNormalize of ``path`` in evaluation mode; ValueError naming a corrupt file."""
    try:
        with open(path, "rb") as handle:
            normalizer = pickle.load(handle)
        normalizer.training = False
        if getattr(normalizer, "norm_obs", False) and normalizer.obs_rms.mean.shape != shape:
            raise ValueError(f"its observation moments do not have the policy's shape {shape}")
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError) as error:
        raise ValueError(f"corrupt VecNormalize statistics {path}: {error}") from error
    return normalizer


class GenericAgent(PPOAgent):
    """A zoo-trained SB3 policy (PPO or SAC) with SB3's ``predict`` on raw observations."""

    name = "generic"

    @classmethod
    def load_generic(
        cls,
        agent: str,
        env_id: str | None,
        model: str | os.PathLike | None = None,
        device: str = "cpu",
    ) -> GenericAgent:
        """Load ``model`` (default: the shipped folder of ``env_id``) for agent ``agent``."""
        spec = generic_algo(agent)
        if not env_id:
            raise ValueError(f"agent {agent!r} needs a task with a registered id")
        folder = Path(model) if model is not None else shipped_folder(agent, env_id)
        if folder is None:
            raise FileNotFoundError(f"no shipped {agent} run for {env_id!r}")
        run, hyperparams = check_zoo_run(folder, agent, env_id)
        import stable_baselines3
        import torch

        torch.set_num_threads(1)
        try:
            sb3 = getattr(stable_baselines3, spec.sb3_class).load(run.model, device=device)
        except (zipfile.BadZipFile, ValueError, KeyError, EOFError, RuntimeError) as error:
            raise ValueError(f"corrupt {spec.sb3_class} model {run.model}: {error}") from error
        shape = tuple(sb3.observation_space.shape)
        normalizer = _load_stats(run.stats, shape) if run.stats is not None else None
        loaded = cls(sb3, normalizer, env_id, {}, folder)
        loaded.name = agent
        if hyperparams.get("env_wrapper") == REACH_FRAME_WRAPPER:
            import gymnasium as gym

            from envs.tasks import family_of

            probe = gym.make(env_id)  # agents.registry.task_config would close an import cycle
            config = probe.unwrapped.config
            probe.close()
            if family_of(config) != "point":
                raise ValueError(f"{run.config}: {REACH_FRAME_WRAPPER} needs a point-mass task")
            loaded.frame_layout = (config.dim, config.cost_order)
        return loaded

    #: (dim, blocks) of a run trained in the reach's frame (``ReachFrame``), else None.
    frame_layout: tuple[int, int] | None = None
    _frames: Any = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """As :meth:`PPOAgent.predict`; a reach-frame run's observations and commands are
        reflected by each row's frame, fixed at the row's first step (time to go 1)."""
        if self.frame_layout is None:
            return super().predict(observation, state, episode_start, deterministic)
        import numpy as np

        from envs.wrappers import reach_frame, reflect_errors

        dim, blocks = self.frame_layout
        observation = np.asarray(observation, dtype=np.float32)
        single = observation.ndim == 1
        rows = observation[None] if single else observation
        clock = blocks * dim  # the time to go, then the control step, in fractions of D
        starts = rows[:, clock] > 1.0 - 0.5 * rows[:, clock + 1]
        if self._frames is None or len(self._frames) != len(rows):
            self._frames = np.repeat(np.eye(dim)[None], len(rows), axis=0)
            starts = np.ones(len(rows), dtype=bool)
        for i in np.flatnonzero(starts):
            self._frames[i] = reach_frame(rows[i, :dim])
        seen = reflect_errors(rows, self._frames, dim, blocks).astype(np.float32)
        action, state = super().predict(
            seen[0] if single else seen, state, episode_start, deterministic
        )
        commands = np.einsum("bij,bj->bi", self._frames, np.atleast_2d(action))
        return (commands[0] if single else commands).astype(np.float32), state


def _check_spaces(loaded: GenericAgent, env: Any) -> None:
    """ValueError unless the run's observation and action shapes are the task's."""
    import gymnasium as gym

    made = gym.make(env) if isinstance(env, str) else None
    try:
        task = made if made is not None else env
        for name in ("observation_space", "action_space"):
            theirs = tuple(getattr(loaded.model, name).shape)
            ours = tuple(getattr(task, f"single_{name}", getattr(task, name)).shape)
            if theirs != ours:
                raise ValueError(
                    f"model {loaded.model_dir} has {name} of shape {theirs}; "
                    f"{task.spec.id} has {ours}"
                )
    finally:
        if made is not None:
            made.close()


def build_generic(agent: str):
    """The registry's builder of agent ``agent``: ``(config, env, model=None, device="cpu")``."""
    generic_algo(agent)

    def build(config: Any, env: Any, **options: Any) -> GenericAgent:
        unknown = set(options) - {"model", "device"}
        if unknown:
            raise ValueError(
                f"agent {agent!r} takes model=DIR and device=..., got {sorted(unknown)}"
            )
        env_id = env if isinstance(env, str) else getattr(getattr(env, "spec", None), "id", None)
        loaded = GenericAgent.load_generic(agent, env_id, **options)
        _check_spaces(loaded, env)
        return loaded

    return build

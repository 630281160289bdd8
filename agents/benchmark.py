"""The benchmark's jobs: (task, agent, seed, episodes) -> a result file, run locally or on Slurm.

A job is a pure function of its fields; its result is written atomically to
``<out>/jobs/<task>__<agent>__s<seed>__n<episodes>.json`` (trajectories beside it as ``.npz``,
written first), so a rerun skips jobs whose JSON exists and a killed job leaves nothing. A
``ppo`` job carries a digest of its policy files, and the JSON records the job: a result
written for another job of the same name (a retrained policy) is redone, not reused.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import importlib
import json
import os
import signal
import sys
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.generic import GENERIC_ALGOS, shipped_folder
from agents.io import atomic_write, atomic_write_json

LAUNCHERS = ("local", "submitit")


@dataclass(frozen=True)
class Job:
    """One evaluation: ``agent`` on ``episodes`` episodes of ``env_id`` from ``seed``."""

    env_id: str
    agent: str
    seed: int
    episodes: int
    model: str | None = None
    gym_packages: tuple[str, ...] = ()  # imported by the worker; not part of the identity
    model_digest: str | None = None  # of the policy files (``model_digest``), for ppo
    code_digest: str | None = None  # of the source of the modules that define the task

    def identity(self) -> dict[str, Any]:
        """What decides the job's result: task, agent, seed, episodes, policy and code."""
        fields = asdict(self)
        del fields["gym_packages"]
        return json.loads(json.dumps(fields))

    @property
    def stem(self) -> str:
        task = self.env_id.split("/")[-1]
        return f"{task}__{self.agent}__s{self.seed}__n{self.episodes}"

    def result_path(self, out_dir: Path) -> Path:
        return Path(out_dir) / "jobs" / f"{self.stem}.json"

    def trajectories_path(self, out_dir: Path) -> Path:
        return Path(out_dir) / "jobs" / f"{self.stem}.npz"


def import_packages(packages: Iterable[str]) -> list[str]:
    """Import ``envs`` and extra modules that register tasks; return the ids they added.

    The modules are found as Python finds them, and in the current folder: a user's
    ``my_tasks.py`` beside them needs no ``PYTHONPATH``.
    """
    import envs  # noqa: F401  (registers the suite)

    packages = list(packages)
    here = os.getcwd()
    if packages and here not in sys.path and "" not in sys.path:
        sys.path.append(here)
    before = set(gym.registry)
    for name in packages:
        importlib.import_module(name)
    return sorted(set(gym.registry) - before)


def reference_model(env_id: str, root: Path | None = None) -> Path | None:
    """The shipped PPO policy folder of a task, if there is one (``models/<task>/``)."""
    from agents.paths import MODELS_DIR

    base = Path(root) if root is not None else MODELS_DIR
    folder = base / env_id.split("/")[-1]
    return folder if (folder / "model.zip").exists() else None


def policy_folder(agent: str, env_id: str) -> Path | None:
    """The shipped policy folder a job of ``agent`` on ``env_id`` evaluates: ``ppo``'s
    reference policy, a generic agent's zoo run (``agents.generic.shipped_folder``); None
    where none is shipped (the job is not planned)."""
    if agent in GENERIC_ALGOS:
        return shipped_folder(agent, env_id)
    return reference_model(env_id)


#: The files of a run folder that decide a policy's actions.
POLICY_FILES = ("model.zip", "vecnormalize.pkl")


def model_digest(folder: str | Path) -> str:
    """SHA-256 (first 16 hex digits) of a policy folder's model and normalisation files."""
    digest = hashlib.sha256()
    for name in POLICY_FILES:
        path = Path(folder) / name
        if path.is_file():
            digest.update(name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def is_current(job: Job, out_dir: str | Path) -> bool:
    """Whether ``out_dir`` holds a result written by this very job (same fields, same policy)."""
    path = job.result_path(Path(out_dir))
    if not path.exists():
        return False
    try:
        recorded = json.loads(path.read_text()).get("job")
    except (OSError, ValueError):
        return False
    if not isinstance(recorded, dict):
        return False
    recorded = {key: value for key, value in recorded.items() if key != "gym_packages"}
    return recorded == job.identity()


#: Parts of ``agents`` that do not decide a job's result (the command lines, the report drawn
#: from the results, training): left out of the code digest, so editing them reruns no job.
NOT_IN_CODE_DIGEST = ("agents/cli/", "agents/training/", "agents/report/")


def code_digest(modules: Iterable[str]) -> str:
    """SHA-256 (first 16 hex digits) of the source files of the packages ``modules`` belong
    to (``envs`` and ``agents`` for the suite, less ``NOT_IN_CODE_DIGEST``; a user's module for
    their tasks)."""
    digest = hashlib.sha256()
    for name in sorted(set(modules)):
        module = sys.modules.get(name) or importlib.import_module(name)
        origin = getattr(module, "__file__", None)
        if origin is None:
            continue
        origin = Path(origin)
        files = sorted(origin.parent.rglob("*.py")) if origin.name == "__init__.py" else [origin]
        for path in files:
            relative = f"{name}/{path.relative_to(origin.parent).as_posix()}"
            if relative.startswith(NOT_IN_CODE_DIGEST):
                continue
            digest.update(str(path.relative_to(origin.parent)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _spec_digest(env_id: str, source_digest: str) -> str:
    """The code digest of a task: its modules' source and its registration (entry point,
    kwargs, horizon), so a task re-registered with other settings is a new job."""
    spec = gym.spec(env_id)
    entry = spec.entry_point if isinstance(spec.entry_point, str) else repr(spec.entry_point)
    text = json.dumps(
        [source_digest, entry, spec.kwargs, spec.max_episode_steps], sort_keys=True, default=repr
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _task_modules(env_id: str) -> list[str]:
    """The modules whose code decides a task's episodes: the suite's and the entry point's."""
    entry = gym.spec(env_id).entry_point
    names = ["envs", "agents"]
    if isinstance(entry, str):
        names.append(entry.split(":")[0].split(".")[0])
    else:
        names.append(entry.__module__.split(".")[0])
    return names


def plan_jobs(
    env_ids: Sequence[str],
    episodes: int,
    seed: int,
    agent_names: Sequence[str] | None = None,
    gym_packages: Sequence[str] = (),
) -> list[Job]:
    """Every agent that applies to every task (``ppo`` where a reference policy exists,
    ``generic_ppo`` and ``sac`` where their zoo run is shipped)."""
    from agents.registry import agents_for

    import_packages(gym_packages)
    jobs = []
    digests: dict[tuple[str, ...], str] = {}
    for env_id in env_ids:
        modules = tuple(_task_modules(env_id))
        if modules not in digests:
            digests[modules] = code_digest(modules)
        task_digest = _spec_digest(env_id, digests[modules])
        for name in agents_for(env_id):
            if agent_names is not None and name not in agent_names:
                continue
            model = digest = None
            if name == "ppo" or name in GENERIC_ALGOS:
                folder = policy_folder(name, env_id)
                if folder is None:
                    continue
                model, digest = str(folder), model_digest(folder)
            jobs.append(
                Job(
                    env_id,
                    name,
                    seed,
                    episodes,
                    model,
                    tuple(gym_packages),
                    digest,
                    task_digest,
                )
            )
    return jobs


def run_job(job: Job, out_dir: str | Path) -> str:
    """Evaluate one job and write its result files; returns the JSON path."""
    import agents
    from agents.evaluation import evaluate

    import_packages(job.gym_packages)
    kwargs = {"model": job.model} if job.model else {}
    agent = agents.make(job.agent, job.env_id, **kwargs)
    env_kwargs = getattr(agent, "env_kwargs", None) or None  # a policy's training task
    result = evaluate(agent, job.env_id, job.episodes, job.seed, env_kwargs, agent_name=job.agent)
    out_dir = Path(out_dir)
    if result.trajectories:
        atomic_write(
            job.trajectories_path(out_dir),
            lambda file: np.savez_compressed(file, **result.trajectories),
            mode="wb",
        )
    data = result.to_json()
    data["job"] = asdict(job)
    atomic_write_json(job.result_path(out_dir), data)
    return str(job.result_path(out_dir))


def _run_job_args(args: tuple[Job, str]) -> str:
    return run_job(*args)


def run_jobs(
    jobs: Sequence[Job],
    out_dir: str | Path,
    launcher: str = "local",
    force: bool = False,
    workers: int = 2,
    submitit_options: dict[str, Any] | None = None,
    progress: bool = True,
) -> tuple[list[Job], list[Job]]:
    """Run the jobs without a current result (``is_current``; all with ``force``); returns
    (ran, skipped)."""
    if launcher not in LAUNCHERS:
        raise ValueError(f"launcher must be one of {list(LAUNCHERS)}, got {launcher!r}")
    out_dir = Path(out_dir)
    todo = [job for job in jobs if force or not is_current(job, out_dir)]
    skipped = [job for job in jobs if job not in todo]
    if not todo:
        return [], skipped
    bar = _progress_bar(len(todo), progress)
    if launcher == "local":
        if workers <= 1:
            for job in todo:
                run_job(job, out_dir)
                bar.update(1)
        else:
            _run_pool(todo, out_dir, workers, bar)
    else:
        _run_submitit(todo, out_dir, submitit_options or {}, bar)
    bar.close()
    return todo, skipped


def _worker_init(parent: int) -> None:
    """Worker set-up: leave Ctrl-C to the parent, and die with it (SIGKILL included)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _run_pool(jobs: Sequence[Job], out_dir: Path, workers: int, bar) -> None:
    """Run jobs in worker processes; on any exit but success the workers are killed at once.

    A worker left running would go on writing results after its parent stopped; killing it
    loses nothing, since a result is written atomically or not at all.
    """
    pool = ProcessPoolExecutor(
        max_workers=workers, initializer=_worker_init, initargs=(os.getpid(),)
    )
    try:
        futures = [pool.submit(run_job, job, str(out_dir)) for job in jobs]
        for future in as_completed(futures):
            future.result()
            bar.update(1)
    except BaseException:
        # The executor keeps its processes in a private mapping: stop them without waiting
        # for the jobs they are running (shutdown alone would wait for them).
        for process in list(getattr(pool, "_processes", {}).values()):
            process.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


class OutputBusy(RuntimeError):
    """Another benchmark holds the output folder's lock."""


@contextlib.contextmanager
def output_lock(out_dir: str | Path):
    """Hold ``<out_dir>/.benchmark.lock`` for the duration of a run; refuse a second run.

    The lock is an advisory ``flock`` released by the kernel when the process ends, so a
    killed run leaves no stale lock. Raises :class:`OutputBusy` if another process holds it.
    """
    import fcntl

    path = Path(out_dir) / ".benchmark.lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            if error.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise OutputBusy(
                f"another benchmark ({holder}) is writing to {Path(out_dir).resolve()}; "
                "wait for it to finish or pass another --out"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}")
        handle.flush()
        try:
            yield path
        finally:
            handle.seek(0)
            handle.truncate()
            fcntl.flock(handle, fcntl.LOCK_UN)


def _run_submitit(jobs: Sequence[Job], out_dir: Path, options: dict[str, Any], bar) -> None:
    try:
        import submitit
    except ImportError as error:  # pragma: no cover - depends on the extra
        raise RuntimeError(
            "--launcher submitit needs the cluster extra: pip install 'minjerk-bench[cluster]'"
        ) from error
    options = dict(options)
    cluster = options.pop("cluster", None)
    executor = submitit.AutoExecutor(folder=str(out_dir / "submitit"), cluster=cluster)
    executor.update_parameters(**options)
    submitted = executor.map_array(run_job, list(jobs), [str(out_dir)] * len(jobs))
    for job in submitted:
        job.result()
        bar.update(1)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, enabled: bool):
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc="benchmark jobs", unit="job")


def load_results(jobs: Sequence[Job], out_dir: str | Path) -> list[dict[str, Any]]:
    """The result JSON of each job (in job order)."""
    import json

    return [json.loads(job.result_path(Path(out_dir)).read_text()) for job in jobs]

"""PPO on the variant tasks beside the analytic agents and the floor, on the same episodes.

:func:`variant_comparison` runs, on episodes j = 0..N-1 seeded ``seed + j`` (by default the
100 held-out episodes of the bars), one or more PPO run folders (training seeds) of a variant
task, the family's reference agent (the exact optimum ``optimal`` on the point mass, its
counterpart ``informed`` on the arm), ``feedback`` and the task's jerk floor
(``agents.floors``). :data:`VARIANT_BARS` holds the bars of a learned policy on them, chosen by
the task's family and variants, never by its id:

- point mass, target jump: median jerk ratio <= 1.2 x the optimum's median, success >= 95%;
- point mass, pushes: median jerk ratio <= 1.1 x the optimum's median, success >= 95%;
- arm, either variant: median jerk ratio <= 1.25 x ``informed``'s median, success >= 95%,
  median endpoint error <= 5 mm.

With several run folders each bar is reported as the mean and 95% interval over the seeds
(Student's t), and passes when the mean does.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.floors import FLOORS
from agents.rollouts import baseline_records, run_episodes
from agents.training.bars import BENCHMARK_SEED, interval95, summarise
from envs import checks
from envs.tasks import task_spec

#: The analytic agent a family's learned policy is compared with.
REFERENCE_AGENT = {"point": "optimal", "arm": "informed"}
#: (family, variant) -> (jerk limit as a multiple of the reference's median, least success,
#: largest median endpoint error in m or None).
VARIANT_BARS = {
    ("point", "target_jump"): (1.2, 0.95, None),
    ("point", "perturbation"): (1.1, 0.95, None),
    ("arm", "target_jump"): (1.25, 0.95, 0.005),
    ("arm", "perturbation"): (1.25, 0.95, 0.005),
}
#: The medians (and means) of an agent's episodes that the comparison reports.
ROW_KEYS = ("jerk_ratio", "jerk_ratio_mean", "success", "endpoint_error", "endpoint_error_rel")


def _row(records: Sequence[dict]) -> dict[str, float]:
    summary = summarise(records)
    return {key: summary[key] for key in ROW_KEYS}


def variant_comparison(
    env_id: str,
    model_dirs: Sequence[str | os.PathLike],
    episodes: int = 100,
    seed: int = BENCHMARK_SEED,
) -> dict[str, Any]:
    """The agents' and each PPO run's medians on the same episodes, the floor and the bars.

    ValueError for a task without variants or with none of :data:`VARIANT_BARS`, or no run.
    """
    from agents.ppo import PPOAgent

    episodes = checks.integer("episodes", episodes, 1)
    seed = checks.integer("seed", seed, 0)
    spec = task_spec(env_id)
    keys = [(spec.family, v) for v in spec.variants if (spec.family, v) in VARIANT_BARS]
    if not keys:
        raise ValueError(
            f"{env_id} has no variant with bars ({sorted(VARIANT_BARS)}); variants: {spec.variants}"
        )
    if not model_dirs:
        raise ValueError("model_dirs must name at least one PPO run folder")
    reference = REFERENCE_AGENT[spec.family]
    rows: dict[str, Any] = {
        name: _row(baseline_records(name, env_id, episodes, seed))
        for name in (reference, "feedback")
    }
    floor = FLOORS[keys[0][1]][1](env_id, episodes, seed)
    rows["floor"] = {"jerk_ratio": float(np.median(floor)), "jerk_ratio_mean": float(floor.mean())}
    runs = []
    for folder in model_dirs:
        agent = PPOAgent.load(folder, env_id=env_id)
        memory = agent.memory_config is not None  # the run reads the event memory
        records = run_episodes(agent, env_id, episodes, seed)
        runs.append({"model": str(folder), "memory": memory, **_row(records)})
    ratio_limit, least_success, most_error = VARIANT_BARS[keys[0]]
    reference_median = rows[reference]["jerk_ratio"]
    bars = {}
    checks_ = [
        (
            "jerk_ratio_to_" + reference,
            [r["jerk_ratio"] / reference_median for r in runs],
            ratio_limit,
            False,
        ),
        ("success", [r["success"] for r in runs], least_success, True),
    ]
    if most_error is not None:
        checks_.append(("endpoint_error_m", [r["endpoint_error"] for r in runs], most_error, False))
    for name, values, limit, at_least in checks_:
        mean, half = interval95(values)
        bars[name] = {
            "values": values,
            "mean": mean,
            "ci95": half,
            "limit": limit,
            "pass": bool(mean >= limit if at_least else mean <= limit),
        }
    return {
        "env": env_id,
        "episodes": episodes,
        "seed": seed,
        "reference": reference,
        "agents": rows,
        "ppo": runs,
        "bars": bars,
    }


def variant_table(results: Sequence[dict[str, Any]]) -> str:
    """Markdown: per task, median jerk ratio (success, median endpoint error) of each agent."""
    lines = [
        "| task | PPO | `optimal` / `informed` | `feedback` | floor | bars |",
        "|---|---|---|---|---|---|",
    ]
    for result in results:
        ppo = result["ppo"]
        jerk = interval95([r["jerk_ratio"] for r in ppo])
        success = interval95([r["success"] for r in ppo])
        error = interval95([r["endpoint_error"] for r in ppo])
        seeds = f", {len(ppo)} seeds" if len(ppo) > 1 else ""
        kinds = {"memory" if r.get("memory") else "memoryless" for r in ppo}
        cell = (
            f"{_pm(jerk, '.3f')} ({_pm((100 * success[0], 100 * success[1]), '.0f')}%, "
            f"{_pm((1000 * error[0], 1000 * error[1]), '.2g')} mm; {'/'.join(sorted(kinds))}"
            f"{seeds})"
        )
        agents = result["agents"]
        ref = agents[result["reference"]]
        fb = agents["feedback"]
        verdict = ", ".join(
            f"{name} {bar['mean']:.3g} {'>=' if name == 'success' else '<='} {bar['limit']:g}: "
            f"{'yes' if bar['pass'] else 'no'}"
            for name, bar in result["bars"].items()
        )
        lines.append(
            f"| {result['env']} | {cell} | `{result['reference']}` {ref['jerk_ratio']:.3f} "
            f"({100 * ref['success']:.0f}%) | {fb['jerk_ratio']:.3f} ({100 * fb['success']:.0f}%) "
            f"| {agents['floor']['jerk_ratio']:.3f} | {verdict} |"
        )
    return "\n".join(lines)


def _pm(value: tuple[float, float], spec: str) -> str:
    mean, half = value
    return format(mean, spec) if math.isnan(half) else f"{mean:{spec}} +- {half:{spec}}"

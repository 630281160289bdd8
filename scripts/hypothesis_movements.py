"""The movements of each cost's optimum and of PPO trained on it, scored under every cost.

    python scripts/hypothesis_movements.py          # results/hypotheses.md, .json and the figure

On ``ArmReach-TorqueChange-v0`` (the 8 centre-out reaches and a lateral reach across the body,
given by ``reset(options=...)``) it runs ``min_jerk``, ``min_torque_change``, the PPO policy
trained on the torque-change task and the one trained on ``ArmReach-v0`` (jerk); on
``PointReach1D-Variance-v0`` (a 10 cm reach in 0.5 s, 100 seeded episodes of its command
noise) ``min_jerk``, ``min_variance``, ``optimal`` and its PPO policy. Each movement is
scored by path curvature (max distance from the start-target chord over its length),
r = peak / mean speed and every cost's ratio to its optimum (``info["metrics"]``). The figure
(``results/figures/hypotheses_movements.png``) shows the hand paths and speed profiles side by
side. Deterministic (seeded episodes, deterministic policies); about a minute.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import gymnasium as gym  # noqa: E402
import torch  # noqa: E402

import agents  # noqa: E402
from agents.io import atomic_write_text  # noqa: E402
from agents.ppo import PPOAgent  # noqa: E402
from envs import hypotheses as hy  # noqa: E402

ARM_ID = "MinJerk/ArmReach-TorqueChange-v0"
POINT_ID = "MinJerk/PointReach1D-Variance-v0"
#: The lateral reach (m): 30 cm along x at y = 0.45 m in front of the body, as in
#: scripts/hypotheses.py.
LATERAL = ([-0.15, 0.45], [0.15, 0.45])
POINT_REACH = {"start": [0.0], "target": [0.1], "duration": 0.5}
POINT_EPISODES = 100
#: (label, agent name, agent options) on each task.
ARM_AGENTS = (
    ("min jerk", "min_jerk", {}),
    ("min torque change", "min_torque_change", {}),
    ("PPO (torque change)", "ppo", {}),
    ("PPO (jerk, ArmReach-v0)", "models/ArmReach-v0", {}),
)
POINT_AGENTS = (
    ("min jerk", "min_jerk", {}),
    ("min variance (open loop)", "min_variance", {}),
    ("optimal (LQ, noise)", "optimal", {}),
    ("PPO (variance)", "ppo", {}),
)
KEYS = ("jerk_ratio", "torque_change_ratio", "variance_ratio", "success", "endpoint_error")


def _episode(env, agent, seed, options):
    obs, _ = env.reset(seed=seed, options=options)
    done = False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return info


def _movement(info) -> dict:
    trajectory, metrics = info["trajectory"], info["metrics"]
    rows = np.isfinite(trajectory["t"])
    pos, vel = trajectory["pos"][rows], trajectory["vel"][rows]
    out = {key: float(metrics[key]) for key in KEYS if key in metrics}
    if pos.shape[1] > 1:
        out["curvature"] = hy.path_curvature(pos)
    out["r"] = hy.peak_to_mean_speed(vel, metrics["duration"], metrics["amplitude"])
    out["t"] = trajectory["t"][rows].tolist()
    out["pos"] = pos.tolist()
    out["speed"] = np.linalg.norm(vel, axis=1).tolist()
    return out


def arm_reaches(env) -> list[tuple[str, dict]]:
    """(label, reset options) of the task's centre-out reaches and the lateral one."""
    config = env.unwrapped.config
    rows = [
        (f"centre-out {45 * k} deg", {"target": target.tolist()})
        for k, target in enumerate(config.centre_out_targets())
    ]
    rows.append(("lateral 30 cm", {"start": LATERAL[0], "target": LATERAL[1]}))
    return rows


def _agent(name: str, env, options: dict):
    """The agent ``name``, or the PPO policy of a ``models/`` folder run on another task."""
    if name.startswith("models/"):
        return PPOAgent.load(Path(__file__).resolve().parents[1] / name)
    return agents.make(name, env, **options)


def run_arm() -> dict:
    env = gym.make(ARM_ID)
    out: dict = {}
    for label, name, options in ARM_AGENTS:
        agent = _agent(name, env, options)
        out[label] = {reach: _movement(_episode(env, agent, 0, o)) for reach, o in arm_reaches(env)}
    return out


def run_point() -> dict:
    env = gym.make(POINT_ID)
    out: dict = {}
    for label, name, options in POINT_AGENTS:
        agent = _agent(name, env, options)
        episodes = [_movement(_episode(env, agent, s, POINT_REACH)) for s in range(POINT_EPISODES)]
        keys = ("r", "jerk_ratio", "variance_ratio", "endpoint_error")
        summary = {key: float(np.median([e[key] for e in episodes])) for key in keys}
        summary["success"] = float(np.mean([e["success"] for e in episodes]))
        summary["t"], summary["speed"] = episodes[0]["t"], episodes[0]["speed"]
        out[label] = summary
    return out


def markdown(arm: dict, point: dict) -> str:
    lines = [
        "# The cost hypotheses' movements",
        "",
        "Written by `python scripts/hypothesis_movements.py`; docs/hypotheses.md explains it.",
        "",
        f"## `{ARM_ID}`: one episode per reach",
        "",
        "| agent | reach | curvature | r | jerk ratio | torque-change ratio | endpoint (mm) |"
        " success |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, reaches in arm.items():
        for reach, m in reaches.items():
            lines.append(
                f"| {label} | {reach} | {m['curvature']:.4f} | {m['r']:.3f} | {m['jerk_ratio']:.3f}"
                f" | {m['torque_change_ratio']:.3f} | {1e3 * m['endpoint_error']:.2f}"
                f" | {m['success']:.0f} |"
            )
    lines += ["", "Medians over the 8 centre-out reaches:", ""]
    lines += ["| agent | curvature | r | jerk ratio | torque-change ratio | success |"]
    lines += ["|---|---|---|---|---|---|"]
    for label, reaches in arm.items():
        rows = [m for reach, m in reaches.items() if reach.startswith("centre")]
        med = {k: float(np.median([m[k] for m in rows])) for k in rows[0] if k in _SCALARS}
        lines.append(
            f"| {label} | {med['curvature']:.4f} | {med['r']:.3f} | {med['jerk_ratio']:.3f}"
            f" | {med['torque_change_ratio']:.3f} | {np.mean([m['success'] for m in rows]):.0%} |"
        )
    lines += [
        "",
        f"## `{POINT_ID}`: a 10 cm reach in 0.5 s, {POINT_EPISODES} seeded episodes",
        "",
        "| agent | r | jerk ratio | variance ratio | endpoint (mm) | success |",
        "|---|---|---|---|---|---|",
    ]
    for label, m in point.items():
        lines.append(
            f"| {label} | {m['r']:.3f} | {m['jerk_ratio']:.3f} | {m['variance_ratio']:.3f}"
            f" | {1e3 * m['endpoint_error']:.3f} | {m['success']:.0%} |"
        )
    lines += ["", "Medians, success as a fraction; r of the minimum-jerk reach is 1.875.", ""]
    return "\n".join(lines)


_SCALARS = ("curvature", "r", "jerk_ratio", "torque_change_ratio", "success")


def figure(path: Path, arm: dict, point: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(18, 4.5))
    paths, lateral, speeds, profiles = axes
    styles = dict(zip(arm, ("0.6", "C0", "C2", "C1")))
    for label, reaches in arm.items():
        for reach, m in reaches.items():
            ax = lateral if reach.startswith("lateral") else paths
            pos = 100 * np.asarray(m["pos"])
            ax.plot(
                *pos.T,
                color=styles[label],
                lw=1.3,
                label=label if reach == "centre-out 0 deg" else None,
            )
        lat = reaches["lateral 30 cm"]
        lateral.plot([], [], color=styles[label], label=label)
        speeds.plot(lat["t"], lat["speed"], color=styles[label], label=label)
    paths.set(xlabel="x (cm)", ylabel="y (cm)", title="arm, centre-out 10 cm")
    lateral.set(xlabel="x (cm)", ylabel="y (cm)", title="arm, lateral 30 cm")
    speeds.set(xlabel="t (s)", ylabel="hand speed (m/s)", title="arm, lateral reach: speed")
    for ax in (paths, lateral):
        ax.set_aspect("equal")
    paths.legend(fontsize=7)
    for (label, m), colour in zip(point.items(), ("0.6", "C0", "k", "C2", "C1")):
        profiles.plot(m["t"], m["speed"], color=colour, label=label)
    profiles.set(xlabel="t (s)", ylabel="speed (m/s)", title="point mass, variance task (seed 0)")
    profiles.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"), help="results folder")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    arm, point = run_arm(), run_point()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    text = markdown(arm, point)
    atomic_write_text(out / "hypotheses.md", text)
    scalars = {
        "arm": {
            a: {r: {k: m[k] for k in _SCALARS} for r, m in rs.items()} for a, rs in arm.items()
        },
        "point": {
            a: {k: v for k, v in m.items() if k not in ("t", "speed")} for a, m in point.items()
        },
    }
    atomic_write_text(out / "hypotheses.json", json.dumps(scalars, indent=1) + "\n")
    figure(out / "figures" / "hypotheses_movements.png", arm, point)
    print(text)
    for name in ("hypotheses.md", "hypotheses.json", "figures/hypotheses_movements.png"):
        print(f"wrote {(out / name).resolve()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Print the table of docs/hypotheses.md: each cost hypothesis's optimum on the tasks' reaches.

    python scripts/hypotheses.py                      # the tables (markdown), a few seconds
    python scripts/hypotheses.py --figure results/figures/hypotheses.png

Minimum torque change (Uno, Kawato & Suzuki 1989) against the minimum-jerk hand plan on the
8 centre-out reaches of ``ArmReach-v0`` and one lateral reach, and the minimum-variance reach
(Harris & Wolpert 1998) of the point mass against a Monte Carlo of its noisy commands
(``envs.hypotheses``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from envs import arm_model as am  # noqa: E402
from envs import hypotheses as hy  # noqa: E402
from envs.arm_config import DURATION, ArmReachConfig  # noqa: E402

STEPS = 50
#: A lateral reach in front of the body (m): 30 cm along x at y = 0.45 m.
LATERAL = (np.array([-0.15, 0.45]), np.array([0.15, 0.45]))
#: The point mass's reach: 10 cm in 0.5 s over 50 steps, noise k = 0.1.
AMPLITUDE, NOISE, SEED = 0.10, 0.1, 0
HOLDS = (0, 10, 25, 50, 100, 1000)


def reaches() -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, start angles, target) of the centre-out reaches and the lateral one."""
    config = ArmReachConfig()
    start = np.asarray(config.start_angles)
    rows = [
        (f"centre-out {45 * k} deg", start, target)
        for k, target in enumerate(config.centre_out_targets())
    ]
    rows.append(("lateral 30 cm", am.inverse_kinematics(LATERAL[0]), LATERAL[1]))
    return rows


def torque_change_rows():
    rows = []
    for label, angles, target in reaches():
        optimum = hy.arm_torque_change_optimum(angles, target, DURATION, STEPS)
        amplitude = float(np.linalg.norm(target - optimum.hand[0, 0]))
        rows.append((label, optimum, amplitude))
    return rows


def variance_rows():
    rows = []
    for hold in HOLDS:
        optimum = hy.min_variance_optimum(0.0, AMPLITUDE, DURATION, STEPS, hold, NOISE)
        qp = hy.min_variance_qp(0.0, AMPLITUDE, DURATION, STEPS, hold, NOISE)
        gap = np.abs(qp.command - optimum.command).max() / np.abs(optimum.command).max()
        rows.append((hold, optimum, gap))
    return rows


def print_tables(tc_rows, var_rows) -> None:
    print("| reach | J_tc min-jerk plan | J_tc optimum | ratio | curvature | r | optimality |")
    print("|---|---|---|---|---|---|---|")
    for label, o, amplitude in tc_rows:
        r = hy.peak_to_mean_speed(o.hand[1], DURATION, amplitude)
        print(
            f"| {label} | {o.reference_cost:.2f} | {o.cost:.2f} | {o.cost / o.reference_cost:.4f}"
            f" | {hy.path_curvature(o.hand[0]):.4f} | {r:.4f} | {o.optimality:.1e} |"
        )
    print()
    print(
        "| hold H (steps) | V predicted (mm^2) | Monte Carlo 2000 | its s.d. | Monte Carlo 20000"
        " | closed form vs QP | endpoint s.d. (mm) | r | speed peak (t / D) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for hold, o, gap in var_rows:
        v = o.variance
        few = hy.simulate_variance(o, 2000, SEED) / v - 1
        many = hy.simulate_variance(o, 20000, SEED) / v - 1
        error = hy.simulated_variance_error(o, 2000) / v
        speed = np.abs(o.states[1, : STEPS + 1, 0])
        r = hy.peak_to_mean_speed(o.states[1, : STEPS + 1], DURATION, AMPLITUDE)
        end = hy.variance_weights(o.order, o.step, STEPS, 0) @ o.command[:, 0] ** 2
        end_sd = NOISE * np.sqrt(end) * 1e3
        print(
            f"| {hold} | {v * 1e6:.4g} | {few:+.1%} | {error:.1%} | {many:+.1%} | {gap:.1e}"
            f" | {end_sd:.3g} | {r:.3f} | {np.argmax(speed) / STEPS:.2f} |"
        )


def write_figure(path: Path, tc_rows, var_rows) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (paths, speeds, profiles) = plt.subplots(1, 3, figsize=(14, 4.5))
    for _, o, _ in tc_rows:
        plan = hy.discrete_min_jerk_plan(o.hand[0, 0], o.hand[0, -1], DURATION, STEPS)
        straight = hy.hand_states(o.hand[0, 0], plan, DURATION / STEPS)
        paths.plot(*(100 * straight[0].T), color="0.7", lw=1)
        paths.plot(*(100 * o.hand[0].T), color="C0", lw=1.5)
        speeds.plot(o.time, np.linalg.norm(o.hand[1], axis=1), color="C0", lw=1, alpha=0.7)
    title = "hand paths: min jerk (grey), min torque change"
    paths.set(xlabel="x (cm)", ylabel="y (cm)", title=title)
    paths.set_aspect("equal")
    speeds.set(xlabel="t (s)", ylabel="hand speed (m/s)", title="min torque change: speed")
    for hold, o, _ in var_rows:
        t = o.step * np.arange(STEPS + 1)
        profiles.plot(t, o.states[1, : STEPS + 1, 0], label=f"min variance, H = {hold}")
    plan = hy.discrete_min_jerk_plan(0.0, AMPLITUDE, DURATION, STEPS)
    t = DURATION / STEPS * np.arange(STEPS + 1)
    profiles.plot(t, hy.hand_states(0.0, plan, DURATION / STEPS)[1], "k--", label="min jerk")
    profiles.set(xlabel="t (s)", ylabel="speed (m/s)", title="point mass, 10 cm in 0.5 s")
    profiles.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=Path, help="write hand paths and speed profiles here")
    args = parser.parse_args(argv)
    tc_rows, var_rows = torque_change_rows(), variance_rows()
    print_tables(tc_rows, var_rows)
    if args.figure:
        write_figure(args.figure, tc_rows, var_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())

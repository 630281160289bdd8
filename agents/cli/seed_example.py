"""Print Hogan's example: the minimum-jerk reach of 10 cm in 0.5 s (docs/science.md#hogans-example).

    python scripts/seed_example.py
    minjerk-seed-example                                    (the same, installed)

Prints the quintic's coefficients (x in cm, t in s), the peak speed, the jerk cost J* and the
smallest cost a controller that holds its jerk over 10 ms steps can reach. It takes no option
(any argument exits with status 2) and writes no file.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from agents import cli as _cli
from envs.analytic import discrete_min_jerk_cost, min_jerk, min_jerk_cost, quintic_to_rest


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.parse_args(argv)
    amplitude_cm, duration, step = 10.0, 0.5, 0.01
    plan = quintic_to_rest(0.0, 0.0, 0.0, amplitude_cm, duration)
    per_second = plan.coefficients.ravel() / duration ** np.arange(6)
    print("minimum-jerk reach of 10 cm in 0.5 s (Hogan's example)")
    print("x(t) = " + " + ".join(f"{c:g} t^{k}" for k, c in enumerate(per_second) if c) + "  (cm)")
    _, vel, _, _ = min_jerk(0.0, amplitude_cm / 100, duration, np.array([duration / 2]))
    print(f"peak speed      {vel[0]:.4f} m/s  (= 1.875 A/D)")
    print(f"jerk cost J*    {float(min_jerk_cost(0.10, duration)):.4f} m^2/s^5  (= 720 A^2/D^5)")
    steps = round(duration / step)
    discrete = float(discrete_min_jerk_cost(0.10, duration, steps))
    print(
        f"discrete bound  {discrete:.4f} m^2/s^5  ({steps} steps of {step * 1000:g} ms, "
        f"{discrete / float(min_jerk_cost(0.10, duration)):.6f} J*)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

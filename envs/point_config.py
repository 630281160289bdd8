"""The point-mass task's configuration: its constants and :class:`PointReachConfig`."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from math import factorial
from typing import ClassVar

import numpy as np

from envs import checks
from envs.analytic import min_derivative_shape
from envs.costs import COSTS, NOISE_CLIP, VARIANCE_HOLD, check_cost
from envs.reaching import MAX_STEPS, RewardWeights, control_steps
from envs.task_config import KeywordConfig
from envs.variants import ForcePulse, TargetJump

__all__ = [
    "AMPLITUDE_RANGE",
    "CONTROL_STEP",
    "DURATION",
    "MAX_STEPS",
    "POINT_MASS",
    "START_RANGE",
    "PointReachConfig",
    "decode_observation",
    "peak_normalised_input",
]

#: Default amplitude range (m) of a reach.
AMPLITUDE_RANGE = (0.05, 0.30)
#: Default range (m) of each coordinate of the start position.
START_RANGE = (-0.10, 0.10)
#: Default movement duration (s).
DURATION = 0.5
#: Default control step (s): the action is held constant over it.
CONTROL_STEP = 0.01
#: Mass (kg) of the point that a perturbation force pushes.
POINT_MASS = 1.0


@cache
def derivative_peaks(order: int) -> tuple[float, ...]:
    """max over s of |P_n^(k)(s)| for k = 0..n: the peaks of the optimal rest-to-rest reach's
    derivatives in units A/D^k (1, 1.875, 5.77, 60 for jerk), on a grid of 2001 points."""
    s = np.linspace(0.0, 1.0, 2001)
    return tuple(float(v) for v in np.abs(min_derivative_shape(order, s)).max(axis=1))


def peak_normalised_input(order: int) -> float:
    """max over s of |P_n^(n)(s)|: peak optimal input in units A/D^n (60 for jerk)."""
    return derivative_peaks(order)[order]


@dataclass(frozen=True)
class PointReachConfig(KeywordConfig):
    """Validated constructor arguments of the point-mass task (see :class:`PointReachEnv`).

    ``target_jump`` and ``perturbation`` hold the task's variants (or None);
    :meth:`from_kwargs` builds the configuration from the environment's flat keywords.
    ``cost`` is what the cost term scores (``envs.costs``: ``"jerk"``, the ``cost_order``-th
    derivative, or ``"variance"``, the endpoint variance over ``variance_hold`` s after the
    movement); ``command_noise`` is k of the signal-dependent noise on the command;
    ``kick_spread``, ``kick_position`` and ``kick_window`` make a kick of the state
    (:meth:`kick_bounds`).
    """

    WEIGHTS: ClassVar[RewardWeights] = RewardWeights(terminal_weight=1000.0)
    VARIANTS: ClassVar[tuple] = (TargetJump(), ForcePulse(force=1.0))

    dim: int = 2
    cost_order: int = 3
    amplitude_range: tuple[float, float] = AMPLITUDE_RANGE
    start_range: tuple[float, float] = START_RANGE
    duration_range: tuple[float, float] = (DURATION, DURATION)
    control_step: float = CONTROL_STEP
    action_scale: float = 2.0
    weights: RewardWeights = WEIGHTS
    target_jump: TargetJump | None = None
    perturbation: ForcePulse | None = None
    cost: str = COSTS["point"][0]
    command_noise: float = 0.0
    variance_hold: float = VARIANCE_HOLD
    kick_spread: float = 0.0
    kick_position: float = 0.0
    kick_window: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        checks.integer("dim", self.dim, 1, 3)
        checks.order(self.cost_order, "cost_order")
        lo, hi = checks.interval("amplitude_range", self.amplitude_range, 0.0)
        if lo <= 0:
            raise ValueError(f"amplitude_range must have min > 0, got {self.amplitude_range!r}")
        checks.interval("start_range", self.start_range)
        dlo, dhi = checks.interval("duration_range", self.duration_range, 0.0)
        h = checks.positive("control_step", self.control_step)
        if dlo <= 0:
            raise ValueError(f"duration_range must have min > 0, got {self.duration_range!r}")
        self.steps_for(dlo, "duration_range")
        self.steps_for(dhi, "duration_range")
        checks.positive("action_scale", self.action_scale)
        if not isinstance(self.weights, RewardWeights):
            raise ValueError(f"weights must be a RewardWeights, got {self.weights!r}")
        self.check_variants()
        if self.target_jump and self.dim < 2:
            raise ValueError("target_jump needs dim 2 or 3 (the target jumps sideways)")
        pulse = self.perturbation
        if pulse:
            if self.cost_order != 3:
                raise ValueError("perturbation needs cost_order 3 (a force pulse has finite jerk)")
            for name, value in (
                ("perturbation_ramp", pulse.ramp),
                ("perturbation_hold", pulse.hold),
            ):
                if abs(value / h - round(value / h)) > 1e-9:
                    raise ValueError(f"{name} must be a whole number of control steps ({h} s)")
            for duration in (dlo, dhi):
                pulse.check_fits(duration, "duration_range")
        check_cost(self.cost, "point")
        noise = checks.nonnegative("command_noise", self.command_noise)
        if noise > 0.1:
            raise ValueError(f"command_noise must be in [0, 0.1], got {self.command_noise}")
        if (noise > 0 or self.cost != "jerk") and (self.target_jump or self.perturbation):
            raise ValueError(
                "command_noise must be 0 and cost 'jerk' with target_jump or perturbation (the "
                "events are read off noiseless inputs, and their optima are the jerk cost's)"
            )
        control_steps(
            checks.nonnegative("variance_hold", self.variance_hold), h, "variance_hold", 0
        )
        spread = checks.nonnegative("kick_spread", self.kick_spread)
        if spread > 1.0:
            raise ValueError(f"kick_spread must be in [0, 1], got {self.kick_spread}")
        moved = checks.nonnegative("kick_position", self.kick_position)
        if moved > 2.0:
            raise ValueError(f"kick_position must be in [0, 2], got {self.kick_position}")
        klo, khi = checks.interval("kick_window", self.kick_window, 0.0)
        if khi >= 1.0:
            raise ValueError(f"kick_window must lie in [0, 1), got {self.kick_window!r}")

    def steps_for(self, duration: float, name: str = "duration") -> int:
        """Number of control steps of a movement of ``duration`` s (a whole number >= order)."""
        return control_steps(duration, self.control_step, name, self.cost_order)

    @property
    def max_steps(self) -> int:
        """Control steps of the longest episode (``duration_range`` max): the horizon."""
        return self.steps_for(self.duration_range[1])

    @property
    def variance_hold_steps(self) -> int:
        """H: the control steps of the hold over which the endpoint variance is summed."""
        return round(self.variance_hold / self.control_step)

    @property
    def pulse_profile(self) -> np.ndarray:
        """Jerk (m/s^3) that the trapezoidal force pulse adds at each step (unit direction)."""
        pulse = self.perturbation
        ramp = round(pulse.ramp / self.control_step)
        hold = round(pulse.hold / self.control_step)
        slope = pulse.force / (POINT_MASS * pulse.ramp)
        return np.concatenate([np.full(ramp, slope), np.zeros(hold), np.full(ramp, -slope)])

    @property
    def kicks(self) -> bool:
        """Whether episodes are kicked (``kick_spread`` or ``kick_position`` > 0)."""
        return self.kick_spread > 0 or self.kick_position > 0

    def kick_bounds(self) -> np.ndarray:
        """Half-widths (n,) of the kick of the state's derivatives 0..n-1, units A/D^k.

        At a step drawn uniform in ``kick_window`` (fractions of D; step 0 is a start in
        motion) each coordinate of the k-th derivative jumps by a uniform draw in +-S_k:
        S_0 = ``kick_position`` (a jump of the position error, as a target jump makes) and,
        for k >= 1, S_k = s P_k with s = ``kick_spread`` and P_k the peak |k-th derivative| of
        the optimal rest-to-rest movement (1.875 A/D and 5.77 A/D^2 for jerk), so that
        training meets states off the rest-to-rest path. All 0 by default (no kick).
        """
        peaks = np.asarray(derivative_peaks(self.cost_order)[1:-1])
        return np.concatenate([[self.kick_position], self.kick_spread * peaks])

    def kick_steps(self, u: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """The step of each episode's kick (B,) from uniforms ``u`` (B,): the state jumps
        after that many steps (0: at the start), within ``kick_window`` and before the end."""
        lo, hi = self.kick_window
        step = np.rint((lo + (hi - lo) * np.asarray(u)) * steps).astype(np.int64)
        return np.minimum(step, np.asarray(steps) - 1)

    def pulse_input_bound(self) -> float:
        """The largest jerk the pulse adds in units of A and D (the pulse's slope, scaled for
        the longest and shortest movement): its inputs satisfy |w| <= W."""
        pulse = self.perturbation
        slope = pulse.force / (POINT_MASS * pulse.ramp)
        return slope * self.duration_range[1] ** 3 / self.amplitude_range[0]

    def observation_bounds(self) -> np.ndarray:
        """Finite bounds on |e_k| (dimensionless state error) that no action sequence can leave.

        In units of A and D, |u| <= U = action_scale * peak (times 1 + ``NOISE_CLIP`` k with
        command noise) and the pulse adds at most W, so
        |e_k(t)| <= E_k + (U + W) / (n - k)! over t <= 1, with E_0 = 1 (3 after a jump) and,
        with a kick, S_j / (j - k)! added for each kicked derivative j >= k
        (:meth:`kick_bounds`; a kick propagates over at most D, a position kick stays a
        position error).
        """
        n = self.cost_order
        drive = self.action_scale * peak_normalised_input(n)
        drive *= 1.0 + NOISE_CLIP * self.command_noise
        if self.perturbation:
            drive += self.pulse_input_bound()
        start_error = 3.0 if self.target_jump else 1.0
        bounds = [start_error + drive / factorial(n)]
        bounds += [drive / factorial(n - k) for k in range(1, n)]
        moving = self.kick_bounds()
        for k in range(n):
            bounds[k] += sum(moving[j] / factorial(j - k) for j in range(k, n))
        for k in range(n):  # E_0 carried into higher derivatives adds nothing (a position error)
            bounds[k] = bounds[k] * 1.5 + 1.0  # margin for round-off and float32
        return np.asarray(bounds)


def decode_observation(
    observation: np.ndarray, order: int, dim: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(error (B, n, dim), steps_left (B,), steps (B,)) of point-mass observations (B, obs):
    the state error blocks in units of A and D, and the clock read back as step counts."""
    observation = np.asarray(observation)
    error = observation[:, : order * dim].astype(np.float64).reshape(-1, order, dim)
    steps = np.rint(1.0 / observation[:, -1].astype(np.float64)).astype(np.int64)
    steps_left = np.rint(observation[:, -2].astype(np.float64) * steps).astype(np.int64)
    return error, steps_left, steps

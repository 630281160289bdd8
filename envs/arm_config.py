"""The arm task's configuration, observation layout and episode records (no MuJoCo).

:class:`ArmReachConfig` is the validated list of the task's parameters; :func:`decode_observation`
reads an observation back in SI units; :func:`episode_metrics` and :func:`trajectory_arrays`
turn a recorded episode into ``info["metrics"]`` and ``info["trajectory"]``. The environment is
:class:`envs.arm_reach.ArmReachEnv`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache, partial
from typing import Any, ClassVar, NamedTuple

import numpy as np

from envs import arm_model as am
from envs import checks
from envs.analytic import peak_to_mean_speed_ratio
from envs.costs import COSTS, check_cost
from envs.metrics import metric_keys, movement_metrics
from envs.reaching import (
    MAX_STEPS,
    SPEED_TOLERANCE,
    EpisodeMetrics,
    RewardWeights,
    control_steps,
    cost_normaliser,
)
from envs.task_config import KeywordConfig, fixed
from envs.variants import Draws, ForcePulse, TargetJump, variant_metric_keys, variant_metrics

#: Control step (s): the action is held over it.
CONTROL_STEP = 0.01
#: Physics step (s) of MuJoCo (the XML's ``timestep``); the hand's jerk is measured at it.
PHYSICS_STEP = am.TIMESTEP
#: Movement duration D (s).
DURATION = 0.5
#: Distance (m) of the centre-out targets from the start hand position, and their number.
TARGET_DISTANCE = 0.10
TARGET_COUNT = 8
#: Reach distances (m) of the random-target option.
AMPLITUDE_RANGE = (0.05, 0.15)
#: Success: endpoint error <= 5 mm (m) and terminal speed <= SPEED_TOLERANCE * 1.875 A/D.
POSITION_TOLERANCE = 0.005
#: Length (m) that the amplitude is observed in: the observation holds A / AMPLITUDE_SCALE.
AMPLITUDE_SCALE = 0.10
#: The shortest reach (m) that ``reset(options=...)`` accepts (it bounds the observation).
MIN_AMPLITUDE = 0.01
#: Peak force (N) of the perturbation pulse on the hand.
PERTURBATION_FORCE = 4.0

# Limits of a sane simulation: a state beyond them ends the episode as unstable. A bang-bang
# command of full torque for 3 s, reversing every 0.1-0.3 s, reaches 48 rad/s, 0.36 rad past a
# joint limit and 880 m/s^2 at the hand; random actions stay far below (18 rad/s).
#: Angle (rad) past either end of a joint range (joint-limit blow-up).
JOINT_MARGIN = 1.0
#: Joint speed (rad/s).
JOINT_SPEED_LIMIT = 100.0
#: Hand acceleration (m/s^2), per coordinate.
HAND_ACCELERATION_LIMIT = 5000.0

#: Layout of the observation vector (see :class:`ArmReachEnv`, Observation Space).
OBS_JOINT_ANGLE = slice(0, 2)
OBS_JOINT_VELOCITY = slice(2, 4)
OBS_ACTIVATION = slice(4, 6)
OBS_HAND_POSITION = slice(6, 8)
OBS_HAND_VELOCITY = slice(8, 10)
OBS_HAND_ACCELERATION = slice(10, 12)
OBS_TIME_TO_GO = 12
OBS_STEP_FRACTION = 13
OBS_AMPLITUDE = 14
OBS_SIZE = 15

#: Peak over mean speed of the minimum-jerk reach, 15/8 (docs/science.md#the-order-n-family).
_PEAK_SPEED_RATIO = peak_to_mean_speed_ratio(3)
# Segments of the reachability grid (radii x directions) that checks a target disk.
_DISK_RADII, _DISK_DIRECTIONS = 16, 144


# --------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=1024)
def jerk_normaliser(amplitude: float, duration: float) -> float:
    """720 A^2 / D^5 of the episode's straight reach (m^2/s^5), the jerk term's denominator."""
    return float(cost_normaliser(3, amplitude, duration))


def check_reachable(name: str, points: np.ndarray) -> None:
    try:
        am.inverse_kinematics(points)
    except ValueError as error:
        raise ValueError(f"{name} puts a target out of the arm's reach: {error}") from error


def reach_disk(centre: np.ndarray, radius: float) -> np.ndarray:
    radii = np.linspace(0.0, radius, _DISK_RADII + 1)[:, None]
    angles = np.linspace(0.0, 2 * np.pi, _DISK_DIRECTIONS, endpoint=False)[None, :]
    return centre + np.stack([radii * np.cos(angles), radii * np.sin(angles)], -1).reshape(-1, 2)


def _hand_position(options: Mapping, name: str) -> np.ndarray:
    """``options[name]``: a hand position (x, y) in m."""
    point = checks.finite_array(f"options['{name}']", options[name])
    if point.shape != (2,):
        raise ValueError(f"options['{name}'] must be a hand position (x, y) in m, got {point!r}")
    return point


def segment(start: np.ndarray, end: np.ndarray, count: int = 33) -> np.ndarray:
    s = np.linspace(0.0, 1.0, count)[:, None]
    return start + s * (end - start)


@dataclass(frozen=True)
class ArmReachConfig(KeywordConfig):
    """Validated constructor arguments of the arm task: everything an agent may rely on.

    ``model_path`` is the MJCF file; the start posture, control and physics steps, durations,
    reward weights and tolerances are the environment's (see :class:`ArmReachEnv`).
    ``target_jump`` and ``perturbation`` hold the task's variants (or None); the fields made
    with :func:`~envs.variants.fixed` are the family's, not constructor keywords, and
    :meth:`from_kwargs` builds the configuration from the environment's flat keywords.
    """

    WEIGHTS: ClassVar[RewardWeights] = RewardWeights(terminal_weight=100.0)
    VARIANTS: ClassVar[tuple] = (TargetJump(), ForcePulse(force=PERTURBATION_FORCE))

    model_path: str = fixed(str(am.ASSET_PATH))
    control_step: float = CONTROL_STEP
    physics_step: float = PHYSICS_STEP
    duration_range: tuple[float, float] = (DURATION, DURATION)
    hold_duration: float = 0.0
    start_angles: tuple[float, float] = fixed(tuple(am.start_angles().tolist()))
    target_distance: float = TARGET_DISTANCE
    target_count: int = TARGET_COUNT
    random_targets: bool = False
    amplitude_range: tuple[float, float] = AMPLITUDE_RANGE
    weights: RewardWeights = WEIGHTS
    position_tolerance: float = POSITION_TOLERANCE
    speed_tolerance: float = fixed(SPEED_TOLERANCE)
    target_jump: TargetJump | None = None
    perturbation: ForcePulse | None = None
    amplitude_scale: float = fixed(AMPLITUDE_SCALE)
    cost: str = COSTS["arm"][0]

    def __post_init__(self) -> None:
        h = checks.positive("control_step", self.control_step)
        dt = checks.positive("physics_step", self.physics_step)
        ratio = h / dt
        if dt > h or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(
                f"physics_step must divide control_step ({h} s) into a whole number of "
                f"steps, got {self.physics_step}"
            )
        dlo, dhi = checks.interval("duration_range", self.duration_range, 0.0)
        if dlo <= 0:
            raise ValueError(f"duration_range must have min > 0, got {self.duration_range!r}")
        self.steps_for(dlo, "duration_range")
        self.steps_for(dhi, "duration_range")
        hold = checks.nonnegative("hold_duration", self.hold_duration)
        if hold > 0:
            self.steps_for(hold, "hold_duration", minimum=1)
        if self.max_steps > MAX_STEPS:
            raise ValueError(
                f"duration_range and hold_duration must give at most {MAX_STEPS} control "
                f"steps in all, got {self.max_steps}"
            )
        start = np.asarray(self.start_angles, dtype=np.float64)
        if start.shape != (2,):
            raise ValueError(f"start_angles must be a pair (rad), got {self.start_angles!r}")
        limits = am.joint_limits()
        if np.any(start <= limits[:, 0]) or np.any(start >= limits[:, 1]):
            raise ValueError(f"start_angles must lie inside the joint ranges, got {start!r}")
        checks.integer("target_count", self.target_count, 1)
        if self.random_targets:
            lo, hi = checks.interval("amplitude_range", self.amplitude_range, 0.0)
            if lo < MIN_AMPLITUDE:
                raise ValueError(
                    f"amplitude_range must have min >= {MIN_AMPLITUDE} m, "
                    f"got {self.amplitude_range!r}"
                )
            check_reachable("amplitude_range", reach_disk(self.start_hand, hi))
        else:
            distance = checks.positive("target_distance", self.target_distance)
            if distance < MIN_AMPLITUDE:
                raise ValueError(f"target_distance must be >= {MIN_AMPLITUDE} m, got {distance}")
            # The disk holds every straight path to a target, and every jumped target.
            check_reachable("target_distance", reach_disk(self.start_hand, distance))
        if not isinstance(self.weights, RewardWeights):
            raise ValueError(f"weights must be a RewardWeights, got {self.weights!r}")
        checks.nonnegative("position_tolerance", self.position_tolerance)
        checks.nonnegative("speed_tolerance", self.speed_tolerance)
        self.check_variants()
        if self.perturbation:
            self.perturbation.check_fits(dlo, "duration_range")
        checks.positive("amplitude_scale", self.amplitude_scale)
        check_cost(self.cost, "arm")
        if self.cost != "jerk" and (self.target_jump or self.perturbation):
            raise ValueError(
                "cost must be 'jerk' with target_jump or perturbation (the variants' optima "
                "and floors are the jerk cost's)"
            )

    # ---- derived quantities --------------------------------------------------------------

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return round(self.control_step / self.physics_step)

    def steps_for(self, duration: float, name: str = "duration", minimum: int = 3) -> int:
        """Control steps of ``duration`` s (a whole number, at least ``minimum``)."""
        return control_steps(duration, self.control_step, name, minimum)

    @property
    def hold_steps(self) -> int:
        return round(self.hold_duration / self.control_step)

    @property
    def max_steps(self) -> int:
        """The most control steps of an episode (longest movement plus the hold)."""
        return round(self.duration_range[1] / self.control_step) + self.hold_steps

    @property
    def start_hand(self) -> np.ndarray:
        """Hand position (m) at the start posture, shape (2,)."""
        return am.forward_kinematics(np.asarray(self.start_angles))

    @property
    def min_amplitude(self) -> float:
        """The shortest reach (m) of any episode (options included)."""
        drawn = self.amplitude_range[0] if self.random_targets else self.target_distance
        return min(drawn, MIN_AMPLITUDE)

    def centre_out_targets(self) -> np.ndarray:
        """The ``target_count`` targets (m), shape (count, 2), every 360/count deg from 0 deg."""
        angles = 2 * np.pi * np.arange(self.target_count) / self.target_count
        return self.start_hand + self.target_distance * np.stack(
            [np.cos(angles), np.sin(angles)], -1
        )

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the observation, float64, shape (OBS_SIZE,).

        The sanity limits (``JOINT_MARGIN``, ``JOINT_SPEED_LIMIT``, ``HAND_ACCELERATION_LIMIT``)
        bound the joint and hand entries: the hand lies within l1 + l2 of the shoulder, so
        |hand - target| <= 2 (l1 + l2) and |hand velocity| <= (l1 + 2 l2) * JOINT_SPEED_LIMIT.
        """
        start = np.asarray(self.start_angles)
        limits = am.joint_limits()
        d_max = self.duration_range[1]
        a_min = self.min_amplitude
        reach = am.UPPER_ARM_LENGTH + am.FOREARM_LENGTH
        speed = (am.UPPER_ARM_LENGTH + 2 * am.FOREARM_LENGTH) * JOINT_SPEED_LIMIT
        high = np.empty(OBS_SIZE)
        low = np.empty(OBS_SIZE)
        low[OBS_JOINT_ANGLE] = limits[:, 0] - JOINT_MARGIN - start
        high[OBS_JOINT_ANGLE] = limits[:, 1] + JOINT_MARGIN - start
        high[OBS_JOINT_VELOCITY] = JOINT_SPEED_LIMIT * d_max
        high[OBS_ACTIVATION] = 1.0
        high[OBS_HAND_POSITION] = 2 * reach / a_min
        high[OBS_HAND_VELOCITY] = speed * d_max / a_min
        high[OBS_HAND_ACCELERATION] = HAND_ACCELERATION_LIMIT * d_max**2 / a_min
        for part in (
            OBS_JOINT_VELOCITY,
            OBS_ACTIVATION,
            OBS_HAND_POSITION,
            OBS_HAND_VELOCITY,
            OBS_HAND_ACCELERATION,
        ):
            low[part] = -high[part]
        # reset(options=...) may shorten the movement down to 3 control steps.
        low[OBS_TIME_TO_GO] = -self.hold_steps / 3
        high[OBS_TIME_TO_GO] = 1.0
        low[OBS_STEP_FRACTION] = self.control_step / d_max
        high[OBS_STEP_FRACTION] = 1.0 / 3
        low[OBS_AMPLITUDE] = a_min / self.amplitude_scale
        high[OBS_AMPLITUDE] = 2 * reach / self.amplitude_scale
        return low, high

    def reach_from_options(self, options: dict[str, Any], offset: np.ndarray, steps: int):
        """(start, target, steps, start angles) of ``reset(options=...)``, checked.

        ``offset`` (target - start, m) and ``steps`` are the drawn ones: what the options do
        not fix. The start posture of a given ``start`` is its elbow-flexed inverse
        kinematics; the straight path must be reachable and at least ``MIN_AMPLITUDE`` long.
        """
        cfg = self
        unknown = set(options) - {"start", "target", "duration"}
        if unknown:
            raise ValueError(
                f"options may hold 'start', 'target' and 'duration', got {sorted(unknown)}"
            )
        start = self.start_hand
        start_angles = np.asarray(self.start_angles)
        if "start" in options:
            start = _hand_position(options, "start")
            try:
                start_angles = am.inverse_kinematics(start)
            except ValueError as error:
                raise ValueError(f"options['start'] is out of the arm's reach: {error}") from error
        if "target" in options:
            target = _hand_position(options, "target")
        else:
            target = start + offset
        if "duration" in options:
            duration = checks.positive("options['duration']", float(options["duration"]))
            steps = cfg.steps_for(duration, "options['duration']")
            if duration > cfg.duration_range[1] + 1e-12:
                raise ValueError(
                    f"options['duration'] must be <= duration_range max {cfg.duration_range[1]} s"
                )
            if cfg.perturbation:
                cfg.perturbation.check_fits(duration, "options['duration']")
        if np.linalg.norm(target - start) < MIN_AMPLITUDE:
            raise ValueError(
                f"options['target'] must be at least {MIN_AMPLITUDE} m from the start, got "
                f"start={start!r}, target={target!r}"
            )
        check_reachable("options['target']", segment(start, target))
        return (
            np.array(start, dtype=np.float64),
            np.array(target, dtype=np.float64),
            steps,
            start_angles,
        )

    def draw_events(self, draws: Draws, start, target, steps: int, checked: bool) -> ArmEvents:
        """The episode's jump and push (:class:`ArmEvents`) from its draws.

        ``checked``: the reach came from ``reset``'s options, so the jumped target's
        reachability is checked (the drawn targets' is checked with the configuration).
        """
        reach = (target - start)[None]
        jump_step, jump_target = -1, None
        if self.target_jump:
            steps_drawn, targets = self.target_jump.draw(draws, start[None], reach, steps)
            jump_step = int(steps_drawn[0])
            if checked and jump_step >= 0:
                check_reachable("options['target'] (after the jump)", targets[0])
            jump_target = tuple(targets[0].tolist())
        pulse_step, direction, forces = -1, (0.0, 0.0), {}
        pulse = self.perturbation
        if pulse:
            pulse_step = int(pulse.onset_steps(draws, steps)[0])
            unit = reach / math.hypot(*reach[0].tolist())
            direction = tuple(pulse.sideways(draws, unit)[0].tolist())
            forces = pulse.schedule(pulse_step, steps, self.control_step, self.physics_step)
        return ArmEvents(jump_step, jump_target, pulse_step, direction, forces)


class ArmEvents(NamedTuple):
    """An arm episode's variant events: the jump (step, target after it; -1 and None if
    none) and the push (onset step, unit direction, control step -> forces at the physics-step
    boundaries; -1, (0, 0) and {} if none)."""

    jump_step: int
    jump_target: tuple[float, float] | None
    pulse_step: int
    pulse_direction: tuple[float, float]
    pulse_forces: dict[int, list[float]]


class ArmObservation(NamedTuple):
    """An observation decoded into SI units (rows of a batch; see :func:`decode_observation`)."""

    joint_angle: np.ndarray  # (B, 2) rad, absolute
    joint_velocity: np.ndarray  # (B, 2) rad/s
    activation: np.ndarray  # (B, 2) in [-1, 1]
    hand_error: np.ndarray  # (B, 2) m, hand - target
    hand_velocity: np.ndarray  # (B, 2) m/s
    hand_acceleration: np.ndarray  # (B, 2) m/s^2
    steps_left: np.ndarray  # (B,) control steps to the end of the movement (<= 0 in the hold)
    steps: np.ndarray  # (B,) control steps N of the movement
    duration: np.ndarray  # (B,) s
    amplitude: np.ndarray  # (B,) m


def decode_observation(config: ArmReachConfig, observation) -> ArmObservation:
    """Undo the normalisation of observations (obs_dim,) or (B, obs_dim) (rows in SI units)."""
    obs = np.atleast_2d(np.asarray(observation, dtype=np.float64))
    steps = np.rint(1.0 / obs[:, OBS_STEP_FRACTION]).astype(np.int64)
    duration = steps * config.control_step
    amplitude = obs[:, OBS_AMPLITUDE] * config.amplitude_scale
    scale = amplitude[:, None]
    return ArmObservation(
        joint_angle=obs[:, OBS_JOINT_ANGLE] + np.asarray(config.start_angles),
        joint_velocity=obs[:, OBS_JOINT_VELOCITY] / duration[:, None],
        activation=obs[:, OBS_ACTIVATION].copy(),
        hand_error=obs[:, OBS_HAND_POSITION] * scale,
        hand_velocity=obs[:, OBS_HAND_VELOCITY] * scale / duration[:, None],
        hand_acceleration=obs[:, OBS_HAND_ACCELERATION] * scale / duration[:, None] ** 2,
        steps_left=np.rint(obs[:, OBS_TIME_TO_GO] * steps).astype(np.int64),
        steps=steps,
        duration=duration,
        amplitude=amplitude,
    )


# --------------------------------------------------------------------------------------------
# Episode metrics (lazy)
# --------------------------------------------------------------------------------------------


def episode_metric_keys(config: ArmReachConfig) -> tuple[str, ...]:
    """The keys of ``info["metrics"]`` for ``config``."""
    return (
        metric_keys(3)
        + ("clipped_actions", "unstable", "torque_change_cost", "torque_change_ratio")
        + variant_metric_keys(config)
    )


def episode_metrics(
    config: ArmReachConfig,
    trajectory: Mapping,
    start: np.ndarray,
    target: np.ndarray,
    duration: float,
    cost: float,
    returns: float,
    extra: dict[str, float],
    torque_change: tuple[float, Callable[[], float]],
) -> dict[str, float]:
    amplitude = float(np.linalg.norm(target - start))
    values = movement_metrics(
        trajectory["t"][None],
        trajectory["pos"][None],
        trajectory["vel"][None],
        start[None],
        target[None],
        np.array([duration]),
        np.array([cost]),
        order=3,
        position_tolerance=config.position_tolerance,
        speed_tolerance=config.speed_tolerance * _PEAK_SPEED_RATIO * amplitude / duration,
        returns=np.array([returns]),
    )
    out = {key: value[0].item() for key, value in values.items()}
    out.update(extra)
    total, norm = torque_change
    out["torque_change_cost"] = float(total)
    out["torque_change_ratio"] = float(total / norm())
    return out


#: The keys of ``info["trajectory"]``.
def arm_metrics(
    config: ArmReachConfig,
    trajectory: Mapping,
    start: np.ndarray,
    target: np.ndarray,
    duration: float,
    totals: tuple[float, float, int, bool],
    event_steps: dict[str, int],
    torque_change: tuple[float, Callable[[], float]],
) -> EpisodeMetrics:
    """``info["metrics"]`` of an arm episode (lazy): :func:`episode_metrics` of its
    ``trajectory``, with the (cost, return, clipped actions, unstable) ``totals``, the step
    of each variant's event (``event_steps[switch]``) for the variants' metrics, and the
    episode's torque change (N^2 m^2/s) with a function that gives its optimum."""
    cost, returns, clipped, unstable = totals
    extra = {"clipped_actions": float(clipped), "unstable": float(unstable)}
    extra.update(variant_metrics(config, event_steps, config.control_step))
    extra = {key: float(value) for key, value in extra.items()}
    return EpisodeMetrics(
        episode_metric_keys(config),
        partial(
            episode_metrics,
            config,
            trajectory,
            start,
            target,
            duration,
            cost,
            returns,
            extra,
            torque_change,
        ),
    )


TRAJECTORY_KEYS = ("t", "pos", "vel", "acc", "jerk", "target")


def trajectory_arrays(
    rows: list[tuple[float, ...]], control_step: float, length: int
) -> dict[str, np.ndarray]:
    """The recorded hand states (one row per control step) as the suite's trajectory arrays.

    ``length`` rows each; the rows after the last recorded one are NaN.
    """
    table = np.full((length, 10), np.nan)
    table[: len(rows)] = rows
    t = np.arange(length) * control_step
    t[len(rows) :] = np.nan
    return {
        "t": t,
        "pos": table[:, 0:2],
        "vel": table[:, 2:4],
        "acc": table[:, 4:6],
        "jerk": np.concatenate([table[1:, 6:8], np.full((1, 2), np.nan)]),
        "target": table[:, 8:10],
    }

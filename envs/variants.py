"""The variants of a reach, shared by both families: a target that jumps and a force pulse.

A variant is a frozen dataclass: it owns its parameters and their checks, its draw from the
episode's uniforms (:class:`Draws`), the statistics of that draw that an agent may rely on,
and its episode metrics. A task's configuration holds one object per variant it has (or
``None``), so ``if config.target_jump:`` reads whether the task has it and
``config.target_jump.window`` its parameters.

The constructor keyword of a variant's parameter is its ``prefix`` plus the field name
(``jump_window``, ``perturbation_force``, ...), and the variant is switched on by its
``switch`` keyword (``target_jump=True``, ``perturbation=True``):
:func:`variant_from_kwargs` builds it from those keywords, :func:`variant_parameters` lists
them. Both families draw a variant's event in the same way, so a seed gives the same event
times on the point mass and the arm.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from envs import checks
from envs.reaching import DRAWS_PER_EPISODE, unit_directions

__all__ = [
    "VARIANTS",
    "Draws",
    "ForcePulse",
    "TargetJump",
    "variant_from_kwargs",
    "as_tuple",
    "variant_metric_keys",
    "variant_metrics",
    "variant_parameters",
]


class Draws:
    """Named columns of the uniforms on [0, 1) that each episode reset consumes, (B, K).

    Every reset takes the same block of ``DRAWS_PER_EPISODE`` numbers whatever the variant,
    so a seed gives the same reach with a variant on or off. The first columns place the
    reach; the last five belong to the variants:

    ===========  =======  =======================================================================
    column       index    use
    ===========  =======  =======================================================================
    amplitude    0        the reach's amplitude (the arm's centre-out target index)
    direction    1, 2     the reach's direction
    duration     3        the movement time within ``duration_range``
    start        4, 5, 6  the start position, one per coordinate (point mass)
    onset        7        when the jump or the pulse happens, within its window
    size         8        the jump's angle within its range; the pulse's direction
    side         9        which way the target turns; the pulse's direction (3-D)
    plane        10       the plane the target turns in (3-D)
    chance       11       whether the target jumps at all (``jump_probability``)
    ===========  =======  =======================================================================
    """

    __slots__ = ("values",)

    def __init__(self, values: np.ndarray):
        if type(values) is not np.ndarray or values.dtype != np.float64:
            values = np.asarray(values, dtype=np.float64)
        self.values = values[None, :] if values.ndim == 1 else values
        if self.values.shape[-1] != DRAWS_PER_EPISODE:
            raise ValueError(
                f"draws must have {DRAWS_PER_EPISODE} columns, got {self.values.shape[1]}"
            )

    amplitude = property(lambda self: self.values[:, 0])
    direction = property(lambda self: (self.values[:, 1], self.values[:, 2]))
    duration = property(lambda self: self.values[:, 3])
    onset = property(lambda self: self.values[:, 7])
    size = property(lambda self: self.values[:, 8])
    side = property(lambda self: self.values[:, 9])
    plane = property(lambda self: self.values[:, 10])
    chance = property(lambda self: self.values[:, 11])

    def start(self, dim: int) -> np.ndarray:
        """The start position's draws, (B, dim)."""
        return self.values[:, 4 : 4 + dim]


def _in_window(window: tuple[float, float], onset: np.ndarray, steps) -> np.ndarray:
    """(lo + (hi - lo) u) N: a time drawn uniformly in ``window`` (fractions of D), in steps."""
    lo, hi = window
    return (lo + (hi - lo) * onset) * steps


@dataclass(frozen=True)
class TargetJump:
    """The target jumps once, early in the movement, by a turn of the reach about the start.

    At a step drawn uniformly in ``window`` (fractions of the movement time D, at least step
    1) the start-target vector turns by an angle drawn uniformly in ``angle_range_deg``,
    either way (in 3-D in a plane through the reach drawn uniformly): the amplitude stays.
    With ``probability`` < 1 some episodes keep their target (``jump_time`` NaN).
    """

    window: tuple[float, float] = (0.1, 0.4)
    angle_range_deg: tuple[float, float] = (30.0, 90.0)
    probability: float = 1.0

    switch: ClassVar[str] = "target_jump"
    prefix: ClassVar[str] = "jump_"
    metric_keys: ClassVar[tuple[str, ...]] = ("jump_time",)

    def __post_init__(self) -> None:
        checks.interval("jump_window", self.window, 0.0, 1.0)
        checks.interval("jump_angle_range_deg", self.angle_range_deg, 0.0, 180.0)
        checks.probability("jump_probability", self.probability)

    def draw(
        self, draws: Draws, start: np.ndarray, reach: np.ndarray, steps, side=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(jump step, target after the jump) of B episodes: (B,) int (-1: no jump), (B, dim).

        ``reach`` (B, dim) is target - start. The reach turns towards ``side`` (B, dim), a
        vector perpendicular to it of the same length (the family's choice of plane), or,
        with ``side=None`` in 2-D, by the rotation matrix of the angle.
        """
        jump_step = np.maximum(1, np.round(_in_window(self.window, draws.onset, steps)))
        # chance < 1 always, so probability 1 jumps in every episode
        jump_step = np.where(draws.chance < self.probability, jump_step, -1).astype(np.int64)
        lo, hi = np.deg2rad(self.angle_range_deg)
        angle = (lo + (hi - lo) * draws.size) * np.where(draws.side < 0.5, -1.0, 1.0)
        if side is not None:
            target = start + np.cos(angle)[:, None] * reach + np.sin(angle)[:, None] * side
            return jump_step, target
        target = np.empty_like(reach)
        for i, turn in enumerate(angle):
            rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
            target[i] = start[i] + rotation @ reach[i]
        return jump_step, target

    def step_probabilities(self, steps: int) -> np.ndarray:
        """P(the target jumps at step j), j = 0..steps; the rest (1 - sum) is "no jump".

        The law of :meth:`draw`'s j = max(1, round((lo + (hi - lo) u) N)) with u uniform, taken
        with probability ``probability``. A jump at step j moves the target when the step
        index becomes j (after j transitions).
        """
        steps = checks.integer("steps", steps, 1)
        p = np.zeros(steps + 1)
        lo, hi = (f * steps for f in self.window)
        if hi - lo <= 1e-12 * steps:
            p[max(1, round(lo))] = 1.0
        else:
            j = np.arange(steps + 1)
            overlap = np.minimum(j + 0.5, hi) - np.maximum(j - 0.5, lo)
            p = np.maximum(overlap, 0.0) / (hi - lo)
            p[1] += p[0]
            p[0] = 0.0
        return p * self.probability

    def shift_moments(self) -> tuple[float, float, float]:
        """Moments of the jump's move of the target in units of A: E[c - 1], E[(c - 1)^2], E[s^2].

        The target moves by (c - 1) A along the reach and s A sideways, with c = cos a and
        s = +-sin a for the turn a (mean 0 sideways).
        """
        lo, hi = np.deg2rad(self.angle_range_deg)
        if hi - lo < 1e-9:
            mean_cos, mean_cos2 = np.cos(lo), np.cos(lo) ** 2
        else:
            mean_cos = (np.sin(hi) - np.sin(lo)) / (hi - lo)
            mean_cos2 = 0.5 + (np.sin(2 * hi) - np.sin(2 * lo)) / (4 * (hi - lo))
        return float(mean_cos - 1.0), float(mean_cos2 - 2 * mean_cos + 1.0), float(1.0 - mean_cos2)

    def metrics(self, jump_step, control_step: float) -> dict[str, Any]:
        """``jump_time`` (s) of episodes with these jump steps (NaN where none jumped)."""
        jump_step = np.asarray(jump_step)
        return {"jump_time": np.where(jump_step >= 0, jump_step * control_step, np.nan)}


@dataclass(frozen=True)
class ForcePulse:
    """A trapezoidal force pulse pushes the hand once during the movement.

    The force ramps up over ``ramp`` s to ``force`` N, holds for ``hold`` s and ramps down,
    starting at a step drawn uniformly in ``window`` (fractions of D); it must end within the
    movement. Its direction is drawn per episode by the family (:meth:`directions`,
    :meth:`sideways`).
    """

    force: float = 1.0
    window: tuple[float, float] = (0.1, 0.5)
    ramp: float = 0.02
    hold: float = 0.03

    switch: ClassVar[str] = "perturbation"
    prefix: ClassVar[str] = "perturbation_"
    metric_keys: ClassVar[tuple[str, ...]] = ("perturbation_time",)

    def __post_init__(self) -> None:
        checks.positive("perturbation_force", self.force)
        checks.interval("perturbation_window", self.window, 0.0, 1.0)
        checks.positive("perturbation_ramp", self.ramp)
        checks.nonnegative("perturbation_hold", self.hold)

    @property
    def duration(self) -> float:
        """Length (s) of the pulse: ramp up, hold, ramp down."""
        return 2 * self.ramp + self.hold

    def force_at(self, time_since_onset: float) -> float:
        """Force (N) of the pulse ``time_since_onset`` s after it began."""
        ramp, tau = self.ramp, time_since_onset
        rise = tau / ramp
        fall = (self.duration - tau) / ramp
        return self.force * max(0.0, min(1.0, rise, fall))

    def check_fits(self, duration: float, name: str) -> None:
        """The pulse, started as late as ``window`` allows, must end within ``duration`` s."""
        end = self.window[1] * duration + 2 * self.ramp + self.hold
        if end > duration + 1e-9:
            raise ValueError(
                f"{name}: a movement of {duration} s is too short for the perturbation pulse "
                f"(it may end at {end:.3f} s); shorten perturbation_window or the pulse"
            )

    def schedule(
        self, onset_step: int, steps: int, control_step: float, physics_step: float
    ) -> dict[int, list[float]]:
        """Control step -> the force (N) at its physics-step boundaries (``physics_step`` s
        apart, one more than the physics steps of a control step), from ``onset_step`` until
        the pulse has ended (at most ``steps``)."""
        onset = onset_step * control_step
        h = physics_step
        substeps = round(control_step / physics_step)
        schedule = {}
        last = math.ceil((onset + self.duration) / control_step - 1e-9)
        for k in range(onset_step, min(last, steps) + 1):
            start = k * control_step
            schedule[k] = [self.force_at(start + i * h - onset) for i in range(substeps + 1)]
        return schedule

    def onset_steps(self, draws: Draws, steps) -> np.ndarray:
        """The control step at which the pulse starts in each of B episodes, (B,) int."""
        return np.round(_in_window(self.window, draws.onset, steps)).astype(np.int64)

    def directions(self, draws: Draws, dim: int) -> np.ndarray:
        """Unit directions drawn uniformly in ``dim`` dimensions, (B, dim)."""
        return unit_directions(dim, draws.size, draws.side)

    def sideways(self, draws: Draws, unit: np.ndarray) -> np.ndarray:
        """Unit directions perpendicular to the 2-D reach directions ``unit`` (B, 2), either way."""
        sign = np.where(draws.size < 0.5, -1.0, 1.0)
        return np.stack([-unit[:, 1] * sign, unit[:, 0] * sign], axis=-1)

    def metrics(self, onset_step, control_step: float) -> dict[str, Any]:
        """``perturbation_time`` (s): when the pulse started."""
        return {"perturbation_time": np.asarray(onset_step) * control_step}


#: The variants, in the order a configuration lists them.
VARIANTS: tuple[type, ...] = (TargetJump, ForcePulse)


def variant_parameters(variant: Any) -> dict[str, Any]:
    """Constructor keyword -> value of each parameter of ``variant`` (a variant object)."""
    return {variant.prefix + f.name: getattr(variant, f.name) for f in dataclasses.fields(variant)}


def variant_from_kwargs(defaults: Any, switch: Any, kwargs: dict[str, Any]) -> Any:
    """``defaults`` with the prefixed keywords of ``kwargs``, or None if ``switch`` is off.

    Its parameters are checked whether or not ``switch`` is on: a bad value is a mistake
    either way. Tuple-valued parameters accept any sequence.
    """
    values = {}
    for f in dataclasses.fields(defaults):
        default = getattr(defaults, f.name)
        values[f.name] = as_tuple(default, kwargs.get(defaults.prefix + f.name, default))
    variant = dataclasses.replace(defaults, **values)
    return variant if switch else None


def variant_metrics(config: Any, event_steps: dict[str, Any], control_step: float) -> dict:
    """The metrics of the variants that ``config`` has, from each one's event step(s)
    (``event_steps[switch]``), in the order of ``config.VARIANTS``."""
    out: dict[str, Any] = {}
    for default in config.VARIANTS:
        variant = getattr(config, default.switch)
        if variant:
            out.update(variant.metrics(event_steps[default.switch], control_step))
    return out


def as_tuple(default: Any, value: Any) -> Any:
    """``value`` as a tuple where the ``default`` is one and it came as a list or an array."""
    if isinstance(default, tuple) and isinstance(value, (list, np.ndarray)):
        return tuple(value)
    return value


def variant_metric_keys(config: Any) -> tuple[str, ...]:
    """The metric keys of the variants that ``config`` has, in the order of ``config.VARIANTS``."""
    keys: tuple[str, ...] = ()
    for variant in config.VARIANTS:
        if getattr(config, variant.switch):
            keys += variant.metric_keys
    return keys

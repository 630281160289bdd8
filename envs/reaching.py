"""What every reaching task of the suite shares: reward terms, episode draws, tolerances.

The point-mass and arm environments score a reach the same way (docs/science.md#the-reward):

- ``reward_<cost>`` = -cost_weight * (integral of |d^n x/dt^n|^2 over the step) / J_n, with
  J_n = C_n A^2 / D^(2n-1) the episode's analytic optimum (n = 3: 720 A^2/D^5), so an optimal
  episode scores about -cost_weight in total whatever its amplitude A and duration D;
- ``reward_terminal`` = -terminal_weight * sum_k |x^(k) - target^(k)|^2 (D^k / A)^2 over the
  derivatives k = 0..n-1 of the final state (position, velocity, acceleration for n = 3),
  given on the last step only;
- ``reward_progress`` = progress_weight * (Phi(s') - Phi(s)), Phi(s) = -|x - target| / A and
  Phi = 0 at the end of the episode: a potential difference (Ng et al. 1999), so the shaping
  adds the constant -Phi(s_0) to every undiscounted return and leaves the optimal policy
  unchanged while it gives PPO a dense signal (a terminal penalty alone does not train,
  docs/science.md#the-progress-term). The invariance holds for gamma = 1, the discount these
  fixed-horizon tasks are meant for (the shipped PPO recipe uses it); with gamma < 1 the term
  favours closing the distance early.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from envs import checks
from envs.analytic import derivative_name, unchecked_min_derivative_cost

#: Uniform draws consumed by every episode reset, whatever the variant, so that a seed gives
#: the same episode in the single and the vector environment.
DRAWS_PER_EPISODE = 12

#: Success tolerances: endpoint within this fraction of the amplitude ...
POSITION_TOLERANCE = 0.01
#: ... and terminal speed within this fraction of the minimum-jerk peak speed 1.875 A/D.
SPEED_TOLERANCE = 0.05
#: The most control steps an episode may have, in every family.
MAX_STEPS = 1000


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (all >= 0)."""

    cost_weight: float = 1.0
    terminal_weight: float = 1000.0
    progress_weight: float = 1.0

    def __post_init__(self) -> None:
        for name in ("cost_weight", "terminal_weight", "progress_weight"):
            checks.nonnegative(name, getattr(self, name))


def reward_term_names(order: int) -> tuple[str, str, str]:
    """``('reward_jerk', 'reward_terminal', 'reward_progress')`` for order 3, and so on."""
    return (f"reward_{derivative_name(order)}", "reward_terminal", "reward_progress")


def control_steps(
    duration: float, control_step: float, name: str, minimum: int, maximum: int = MAX_STEPS
) -> int:
    """Control steps of ``duration`` s: a whole number in ``minimum..maximum``, else ValueError."""
    count = duration / control_step
    steps = round(count)
    if abs(count - steps) > 1e-9 * max(1.0, count):
        raise ValueError(
            f"{name} must be a whole number of control steps of {control_step} s, got {duration}"
        )
    if not minimum <= steps <= maximum:
        raise ValueError(
            f"{name} must give {minimum}..{maximum} control steps of {control_step} s, "
            f"got {duration} s ({steps} steps)"
        )
    return steps


def step_reward(cost_term, terminal_term, progress_term):
    """The reward of a step: the sum of its three named terms (floats or arrays alike)."""
    return cost_term + terminal_term + progress_term


def cost_normaliser(order: int, amplitude, duration) -> np.ndarray:
    """J_n of the episode's straight rest-to-rest reach: the cost term's denominator.

    Inputs are validated by the environment's configuration (amplitude > 0, duration > 0).
    """
    return unchecked_min_derivative_cost(order, amplitude, duration)


def terminal_scale(order: int, amplitude, duration) -> np.ndarray:
    """Per-derivative factors D^k / A (k = 0..n-1) that make the final state dimensionless.

    Shape ``(n,) + np.shape(amplitude)``.
    """
    amplitude = np.asarray(amplitude, dtype=np.float64)
    duration = np.asarray(duration, dtype=np.float64)
    powers = np.arange(order).reshape((order,) + (1,) * duration.ndim)
    return duration**powers / amplitude


def draw_uniforms(rng: np.random.Generator) -> np.ndarray:
    """The block of uniforms on [0, 1) that one episode reset consumes.

    ``rng.random(out=row)`` with a row of this length draws the same numbers.
    """
    return rng.random(DRAWS_PER_EPISODE)


def unit_directions(dim: int, u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    """Uniformly distributed unit vectors (B, dim) from two uniform draws per episode.

    1-D: +-1; 2-D: angle 2 pi u1; 3-D: z = 2 u1 - 1 and azimuth 2 pi u2 (Archimedes).
    """
    if dim == 1:
        return np.where(u1 < 0.5, -1.0, 1.0)[:, None]
    if dim == 2:
        angle = 2 * np.pi * u1
        return np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    z = 2 * u1 - 1
    radius = np.sqrt(np.maximum(0.0, 1 - z * z))
    azimuth = 2 * np.pi * u2
    return np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth), z], axis=-1)


def perpendicular_directions(direction: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Unit vectors perpendicular to ``direction`` (B, dim), dim 2 or 3; ``u`` picks one in 3-D."""
    if direction.shape[-1] == 2:
        return np.stack([-direction[:, 1], direction[:, 0]], axis=-1)
    # 3-D: rotate a fixed orthonormal pair around the direction by angle 2 pi u.
    helper = np.where(
        np.abs(direction[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])
    )
    first = np.cross(direction, helper)
    first /= np.linalg.norm(first, axis=-1, keepdims=True)
    second = np.cross(direction, first)
    angle = 2 * np.pi * u[:, None]
    return np.cos(angle) * first + np.sin(angle) * second


class LazyDict(dict):
    """A ``dict`` whose keys are known now and whose values ``compute()`` gives when first read.

    ``info["metrics"]`` and ``info["trajectory"]`` of the suite's environments are lazy dicts:
    the spectral metrics cost more than a whole episode of steps, and training loops that never
    read them do not pay for them. The keys are in the dict from the start (``in``, ``len`` and
    iterating over the keys compute nothing); reading a value, ``items()``, ``values()``,
    ``dict(d)``, ``{**d}``, ``d | other``, ``==``, ``repr``, ``json.dumps``, Gymnasium's merging
    of vector infos (which recurses into dicts through ``items()``), any change to the dict,
    ``copy``, ``deepcopy`` and ``pickle`` (the last three give a plain dict) compute all values
    once, and the dict holds them from then on. ``compute`` must return a dict with exactly
    ``keys``. Only C code that reads a dict's storage directly (``PyDict_Next``) before the
    first read would see the placeholder values (None).
    """

    __slots__ = ("_compute",)

    def __init__(self, keys: Iterable[str], compute: Callable[[], dict]):
        dict.__init__(self, dict.fromkeys(keys))
        self._compute: Callable[[], dict] | None = compute

    @property
    def computed(self) -> bool:
        """Whether the values have been computed."""
        return self._compute is None

    def _fill(self) -> None:
        compute = self._compute
        if compute is not None:
            values = compute()
            if values.keys() != dict.keys(self):
                raise RuntimeError(
                    f"LazyDict: compute() gave keys {sorted(values)}, expected {sorted(self)}"
                )
            dict.update(self, values)
            self._compute = None

    def __getitem__(self, key):
        self._fill()
        return dict.__getitem__(self, key)

    def get(self, key, default=None):
        self._fill()
        return dict.get(self, key, default)

    def __iter__(self):
        # Overridden (though the keys are known) so that dict(d), {**d} and d.copy() do not
        # copy the storage directly but read the values through __getitem__.
        return dict.__iter__(self)

    def values(self):
        self._fill()
        return dict.values(self)

    def items(self):
        self._fill()
        return dict.items(self)

    def __eq__(self, other):
        self._fill()
        if isinstance(other, LazyDict):
            other._fill()
        return dict.__eq__(self, other)

    def __ne__(self, other):
        result = self.__eq__(other)
        return result if result is NotImplemented else not result

    __hash__ = None

    def __repr__(self) -> str:
        self._fill()
        return dict.__repr__(self)

    def __or__(self, other):
        self._fill()
        return dict.__or__(self, other)

    def __ror__(self, other):
        self._fill()
        return dict.__ror__(self, other)

    def copy(self) -> dict:
        self._fill()
        return dict(dict.items(self))

    __copy__ = copy

    def __deepcopy__(self, memo) -> dict:
        return copy.deepcopy(self.copy(), memo)

    def __reduce__(self):
        return (dict, (self.copy(),))

    def __reduce_ex__(self, protocol):
        return self.__reduce__()


def _filling(name: str):
    """The dict method ``name``, computing the values first (for the methods that change it)."""
    method = getattr(dict, name)

    def wrapper(self, *args, **kwargs):
        self._fill()
        return method(self, *args, **kwargs)

    wrapper.__name__ = wrapper.__qualname__ = name
    wrapper.__doc__ = method.__doc__
    return wrapper


for _name in (
    "__setitem__",
    "__delitem__",
    "__ior__",
    "clear",
    "pop",
    "popitem",
    "setdefault",
    "update",
):
    setattr(LazyDict, _name, _filling(_name))
del _name


class EpisodeMetrics(LazyDict):
    """``info["metrics"]`` at an episode's end: a dict of its metrics, computed when first read.

    Of Python floats for one episode (JSON-serialisable); in a vector environment of arrays
    over its copies, each key ``k`` followed by its mask ``_k``. The smoothness metrics cost
    about a quarter of an episode of steps, so loops that never read them do not pay for them.
    """

    __slots__ = ()


class EpisodeTrajectory(LazyDict):
    """``info["trajectory"]`` at an episode's end: a dict of arrays built when first read.

    ``max_steps + 1`` rows for every episode of an environment (NaN after the episode's last
    sample), so that Gymnasium's vector environments can stack the episodes of their copies.
    """

    __slots__ = ()


class HorizonSpec:
    """Mixin of the suite's environments: ``spec`` as ``gym.make``/``gym.make_vec`` set it,
    with ``max_episode_steps`` filled in by the environment's ``max_episode_steps`` (its
    horizon, the longest episode its configuration allows).

    ``gym.make`` sets a spec without ``max_episode_steps`` (the ids register no limit) and puts
    a ``TimeLimit`` above the env only when given ``max_episode_steps``, whose spec then reports
    that limit.
    """

    _spec = None

    @property
    def spec(self):
        return self._spec

    @spec.setter
    def spec(self, value) -> None:
        if value is not None and value.max_episode_steps is None:
            value = dataclasses.replace(value, max_episode_steps=self.max_episode_steps)
        self._spec = value

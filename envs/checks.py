"""Argument checks shared by the analytic core, the environments and the agents.

Every check raises ``ValueError`` with a message that names the parameter and the range it
must lie in, so that bad input never turns into a silent NaN further down.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

MIN_ORDER = 2
MAX_ORDER = 6


def finite_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array; raise if any entry is NaN or infinite."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(
            f"{name} must be a real number or array of real numbers, got {value!r}"
        ) from error
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {value!r}")
    return array


def positive_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array of finite numbers > 0."""
    array = finite_array(name, value)
    if np.any(array <= 0):
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return array


def nonnegative(name: str, value) -> float:
    """A finite real scalar >= 0."""
    if isinstance(value, bool) or not isinstance(value, Real) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite real number >= 0, got {value!r}")
    if value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return float(value)


def positive(name: str, value) -> float:
    """A finite real scalar > 0."""
    if isinstance(value, bool) or not isinstance(value, Real) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite real number > 0, got {value!r}")
    if value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return float(value)


def probability(name: str, value) -> float:
    """A finite real scalar in [0, 1]."""
    if isinstance(value, bool) or not isinstance(value, Real) or not np.isfinite(value):
        raise ValueError(f"{name} must be a real number in [0, 1], got {value!r}")
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value!r}")
    return float(value)


def integer(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """An integer in ``[minimum, maximum]`` (no upper limit when ``maximum`` is None)."""
    allowed = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{name} must be an integer {allowed}, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be an integer {allowed}, got {value!r}")
    return int(value)


def order(value, name: str = "order") -> int:
    """A derivative order n in 2..6 (acceleration, jerk, snap, crackle, pop)."""
    return integer(name, value, MIN_ORDER, MAX_ORDER)


def interval(name: str, value, low: float = -np.inf, high: float = np.inf) -> tuple[float, float]:
    """A pair ``(min, max)`` of finite numbers with ``low <= min <= max <= high``."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a pair (min, max), got {value!r}") from error
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if lo > hi:
        raise ValueError(f"{name} must have min <= max, got {value!r}")
    if lo < low or hi > high:
        raise ValueError(f"{name} must lie within [{low}, {high}], got {value!r}")
    return lo, hi


def same_shape(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    if a.shape != b.shape:
        raise ValueError(
            f"{name_a} and {name_b} must have the same shape, got {a.shape} and {b.shape}"
        )

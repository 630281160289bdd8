"""Per-episode movement metrics: cost ratios, endpoint accuracy, and smoothness (SPARC, LDLJ).

Everything here is pure numpy and vectorised over episodes: pass E episodes at once as arrays
with a leading episode axis; shorter episodes are padded with NaN at the end of their rows.
Units are SI (metres, seconds); ``A`` is the amplitude ``|target - start|`` and ``D`` the
movement duration.

Smoothness metrics (Balasubramanian et al. 2012, J NeuroEng Rehabil 9:47, and 2015,
J NeuroEng Rehabil 12:112; docs/science.md#smoothness-metrics), computed as the public reference
implementation siva82kb/smoothness does, so values compare with the literature:

* :func:`sparc`, the spectral arc length of a speed profile (dimensionless, <= 0; closer to 0
  is smoother);
* :func:`ldlj`, the log dimensionless jerk of a speed profile (dimensionless; larger, i.e.
  less negative, is smoother).

Both reproduce the reference's doctests: the speed profile ``exp(-5 t^2)`` on
``t = np.arange(-1, 1, 0.01)`` sampled at 100 Hz gives SPARC = -1.41403 and LDLJ = -5.81636.

:func:`movement_metrics` turns a batch of recorded episodes into a dict of per-episode
arrays (cost ratio to the analytic optimum, endpoint error, success, movement time, peak-speed
ratio, path deviation, LDLJ, SPARC, ...).

Timing (a sanity note, not a test; measured on a 2-core CPU machine, numpy's FFT is
single-threaded): :func:`sparc` of 1024 rows of 50 samples (one batched real FFT of
1024 x 1024 points; rows are grouped by FFT size, not by length, so NaN-padded rows of
mixed lengths cost at most one FFT per power of two) takes 5-8 ms, :func:`ldlj` about
0.5 ms, and :func:`movement_metrics` of 1024 episodes of 51 samples in 2-D about 18 ms.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs import checks
from envs.analytic import DERIVATIVE_NAMES, min_derivative_cost

__all__ = ["ldlj", "metric_keys", "movement_metrics", "sparc"]

FloatArray = NDArray[np.float64]

#: Slack (s) when selecting the samples of the movement window ``t <= D``.
TIME_SLACK = 1e-9


# --------------------------------------------------------------------------------------------
# Speed rows: 1-D or 2-D, NaN padded at the end
# --------------------------------------------------------------------------------------------


def _speed_rows(
    speed: ArrayLike, sample_rate: ArrayLike
) -> tuple[FloatArray, np.ndarray, FloatArray, bool]:
    """Validate ``speed`` and ``sample_rate``; return zero-filled rows, lengths, rates, 1-D flag.

    Each row's length is its finite prefix; everything after must be NaN (padding).
    """
    try:
        array = np.asarray(speed, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"speed must be an array of real numbers, got {speed!r}") from error
    if array.ndim not in (1, 2):
        raise ValueError(f"speed must have shape (T,) or (E, T), got shape {array.shape}")
    one_d = array.ndim == 1
    rows = array[None, :] if one_d else array
    if np.any(np.isinf(rows)):
        raise ValueError("speed must not contain inf (NaN is allowed only as end padding)")
    finite = np.isfinite(rows)
    count, width = rows.shape
    lengths = np.where(finite.all(axis=1), width, np.argmin(finite, axis=1))
    beyond = np.arange(width)[None, :] >= lengths[:, None]
    if np.any(finite & beyond):
        raise ValueError(
            "speed may contain NaN only as padding at the end of a row (a finite value "
            "follows a NaN)"
        )
    rate = checks.positive_array("sample_rate", sample_rate)
    if rate.ndim > 1 or (rate.ndim == 1 and (one_d or rate.shape[0] != count)):
        raise ValueError(
            f"sample_rate must be a scalar or, for 2-D speed, of shape ({count},); "
            f"got shape {rate.shape}"
        )
    rate = np.broadcast_to(rate, (count,)).astype(np.float64)
    return np.where(beyond, 0.0, rows), lengths, rate, one_d


def _finish(values: FloatArray, one_d: bool) -> float | FloatArray:
    return float(values[0]) if one_d else values


def _unit_scale(rows: FloatArray) -> FloatArray:
    """Rows scaled by a power of two so that each row's max |v| lies in [0.5, 1).

    Both metrics are invariant to the speed's scale, and a power-of-two scaling commutes with
    floating-point rounding, so results are bit-for-bit those of the unscaled data, while tiny
    (1e-300) or huge (1e300) speeds no longer underflow or overflow in v_peak^2 or |F|.
    """
    exponent = np.frexp(np.max(np.abs(rows), axis=1, initial=0.0))[1]
    return np.ldexp(rows, -exponent[:, None])


# --------------------------------------------------------------------------------------------
# SPARC
# --------------------------------------------------------------------------------------------


def _sparc_rows(
    rows: FloatArray,
    lengths: np.ndarray,
    rate: FloatArray,
    pad_level: int,
    cutoff: float,
    threshold: float,
) -> FloatArray:
    """SPARC of each zero-filled row over its first ``lengths`` samples (see :func:`sparc`).

    Rows are grouped by FFT size (a power of two), not by length: zero-padding a row to the
    FFT size is what the reference does, so the trailing zeros of shorter rows are harmless.
    """
    out = np.full(rows.shape[0], np.nan)
    rows = _unit_scale(rows)
    # ceil(log2 n) for integers n >= 1 is the bit length of n - 1: frexp's exponent, exactly.
    exponents = np.where(lengths >= 1, np.frexp(np.maximum(lengths - 1, 0))[1], -1)
    for exponent in np.unique(exponents):
        if exponent < 0:
            continue  # empty rows: undefined
        members = np.flatnonzero(exponents == exponent)
        nfft = 2 ** (int(exponent) + pad_level)
        step = rate[members] / nfft  # Hz per frequency bin
        # Bins k with f_k = k * step <= cutoff; floor() then a one-bin correction each way
        # so that the comparison is the reference's own (f_k <= cutoff on f_k = k * step).
        last_bin = np.floor(cutoff / step).astype(np.int64)
        last_bin += (last_bin + 1) * step <= cutoff
        last_bin -= last_bin * step > cutoff
        band = np.minimum(last_bin + 1, nfft)  # number of bins in the cut-off band
        width = int(band.max())
        signal = rows[members, : min(rows.shape[1], nfft)]
        if width <= nfft // 2 + 1:  # the band lies below Nyquist: the real FFT suffices
            magnitude = np.abs(np.fft.rfft(signal, nfft, axis=1))
        else:  # cut-off beyond Nyquist: the reference then reads the mirrored half too
            magnitude = np.abs(np.fft.fft(signal, nfft, axis=1))
        peak = magnitude.max(axis=1)  # max over the whole spectrum (= |F(0)| if speed >= 0)
        usable = peak > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            spectrum = magnitude[:, :width] / peak[:, None]
        in_band = np.arange(width)[None, :] < band[:, None]
        above = (spectrum >= threshold) & in_band & usable[:, None]
        found = above.any(axis=1)
        first = np.argmax(above, axis=1)
        last = width - 1 - np.argmax(above[:, ::-1], axis=1)
        # Arc length over bins first..last, frequency normalised by the selected band's
        # width f_last - f_first (the reference's normalisation): each bin step is
        # 1 / (last - first) long in normalised frequency.
        span = np.maximum(last - first, 1)
        d_spectrum = np.diff(np.where(usable[:, None], spectrum, 0.0), axis=1)
        index = np.arange(width - 1)[None, :]
        segment = (index >= first[:, None]) & (index < last[:, None])
        pieces = np.sqrt((1.0 / span[:, None]) ** 2 + d_spectrum**2)
        arc = -np.sum(np.where(segment, pieces, 0.0), axis=1)
        out[members] = np.where(found, arc, np.nan)
    return out


def sparc(
    speed: ArrayLike,
    sample_rate: ArrayLike,
    pad_level: int = 4,
    cutoff: float = 10.0,
    amplitude_threshold: float = 0.05,
) -> float | FloatArray:
    """Spectral arc length (SPARC) of speed profiles (Balasubramanian et al. 2012, 2015).

    For a row of N samples v_0..v_{N-1} (m/s) at ``sample_rate`` f_s (Hz), as the reference
    implementation siva82kb/smoothness ``sparc`` computes it:

    1. FFT zero-padded to N_fft = 2^(ceil(log2 N) + pad_level) points, frequencies
       f_k = k f_s / N_fft (Hz);
    2. normalised magnitude spectrum V_k = |F_k| / max_j |F_j| (= |F_k| / |F_0| for a
       non-negative speed);
    3. keep the bins with f_k <= ``cutoff`` (Hz); among them choose the first and last bin
       with V_k >= ``amplitude_threshold`` (the adaptive cut-off w_c is the last one's
       frequency);
    4. SPARC = -sum_k sqrt((Delta f / (f_last - f_first))^2 + (V_{k+1} - V_k)^2) over the
       chosen bins, i.e. minus the arc length of V against frequency normalised to [0, 1].

    SPARC is dimensionless and <= 0 (about -1.4 to -1.6 for a smooth bell-shaped profile);
    a more negative value is less smooth. It is invariant to the speed's scale.

    Args:
        speed: (T,) or (E, T) speed samples (m/s). Shorter rows of a 2-D array are padded
            with NaN at the end; each row uses its finite prefix.
        sample_rate: f_s (Hz) > 0; a scalar, or (E,) for 2-D ``speed``.
        pad_level: extra powers of two of zero padding (integer >= 0).
        cutoff: the largest frequency considered (Hz) > 0.
        amplitude_threshold: V threshold of the adaptive cut-off, in (0, 1].

    Returns:
        A float for 1-D ``speed``, an (E,) array for 2-D. NaN for an empty or all-zero row.
    """
    pad = checks.integer("pad_level", pad_level, 0)
    fc = checks.positive("cutoff", cutoff)
    threshold = checks.positive("amplitude_threshold", amplitude_threshold)
    if threshold > 1:
        raise ValueError(f"amplitude_threshold must be in (0, 1], got {amplitude_threshold!r}")
    rows, lengths, rate, one_d = _speed_rows(speed, sample_rate)
    return _finish(_sparc_rows(rows, lengths, rate, pad, fc, threshold), one_d)


# --------------------------------------------------------------------------------------------
# LDLJ
# --------------------------------------------------------------------------------------------


def _ldlj_rows(rows: FloatArray, lengths: np.ndarray, rate: FloatArray) -> FloatArray:
    """LDLJ of each zero-filled row over its first ``lengths`` samples (see :func:`ldlj`)."""
    dt = 1.0 / rate
    rows = _unit_scale(rows)
    count, width = rows.shape
    peak = np.max(np.abs(rows), axis=1, initial=0.0)
    if width >= 3:
        second = np.diff(rows, 2, axis=1)  # v_{j+2} - 2 v_{j+1} + v_j, as np.diff(v, 2)
        valid = np.arange(width - 2)[None, :] < (lengths - 2)[:, None]
        jerk = np.where(valid, second, 0.0) / dt[:, None] ** 2  # m/s^3
        integral = np.sum(jerk**2, axis=1) * dt  # m^2/s^5
    else:
        integral = np.zeros(count)
    duration = lengths * dt  # the reference's D = N / f_s
    defined = (lengths >= 3) & (peak > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dimensionless = duration**3 / peak**2 * integral
        value = -np.log(dimensionless)
    return np.where(defined, value, np.nan)


def ldlj(speed: ArrayLike, sample_rate: ArrayLike) -> float | FloatArray:
    """Log dimensionless jerk of speed profiles (LDLJ, speed form; Balasubramanian et al.).

    LDLJ = -ln( D^3 / v_peak^2 * integral |d^2 v / dt^2|^2 dt ), discretised as the reference
    siva82kb/smoothness ``log_dimensionless_jerk(v, fs, data_type='speed', dim_type='max')``
    does: dt = 1 / f_s, D = N dt (N samples), v_peak = max_j |v_j|,
    d^2 v / dt^2 ~ (v_{j+2} - 2 v_{j+1} + v_j) / dt^2 (N - 2 values) and the integral a plain
    sum times dt. Dimensionless; larger (less negative) is smoother. For the continuous
    minimum-jerk speed profile the argument is 720 / 1.875^2 = 204.8 (LDLJ = -5.322);
    sampled, the value approaches it as 1 / N.

    Args:
        speed: (T,) or (E, T) speed samples (m/s), NaN padded at the end of shorter rows.
        sample_rate: f_s (Hz) > 0; a scalar, or (E,) for 2-D ``speed``.

    Returns:
        A float for 1-D ``speed``, an (E,) array for 2-D. NaN for rows of fewer than 3
        samples or all-zero speed; +inf where the discrete second derivative vanishes.
    """
    rows, lengths, rate, one_d = _speed_rows(speed, sample_rate)
    return _finish(_ldlj_rows(rows, lengths, rate), one_d)


# --------------------------------------------------------------------------------------------
# Episode metrics
# --------------------------------------------------------------------------------------------


def metric_keys(order: int = 3) -> tuple[str, ...]:
    """The keys of the dict :func:`movement_metrics` returns, in order.

    They are read off that dict for a fixed one-episode input (once per order), so they are
    the keys its metric groups write.
    """
    return _keys_of_order(checks.order(order))


@functools.cache
def _keys_of_order(n: int) -> tuple[str, ...]:
    pos = np.array([[[0.0], [1.0]]])  # one 1-D episode of two samples, 0 -> 1 m in 1 s
    metrics = movement_metrics(
        np.array([[0.0, 1.0]]),
        pos,
        np.zeros_like(pos),
        pos[:, 0],
        pos[:, 1],
        np.ones(1),
        np.zeros(1),
        order=n,
        position_tolerance=0.0,
        speed_tolerance=0.0,
    )
    return tuple(metrics)


def _per_episode(name: str, value: ArrayLike, episodes: int, *, nonnegative: bool) -> FloatArray:
    array = checks.finite_array(name, value)
    if nonnegative and np.any(array < 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    if array.ndim == 0:
        return np.full(episodes, float(array))
    if array.shape != (episodes,):
        raise ValueError(f"{name} must be a scalar or of shape ({episodes},), got {array.shape}")
    return array.copy()


def _float_array(name: str, value: ArrayLike) -> FloatArray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from error


def _trajectories(
    t: ArrayLike, pos: ArrayLike, vel: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``t`` (E, T), ``pos`` and ``vel`` (E, T, dim) as float64, shapes checked (not values)."""
    time = _float_array("t", t)
    if time.ndim != 2:
        raise ValueError(f"t must have shape (E, T), got shape {time.shape}")
    episodes, steps = time.shape
    if steps < 1:
        raise ValueError("t must hold at least one sample (the start state) per episode")
    position = _float_array("pos", pos)
    velocity = _float_array("vel", vel)
    if position.ndim != 3 or position.shape[:2] != (episodes, steps):
        raise ValueError(f"pos must have shape ({episodes}, {steps}, dim), got {position.shape}")
    dim = position.shape[2]
    if not 1 <= dim <= 3:
        raise ValueError(f"pos must have dim in 1..3 on its last axis, got {dim}")
    checks.same_shape("vel", velocity, "pos", position)
    return time, position, velocity


def _endpoints(
    start: ArrayLike, target: ArrayLike, duration: ArrayLike, episodes: int, dim: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``start``, ``target`` (E, dim) and ``duration`` (E,), checked finite (``duration`` > 0)."""
    origin = checks.finite_array("start", start)
    goal = checks.finite_array("target", target)
    if origin.shape != (episodes, dim):
        raise ValueError(f"start must have shape ({episodes}, {dim}), got {origin.shape}")
    checks.same_shape("target", goal, "start", origin)
    period = checks.positive_array("duration", duration)
    if period.shape != (episodes,):
        raise ValueError(f"duration must have shape ({episodes},), got {period.shape}")
    return origin, goal, period


def _episode_returns(returns: ArrayLike | None, episodes: int) -> FloatArray:
    """A copy of ``returns`` (E,), or NaN for each episode where it is None."""
    if returns is None:
        return np.full(episodes, np.nan)
    episode_return = _float_array("returns", returns).copy()
    if episode_return.shape != (episodes,):
        raise ValueError(f"returns must have shape ({episodes},), got {episode_return.shape}")
    return episode_return


class _Episodes(NamedTuple):
    """Validated episodes, each cut to its recorded samples and its movement window."""

    time: FloatArray  #: (E, T) ``t`` as given
    pos: FloatArray  #: (E, T, dim) position, 0 after the recorded samples
    vel: FloatArray  #: (E, T, dim) velocity, 0 after the recorded samples
    recorded: np.ndarray  #: (E,) number of recorded samples (the common finite prefix)
    kept: np.ndarray  #: (E, T) True at the recorded samples
    window: np.ndarray  #: (E, T) True in the movement window (recorded, t <= D + slack)
    window_length: np.ndarray  #: (E,) samples in the window (>= 1)
    window_speed: FloatArray  #: (E, T) |vel| in the window, 0 outside it
    start: FloatArray  #: (E, dim)
    target: FloatArray  #: (E, dim)
    amplitude: FloatArray  #: (E,) |target - start|
    duration: FloatArray  #: (E,) D


def _episodes(
    time: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    origin: FloatArray,
    goal: FloatArray,
    period: FloatArray,
) -> _Episodes:
    """Each episode's recorded samples (the common finite prefix of t, pos, vel) and window."""
    episodes, steps = time.shape
    for label, first in (("t", time[:, 0]), ("pos", position[:, 0]), ("vel", velocity[:, 0])):
        if not np.all(np.isfinite(first)):
            raise ValueError(f"{label} must be finite at the first sample (the start state)")
    if np.any(np.abs(time[:, 0]) > TIME_SLACK):
        raise ValueError("t must be the time since movement onset: t[:, 0] must be 0")
    finite = (
        np.isfinite(time) & np.isfinite(position).all(axis=2) & np.isfinite(velocity).all(axis=2)
    )
    recorded = np.where(finite.all(axis=1), steps, np.argmin(finite, axis=1))
    kept = np.arange(steps)[None, :] < recorded[:, None]
    if steps > 1:
        with np.errstate(invalid="ignore"):
            if np.any(kept[:, 1:] & ~(np.diff(time, axis=1) > 0)):
                raise ValueError("t must be strictly increasing along each episode")
    clean_pos = np.where(kept[:, :, None], position, 0.0)
    clean_vel = np.where(kept[:, :, None], velocity, 0.0)
    # The movement window: samples with t <= D; its last one is the end of the movement.
    window = np.where(kept, time, np.inf) <= period[:, None] + TIME_SLACK
    speed = np.linalg.norm(clean_vel, axis=2)
    return _Episodes(
        time=time,
        pos=clean_pos,
        vel=clean_vel,
        recorded=recorded,
        kept=kept,
        window=window,
        window_length=window.sum(axis=1),  # >= 1 because t[:, 0] = 0 < D
        window_speed=np.where(window, speed, 0.0),
        start=origin,
        target=goal,
        amplitude=np.linalg.norm(goal - origin, axis=1),
        duration=period,
    )


# Metric groups: each returns its keys, in the order movement_metrics lists them.


def _cost_metrics(n: int, cost: FloatArray, ep: _Episodes) -> dict[str, FloatArray]:
    """``{name}_cost`` and ``{name}_ratio`` (cost / J_n, NaN where A = 0)."""
    name = DERIVATIVE_NAMES[n]
    with np.errstate(divide="ignore", invalid="ignore"):
        optimum = min_derivative_cost(n, ep.amplitude, ep.duration)
        ratio = np.where(ep.amplitude > 0, cost / optimum, np.nan)
    return {f"{name}_cost": cost, f"{name}_ratio": ratio}


def _endpoint_metrics(
    ep: _Episodes, position_tol: FloatArray, speed_tol: FloatArray
) -> dict[str, FloatArray]:
    """``endpoint_error``, ``terminal_speed`` at the window's last sample, and ``success``."""
    rows = np.arange(ep.time.shape[0])
    end = ep.window_length - 1
    error = np.linalg.norm(ep.pos[rows, end] - ep.target, axis=1)
    terminal = np.linalg.norm(ep.vel[rows, end], axis=1)
    success = ((error <= position_tol) & (terminal <= speed_tol)).astype(np.float64)
    return {"endpoint_error": error, "terminal_speed": terminal, "success": success}


def _timing_metrics(ep: _Episodes, position_tol: FloatArray) -> dict[str, FloatArray]:
    """``movement_time``: the first sample after the last one outside the tolerance."""
    episodes, steps = ep.time.shape
    distance = np.linalg.norm(ep.pos - ep.target[:, None, :], axis=2)
    outside = ep.kept & (distance > position_tol[:, None])
    last_outside = np.where(
        outside.any(axis=1), steps - 1 - np.argmax(outside[:, ::-1], axis=1), -1
    )
    settle = last_outside + 1
    settled = settle < ep.recorded
    at = ep.time[np.arange(episodes), np.minimum(settle, steps - 1)]
    return {"movement_time": np.where(settled, at, np.nan)}


def _speed_metrics(ep: _Episodes) -> dict[str, FloatArray]:
    """``peak_speed`` over the window and ``peak_speed_ratio`` (to A / D; NaN where A = 0)."""
    peak_speed = ep.window_speed.max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ep.amplitude > 0, peak_speed * ep.duration / ep.amplitude, np.nan)
    return {"peak_speed": peak_speed, "peak_speed_ratio": ratio}


def _path_metrics(ep: _Episodes) -> dict[str, FloatArray]:
    """``max_path_deviation`` from the straight start-target line over the window."""
    episodes, _, dim = ep.pos.shape
    if dim == 1:
        return {"max_path_deviation": np.zeros(episodes)}
    moving = ep.amplitude > 0
    delta = ep.target - ep.start
    unit = np.where(moving[:, None], delta / np.where(moving, ep.amplitude, 1.0)[:, None], 0.0)
    relative = ep.pos - ep.start[:, None, :]
    along = np.einsum("etd,ed->et", relative, unit)
    perpendicular = relative - along[:, :, None] * unit[:, None, :]
    offset = np.linalg.norm(perpendicular, axis=2)
    return {"max_path_deviation": np.where(ep.window, offset, 0.0).max(axis=1)}


def _smoothness_metrics(ep: _Episodes) -> dict[str, FloatArray]:
    """``ldlj`` and ``sparc`` of the window's speed at sample rate 1 / (t[1] - t[0])."""
    episodes, steps = ep.time.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        if steps > 1:
            rate = np.where(ep.recorded >= 2, 1.0 / (ep.time[:, 1] - ep.time[:, 0]), np.nan)
        else:
            rate = np.full(episodes, np.nan)
    has_rate = np.isfinite(rate)
    smooth_rate = np.where(has_rate, rate, 1.0)
    smooth_length = np.where(has_rate, ep.window_length, 0)  # 0: undefined (NaN)
    return {
        "ldlj": _ldlj_rows(ep.window_speed, smooth_length, smooth_rate),
        "sparc": _sparc_rows(ep.window_speed, smooth_length, smooth_rate, 4, 10.0, 0.05),
    }


def movement_metrics(
    t: ArrayLike,
    pos: ArrayLike,
    vel: ArrayLike,
    start: ArrayLike,
    target: ArrayLike,
    duration: ArrayLike,
    cost: ArrayLike,
    *,
    order: int = 3,
    position_tolerance: ArrayLike,
    speed_tolerance: ArrayLike,
    returns: ArrayLike | None = None,
) -> dict[str, FloatArray]:
    """Per-episode metrics of E recorded reaching movements, all at once.

    The movement window is the samples with t <= D (+1e-9 s slack); its last sample, the
    last finite one with t <= D, is "the end of the movement". Samples after D (a hold
    period, if recorded) count only for ``movement_time``.

    Args:
        t: (E, T) time since movement onset (s); t[:, 0] = 0 is the start state; strictly
            increasing along each row, uniformly sampled (the smoothness metrics use
            sample_rate = 1 / (t[1] - t[0])).
        pos, vel: (E, T, dim) position (m) and velocity (m/s), dim in 1..3.
        start, target: (E, dim) start and final target (after any jump) (m).
        duration: (E,) movement duration D (s) > 0.
        cost: (E,) the integral of |d^n x / dt^n|^2 over the movement window, already
            integrated (by the environment, exactly), in m^2/s^(2n-1), >= 0.
        order: n in 2..6, the derivative the cost penalises (3: jerk).
        position_tolerance: (E,) or scalar (m) >= 0.
        speed_tolerance: (E,) or scalar (m/s) >= 0.
        returns: (E,) episode returns, or None.

    Rows of ``t``, ``pos`` and ``vel`` may be NaN padded at the end after an episode ended:
    each episode uses the common finite prefix of its ``t``, ``pos`` and ``vel`` rows.

    Returns:
        A dict of (E,) float64 arrays (keys as :func:`metric_keys`), with name the order's
        derivative name ("jerk" for n = 3):

        * ``{name}_cost``: ``cost`` (m^2/s^(2n-1));
        * ``{name}_ratio``: cost / J_n with J_n = C_n A^2 / D^(2n-1) the rest-to-rest optimum
          (C_3 = 720); >= 1 for any rest-to-rest movement, NaN where A = 0;
        * ``endpoint_error``: |pos - target| at the end of the movement (m);
        * ``terminal_speed``: |vel| there (m/s);
        * ``success``: 1.0 where endpoint_error <= position_tolerance and
          terminal_speed <= speed_tolerance, else 0.0;
        * ``movement_time``: the time of the first sample from which on the position stays
          within position_tolerance of target through the rest of the recorded episode (s);
          NaN if the last recorded sample is outside;
        * ``peak_speed``: max |vel| over the movement window (m/s);
        * ``peak_speed_ratio``: peak_speed / (A / D), the peak-to-mean speed ratio (1.875 for
          minimum jerk, docs/science.md#the-order-n-family); NaN where A = 0;
        * ``max_path_deviation``: max distance of pos from the straight start-target line
          over the movement window (m); 0 in 1-D; the distance from ``start`` where A = 0;
        * ``ldlj``, ``sparc``: :func:`ldlj` and :func:`sparc` of |vel| over the window,
          sample_rate = 1 / (t[1] - t[0]); NaN for an episode of a single sample;
        * ``amplitude``: A = |target - start| (m); ``duration``: D (s);
        * ``return``: a copy of ``returns``, or NaN.
    """
    n = checks.order(order)
    time, position, velocity = _trajectories(t, pos, vel)
    episodes, _, dim = position.shape
    origin, goal, period = _endpoints(start, target, duration, episodes, dim)
    integral = _per_episode("cost", cost, episodes, nonnegative=True)
    if np.ndim(cost) != 1:
        raise ValueError(f"cost must have shape ({episodes},), got {np.shape(cost)}")
    position_tol = _per_episode(
        "position_tolerance", position_tolerance, episodes, nonnegative=True
    )
    speed_tol = _per_episode("speed_tolerance", speed_tolerance, episodes, nonnegative=True)
    episode_return = _episode_returns(returns, episodes)
    ep = _episodes(time, position, velocity, origin, goal, period)
    metrics = {
        **_cost_metrics(n, integral, ep),
        **_endpoint_metrics(ep, position_tol, speed_tol),
        **_timing_metrics(ep, position_tol),
        **_speed_metrics(ep),
        **_path_metrics(ep),
        **_smoothness_metrics(ep),
        "amplitude": ep.amplitude,
        "duration": period.copy(),
        "return": episode_return,
    }
    return {key: np.asarray(value, dtype=np.float64) for key, value in metrics.items()}

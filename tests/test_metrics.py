"""Oracles for the episode metrics (envs/metrics.py; docs/science.md).

Tolerances:
* the public doctests of siva82kb/smoothness print 5 decimals (1e-4 asked) and, in an
  older version, 12 significant digits (so 1e-10 covers print rounding plus FFT round-off);
* a loop port of the reference algorithm is matched to 1e-12 (the FFT paths differ, real vs
  complex, so only round-off separates them);
* exact polynomial identities in float64 (ratio of the optimum to itself, the peak speed at
  a sample placed at D/2, the straight path) to 1e-12;
* quadrature with scipy's adaptive quad to 1e-9 relative;
* batched vs row-by-row and padded vs unpadded to 1e-12 (they differ at most by the order of
  floating-point reductions).
"""

from __future__ import annotations

from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from envs.analytic import min_derivative, min_jerk, min_jerk_cost
from envs.metrics import ldlj, metric_keys, movement_metrics, sparc

EXACT = 1e-12
QUADRATURE = 1e-9

# The reference's doctest profile (siva82kb/smoothness): exp(-5 t^2), t in [-1, 1), 100 Hz.
DOCTEST_T = np.arange(-1, 1, 0.01)
DOCTEST_SPEED = np.exp(-5 * DOCTEST_T**2)
DOCTEST_RATE = 100.0


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def reference_sparc(speed, fs, padlevel=4, fc=10.0, amp_th=0.05):
    """A plain loop port of the reference algorithm (siva82kb/smoothness ``sparc``)."""
    speed = np.asarray(speed, dtype=float)
    nfft = int(2 ** (np.ceil(np.log2(len(speed))) + padlevel))
    freq = np.arange(0, fs, fs / nfft)
    mag = np.abs(np.fft.fft(speed, nfft))
    mag = mag / mag.max()
    keep = np.flatnonzero(freq <= fc)
    freq, mag = freq[keep], mag[keep]
    above = np.flatnonzero(mag >= amp_th)
    if above.size == 0:
        return np.nan  # the reference raises IndexError here: no bin in the band passes
    freq, mag = freq[above[0] : above[-1] + 1], mag[above[0] : above[-1] + 1]
    total = 0.0
    for k in range(len(freq) - 1):
        total += np.sqrt(
            ((freq[k + 1] - freq[k]) / (freq[-1] - freq[0])) ** 2 + (mag[k + 1] - mag[k]) ** 2
        )
    return -total


def reference_ldlj(speed, fs):
    """A plain loop port of the reference LDLJ (speed data, dim_type 'max')."""
    speed = np.asarray(speed, dtype=float)
    dt = 1.0 / fs
    duration = len(speed) * dt
    peak = np.max(np.abs(speed))
    total = 0.0
    for j in range(len(speed) - 2):
        # np.diff(v, 2) as the reference: a difference of differences (same rounding).
        jerk = ((speed[j + 2] - speed[j + 1]) - (speed[j + 1] - speed[j])) / dt**2
        total += jerk**2 * dt
    return -np.log(duration**3 / peak**2 * total)


def reach(start, target, duration, samples, *, order=3, hold=0, tremor=None):
    """One episode of the order-n minimiser sampled at the control steps.

    ``samples`` points span [0, D] (odd: D/2 is a sample); ``hold`` extra samples at the same
    step follow at rest. ``tremor`` = (frequency Hz, amplitude m) superposes
    a sin(w (t - D/2)) along the line and, in 2-D/3-D, a sin(w t) across it, with the exact
    analytic velocity.
    """
    start, target = (
        np.atleast_1d(np.asarray(start, float)),
        np.atleast_1d(np.asarray(target, float)),
    )
    step = duration / (samples - 1)
    t = np.concatenate(
        [np.linspace(0, duration, samples), duration + step * np.arange(1, hold + 1)]
    )
    profile = min_derivative(order, start, target, duration, t)
    pos, vel = profile[0], profile[1]
    if tremor is not None:
        frequency, amplitude = tremor
        w = 2 * np.pi * frequency
        along = (target - start) / np.linalg.norm(target - start)
        moving = t <= duration
        pos = pos + (moving * amplitude * np.sin(w * (t - duration / 2)))[:, None] * along
        vel = vel + (moving * amplitude * w * np.cos(w * (t - duration / 2)))[:, None] * along
        if start.size > 1:
            across = np.zeros_like(along)
            across[0], across[1] = -along[1], along[0]
            across /= np.linalg.norm(across)
            pos = pos + (moving * amplitude * np.sin(w * t))[:, None] * across
            vel = vel + (moving * amplitude * w * np.cos(w * t))[:, None] * across
    return t, pos, vel


def tremor_jerk_cost(start, target, duration, frequency, amplitude):
    """Integral of |jerk|^2 over [0, D] of ``reach(..., tremor=...)`` by adaptive quadrature."""
    start, target = (
        np.atleast_1d(np.asarray(start, float)),
        np.atleast_1d(np.asarray(target, float)),
    )
    w = 2 * np.pi * frequency
    along = (target - start) / np.linalg.norm(target - start)
    across = np.zeros_like(along)
    if start.size > 1:
        across[0], across[1] = -along[1], along[0]
        across /= np.linalg.norm(across)

    def integrand(time):
        jerk = min_jerk(start, target, duration, np.array([time]))[3][0]
        # d^3/dt^3 of a sin(w t') is -a w^3 cos(w t').
        jerk = jerk - amplitude * w**3 * np.cos(w * (time - duration / 2)) * along
        jerk = jerk - amplitude * w**3 * np.cos(w * time) * across
        return float(jerk @ jerk)

    return quad(integrand, 0, duration, limit=400, epsabs=0, epsrel=1e-12)[0]


def stack(episodes):
    """Stack episodes (t, pos, vel) of different lengths, NaN padding at the end."""
    width = max(len(e[0]) for e in episodes)
    dim = episodes[0][1].shape[1]
    t = np.full((len(episodes), width), np.nan)
    pos = np.full((len(episodes), width, dim), np.nan)
    vel = np.full((len(episodes), width, dim), np.nan)
    for i, (ti, pi, vi) in enumerate(episodes):
        t[i, : len(ti)], pos[i, : len(ti)], vel[i, : len(ti)] = ti, pi, vi
    return t, pos, vel


def metrics_of(episodes, starts, targets, durations, costs, **kwargs):
    t, pos, vel = stack(episodes)
    kwargs.setdefault("position_tolerance", 1e-3)
    kwargs.setdefault("speed_tolerance", 1e-2)
    return movement_metrics(
        t,
        pos,
        vel,
        np.atleast_2d(np.asarray(starts, float)),
        np.atleast_2d(np.asarray(targets, float)),
        np.asarray(durations, float),
        np.asarray(costs, float),
        **kwargs,
    )


def assert_same_metrics(a, b, rtol=EXACT):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_allclose(
            a[key], b[key], rtol=rtol, atol=1e-15, equal_nan=True, err_msg=key
        )


# --------------------------------------------------------------------------------------------
# SPARC and LDLJ against the public reference
# --------------------------------------------------------------------------------------------


def test_sparc_reproduces_the_reference_doctest():
    value = sparc(DOCTEST_SPEED, DOCTEST_RATE)
    assert isinstance(value, float)
    assert abs(value - -1.41403) <= 1e-4  # newer doctest, '%.5f'
    assert abs(value - -1.41403126171) <= 1e-10  # older doctest, 12 significant digits


def test_ldlj_reproduces_the_reference_doctest():
    value = ldlj(DOCTEST_SPEED, DOCTEST_RATE)
    assert isinstance(value, float)
    assert abs(value - -5.81636) <= 1e-4
    assert abs(value - -5.81635741476) <= 1e-10
    # The same doctests print the dimensionless jerk itself: -335.746837033 (= -exp(-LDLJ)).
    assert abs(np.exp(-value) - 335.746837033) <= 1e-8 * 335.746837033


@settings(max_examples=60, deadline=None)
@given(
    data=st.lists(st.floats(-1.0, 2.0), min_size=1, max_size=300),
    rate=st.floats(20.0, 2000.0),
    cutoff_fraction=st.floats(0.01, 0.99),
    threshold=st.floats(0.01, 0.95),
    pad_level=st.integers(0, 5),
)
def test_sparc_matches_a_loop_port_of_the_reference(
    data, rate, cutoff_fraction, threshold, pad_level
):
    # Cut-offs up to just below the sample rate: beyond Nyquist the reference reads the mirrored
    # half of the spectrum, and so must we. Negative values make the first selected bin > 0.
    # Thresholds stay below 1: at exactly 1 a flat spectrum's bins tie with the maximum up to
    # round-off, and the real and complex FFTs may then pick different bins.
    speed = np.asarray(data) + 0.01  # keep at least one value away from zero
    cutoff = cutoff_fraction * rate
    expected = reference_sparc(speed, rate, pad_level, cutoff, threshold)
    got = sparc(speed, rate, pad_level=pad_level, cutoff=cutoff, amplitude_threshold=threshold)
    assert got == pytest.approx(expected, rel=EXACT, abs=EXACT, nan_ok=True)


@settings(max_examples=40, deadline=None)
@given(data=st.lists(st.floats(-1.0, 2.0), min_size=3, max_size=300), rate=st.floats(1.0, 2000.0))
def test_ldlj_matches_a_loop_port_of_the_reference(data, rate):
    speed = np.asarray(data)
    # Zero speed (NaN) and zero second differences (+inf) are covered by test_degenerate_rows;
    # the loop port itself under/overflows for extreme scales (see test_extreme_scales).
    assume(np.max(np.abs(speed)) > 1e-3 and np.any(np.diff(speed, 2) != 0))
    assert ldlj(speed, rate) == pytest.approx(reference_ldlj(speed, rate), rel=EXACT)


def test_sparc_and_ldlj_of_other_smooth_profiles_match_the_reference():
    rate = 1000.0
    t = np.arange(0, 0.8, 1 / rate)
    profiles = [
        np.sin(np.pi * t / 0.8) ** 2,  # raised cosine
        np.exp(-((t - 0.4) ** 2) / 0.005) + 0.6 * np.exp(-((t - 0.55) ** 2) / 0.002),  # 2 peaks
    ]
    for speed in profiles:
        assert sparc(speed, rate) == pytest.approx(reference_sparc(speed, rate), abs=EXACT)
        assert ldlj(speed, rate) == pytest.approx(reference_ldlj(speed, rate), rel=EXACT)
    # Two sub-movements are less smooth than one.
    assert sparc(profiles[1], rate) < sparc(profiles[0], rate)
    assert ldlj(profiles[1], rate) < ldlj(profiles[0], rate)


def test_batched_nan_padded_rows_equal_row_by_row():
    rng = np.random.default_rng(3)
    lengths = [200, 50, 37, 1, 129, 64, 65, 3, 200]
    rows = [np.exp(-5 * np.linspace(-1, 1, n) ** 2) + 0.05 * rng.random(n) for n in lengths]
    batch = np.full((len(rows), max(lengths)), np.nan)
    for i, row in enumerate(rows):
        batch[i, : len(row)] = row
    rates = rng.uniform(50, 500, len(rows))
    s_batch, l_batch = sparc(batch, rates), ldlj(batch, rates)
    assert s_batch.shape == l_batch.shape == (len(rows),)
    for i, row in enumerate(rows):
        assert s_batch[i] == pytest.approx(sparc(row, rates[i]), rel=EXACT, abs=EXACT)
        if len(row) >= 3:
            assert l_batch[i] == pytest.approx(ldlj(row, rates[i]), rel=EXACT)
        else:
            assert np.isnan(l_batch[i])
    # A scalar rate applies to every row; a 1-D row with trailing NaN uses its prefix.
    np.testing.assert_allclose(
        sparc(batch, 100.0)[:2], [sparc(rows[0], 100.0), sparc(rows[1], 100.0)]
    )
    padded = np.concatenate([rows[2], [np.nan] * 5])
    assert sparc(padded, 80.0) == sparc(rows[2], 80.0)
    assert ldlj(padded, 80.0) == ldlj(rows[2], 80.0)


def test_sparc_and_ldlj_are_dimensionless():
    # Scaling the speed leaves both unchanged; LDLJ is also unchanged by re-timing the samples
    # (D^3 scales as fs^-3, the jerk integral as fs^3). Only round-off differs.
    assert sparc(3.7 * DOCTEST_SPEED, 100.0) == pytest.approx(
        sparc(DOCTEST_SPEED, 100.0), rel=EXACT
    )
    assert ldlj(3.7 * DOCTEST_SPEED, 100.0) == pytest.approx(ldlj(DOCTEST_SPEED, 100.0), rel=EXACT)
    assert ldlj(DOCTEST_SPEED, 250.0) == pytest.approx(ldlj(DOCTEST_SPEED, 100.0), rel=EXACT)


@pytest.mark.parametrize("scale", [1e-300, 1e-310, 1e300])
def test_extreme_scales_give_the_unit_scale_values(scale):
    # Scale invariance survives the range of float64: the value for speeds of 1e-300 m/s (even
    # subnormal ones) or 1e300 m/s is that of the unit-scale profile, without under/overflow
    # (RuntimeWarnings are errors in this suite). Subnormals keep fewer digits: 1e-9.
    tolerance = 1e-9 if scale < 1e-307 else EXACT
    speed = scale * DOCTEST_SPEED
    assert sparc(speed, 100.0) == pytest.approx(sparc(DOCTEST_SPEED, 100.0), rel=tolerance)
    assert ldlj(speed, 100.0) == pytest.approx(ldlj(DOCTEST_SPEED, 100.0), rel=tolerance)


@pytest.mark.parametrize("samples", [51, 201, 1001])
def test_ldlj_of_min_jerk_converges_to_the_continuous_value(samples):
    # Continuous: D^3 / v_peak^2 * int v''^2 = 720 / 1.875^2 = 204.8. The reference's D = N dt
    # and the end cells left out by the second differences give +2/(N-1) + 4/(N-1)^2 + ...
    # (measured coefficient of the second term: 4.00 at N = 51..10001), so 5/(N-1)^2 bounds it.
    duration = 0.5
    t = np.linspace(0, duration, samples)
    speed = min_jerk(0.0, 0.1, duration, t)[1]
    value = ldlj(speed, (samples - 1) / duration)
    expected = -np.log(720 / 1.875**2) + 2 / (samples - 1)
    assert abs(value - expected) <= 5 / (samples - 1) ** 2


def test_degenerate_rows():
    assert np.isnan(sparc(np.zeros(20), 100.0))
    assert np.isnan(ldlj(np.zeros(20), 100.0))
    assert np.isnan(ldlj(np.ones(2), 100.0))  # fewer than 3 samples
    assert ldlj(np.arange(1.0, 11.0), 100.0) == np.inf  # exactly zero second difference: -ln(0)
    assert np.isnan(sparc(np.full(4, np.nan), 100.0))  # empty row
    # A single bin above the threshold: zero arc length (as the reference: -sum of nothing).
    assert sparc(np.ones(8), 100.0, cutoff=1.0, amplitude_threshold=1.0) == 0.0
    both = sparc(np.array([[1.0, 2.0, 1.0], [np.nan, np.nan, np.nan]]), 100.0)
    assert isinstance(both, np.ndarray) and np.isfinite(both[0]) and np.isnan(both[1])


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: sparc(np.ones((2, 2, 2)), 100.0), "speed"),
        (lambda: sparc([1.0, np.nan, 1.0], 100.0), "speed"),
        (lambda: ldlj([1.0, np.inf, 1.0], 100.0), "speed"),
        (lambda: sparc(["a", "b"], 100.0), "speed"),
        (lambda: sparc(np.ones(5), 0.0), "sample_rate"),
        (lambda: ldlj(np.ones(5), np.nan), "sample_rate"),
        (lambda: sparc(np.ones((3, 5)), np.ones(2)), "sample_rate"),
        (lambda: ldlj(np.ones(5), np.ones(5)), "sample_rate"),
        (lambda: sparc(np.ones(5), 100.0, pad_level=-1), "pad_level"),
        (lambda: sparc(np.ones(5), 100.0, pad_level=2.5), "pad_level"),
        (lambda: sparc(np.ones(5), 100.0, cutoff=0.0), "cutoff"),
        (lambda: sparc(np.ones(5), 100.0, amplitude_threshold=0.0), "amplitude_threshold"),
        (lambda: sparc(np.ones(5), 100.0, amplitude_threshold=1.5), "amplitude_threshold"),
    ],
)
def test_smoothness_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


# --------------------------------------------------------------------------------------------
# movement_metrics on analytic optima
# --------------------------------------------------------------------------------------------

CASES = [  # (start, target, duration, samples)
    ([0.0], [0.1], 0.5, 51),
    ([0.2], [-0.1], 0.8, 81),
    ([0.0, 0.0], [0.1, 0.05], 0.5, 51),
    ([-0.134, 0.434], [-0.034, 0.434], 0.4, 41),
    ([0.1, -0.2], [0.4, 0.3], 1.0, 101),
    ([0.0, 0.0, 0.0], [0.1, -0.2, 0.05], 0.6, 61),
]


@pytest.mark.parametrize(("start", "target", "duration", "samples"), CASES)
def test_min_jerk_scores_the_analytic_optimum(start, target, duration, samples):
    episode = reach(start, target, duration, samples)
    amplitude = float(np.linalg.norm(np.subtract(target, start)))
    cost = min_jerk_cost(amplitude, duration)
    m = metrics_of([episode], [start], [target], [duration], [cost], returns=np.array([-1.5]))
    assert set(m) == set(metric_keys(3))
    assert all(value.shape == (1,) and value.dtype == np.float64 for value in m.values())
    assert m["jerk_cost"][0] == cost
    assert abs(m["jerk_ratio"][0] - 1) <= EXACT
    # The odd sample count puts D/2 on a sample, where v = 1.875 A/D exactly (and flat).
    assert abs(m["peak_speed_ratio"][0] - 1.875) <= EXACT
    assert abs(m["peak_speed"][0] - 1.875 * amplitude / duration) <= EXACT * amplitude / duration
    assert m["max_path_deviation"][0] < EXACT
    assert m["endpoint_error"][0] < EXACT
    assert m["terminal_speed"][0] < EXACT
    assert m["success"][0] == 1.0
    assert m["amplitude"][0] == pytest.approx(amplitude, rel=EXACT)
    assert m["duration"][0] == duration
    assert m["return"][0] == -1.5
    # The smoothness entries are sparc/ldlj of |vel| at sample rate 1 / (t[1] - t[0]).
    speed = np.linalg.norm(episode[2], axis=1)
    rate = 1 / (episode[0][1] - episode[0][0])
    assert m["sparc"][0] == pytest.approx(sparc(speed, rate), rel=EXACT)
    assert m["ldlj"][0] == pytest.approx(ldlj(speed, rate), rel=EXACT)
    # Sampled LDLJ of minimum jerk: -ln(204.8) + 2/(N-1) to 5/(N-1)^2 (see the test above).
    assert abs(m["ldlj"][0] - (-np.log(204.8) + 2 / (samples - 1))) <= 5 / (samples - 1) ** 2


def test_jerk_ratio_of_a_quadrature_cost_is_one():
    # The environment integrates the cost itself; a quadrature of the analytic jerk must land
    # on 720 A^2 / D^5 (so the ratio's denominator is the true optimum, not just itself).
    start, target, duration = np.array([0.1, -0.2]), np.array([0.4, 0.3]), 0.7
    cost = quad(
        lambda s: float(np.sum(min_jerk(start, target, duration, np.array([s]))[3][0] ** 2)),
        0,
        duration,
        epsabs=0,
        epsrel=1e-13,
    )[0]
    m = metrics_of([reach(start, target, duration, 71)], [start], [target], [duration], [cost])
    assert m["jerk_ratio"][0] == pytest.approx(1.0, rel=QUADRATURE)


# C_n = (2n-1)! (2n-2)! / ((n-1)!)^2 and r_n = (2n-1)! / ((n-1)!^2 4^(n-1)), written out
# (docs/science.md#the-order-n-family; C_6 = 11! 10! / 5!^2 = 10059033600).
COST_CONSTANTS = {2: 12, 3: 720, 4: 100800, 5: 25401600, 6: 10059033600}
PEAK_RATIOS = {2: 1.5, 3: 1.875, 4: 35 / 16, 5: 315 / 128, 6: 693 / 256}


@pytest.mark.parametrize("order", [2, 3, 4, 5, 6])
def test_ratio_uses_the_cost_constant_of_the_order(order):
    n = order
    assert COST_CONSTANTS[n] == factorial(2 * n - 1) * factorial(2 * n - 2) // factorial(n - 1) ** 2
    assert PEAK_RATIOS[n] == float(
        Fraction(factorial(2 * n - 1), factorial(n - 1) ** 2 * 4 ** (n - 1))
    )
    start, target = np.array([0.0, 0.1]), np.array([0.12, 0.26])
    durations = [0.5, 0.9]
    amplitude = 0.2  # |(0.12, 0.16)|
    episodes = [reach(start, target, d, 91, order=n) for d in durations]
    # Twice the optimum, from the literal constants: the ratio must read 2.
    costs = [2 * COST_CONSTANTS[n] * amplitude**2 / d ** (2 * n - 1) for d in durations]
    m = metrics_of(episodes, [start] * 2, [target] * 2, durations, costs, order=n)
    name = ("acceleration", "jerk", "snap", "crackle", "pop")[n - 2]
    assert set(m) == set(metric_keys(n)) and f"{name}_ratio" in m and f"{name}_cost" in m
    np.testing.assert_allclose(m[f"{name}_ratio"], 2.0, rtol=EXACT)
    np.testing.assert_allclose(m[f"{name}_cost"], costs, rtol=0)
    np.testing.assert_allclose(m["peak_speed_ratio"], PEAK_RATIOS[n], rtol=EXACT)
    assert np.all(m["max_path_deviation"] < EXACT) and np.all(m["endpoint_error"] < EXACT)
    np.testing.assert_array_equal(m["success"], 1.0)


# --------------------------------------------------------------------------------------------
# Tremor: worse on every smoothness metric
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "target"),
    [([0.0], [0.1]), ([0.0, 0.0], [0.1, 0.05]), ([0.0, 0.1, 0.0], [0.1, 0.0, 0.1])],
)
@pytest.mark.parametrize("frequency", [8.0, 10.0])
def test_tremor_scores_worse_on_every_smoothness_metric(start, target, frequency):
    # A 1 mm tremor (about 1% of A) at 8 or 10 Hz, inside SPARC's 10 Hz band; 100 Hz sampling
    # (the control step) and 0.5 s: sin vanishes at both ends, so the endpoint stays exact.
    duration, samples, amplitude = 0.5, 51, 1e-3
    a = float(np.linalg.norm(np.subtract(target, start)))
    smooth = reach(start, target, duration, samples)
    shaky = reach(start, target, duration, samples, tremor=(frequency, amplitude))
    costs = [
        min_jerk_cost(a, duration),
        tremor_jerk_cost(start, target, duration, frequency, amplitude),
    ]
    m = metrics_of([smooth, shaky], [start] * 2, [target] * 2, [duration] * 2, costs)
    assert m["jerk_ratio"][0] == pytest.approx(1.0, rel=EXACT)
    assert m["jerk_ratio"][1] > 2.0  # the tremor's jerk a w^3 ~ 20-60 m/s^3 dominates
    deviation = np.abs(m["peak_speed_ratio"] - 1.875)
    assert deviation[0] < EXACT and deviation[1] > 0.05
    assert m["sparc"][1] < m["sparc"][0] - 0.1
    assert m["ldlj"][1] < m["ldlj"][0] - 1.0
    assert m["endpoint_error"][1] < 1e-12
    if len(start) > 1:
        # The across-line component a sin(w t) reaches ~a within the window.
        assert m["max_path_deviation"][0] < EXACT
        assert 0.9 * amplitude < m["max_path_deviation"][1] <= amplitude * (1 + EXACT)
    else:
        np.testing.assert_array_equal(m["max_path_deviation"], 0.0)


def test_sparc_sees_a_tremor_only_inside_its_band():
    # 12 Hz lies above the default 10 Hz cut-off: SPARC (by design) barely moves; widening the
    # band to 20 Hz exposes it. LDLJ has no band and always sees it.
    smooth = np.linalg.norm(reach([0, 0], [0.1, 0.05], 0.5, 51)[2], axis=1)
    shaky = np.linalg.norm(reach([0, 0], [0.1, 0.05], 0.5, 51, tremor=(12.0, 1e-3))[2], axis=1)
    assert abs(sparc(shaky, 100.0) - sparc(smooth, 100.0)) < 0.02
    assert sparc(shaky, 100.0, cutoff=20.0) < sparc(smooth, 100.0, cutoff=20.0) - 0.1
    assert ldlj(shaky, 100.0) < ldlj(smooth, 100.0) - 1.0


# --------------------------------------------------------------------------------------------
# Windows, padding, batching, settling
# --------------------------------------------------------------------------------------------


def test_hold_after_the_window_is_excluded_except_for_movement_time():
    start, target, duration = [0.0, 0.0], [0.1, 0.05], 0.5
    cost = [min_jerk_cost(np.hypot(0.1, 0.05), duration)]
    plain = metrics_of([reach(start, target, duration, 51)], [start], [target], [duration], cost)
    held = metrics_of(
        [reach(start, target, duration, 51, hold=30)], [start], [target], [duration], cost
    )
    for key in plain:
        if key != "movement_time":
            np.testing.assert_array_equal(held[key], plain[key], err_msg=key)


def test_endpoint_is_the_last_sample_at_or_before_d():
    # D = 0.505 s on a 10 ms grid: the window ends at t = 0.50 s, 5 ms short of the end, where
    # minimum jerk is still 1e-6 m short of the target.
    duration = 0.505
    t = np.arange(0, 0.8, 0.01)
    pos, vel = min_jerk(np.zeros(1), np.full(1, 0.1), duration, t)[:2]
    expected_pos, expected_vel = min_jerk(np.zeros(1), np.full(1, 0.1), duration, np.array([0.5]))[
        :2
    ]
    m = movement_metrics(
        t[None],
        pos[None],
        vel[None],
        np.zeros((1, 1)),
        np.full((1, 1), 0.1),
        np.array([duration]),
        np.array([min_jerk_cost(0.1, duration)]),
        position_tolerance=1e-7,
        speed_tolerance=1.0,
    )
    assert m["endpoint_error"][0] == pytest.approx(0.1 - expected_pos[0, 0], rel=EXACT)
    assert m["terminal_speed"][0] == pytest.approx(expected_vel[0, 0], rel=EXACT)
    assert m["endpoint_error"][0] > 1e-7 and m["success"][0] == 0.0
    # ... yet it settles (from t = 0.51 s on it rests exactly at the target).
    assert m["movement_time"][0] == pytest.approx(0.51, abs=1e-12)


def test_early_termination_ends_the_window_at_the_last_recorded_sample():
    # The episode stops at t = 0.3 s (NaN afterwards): 0.3 s is the end of its window.
    start, target, duration = [0.0, 0.0], [0.1, 0.05], 0.5
    t, pos, vel = reach(start, target, duration, 51)
    cut = (t[:31], pos[:31], vel[:31])
    a = np.hypot(0.1, 0.05)
    m = metrics_of(
        [cut, reach(start, target, duration, 51)],
        [start] * 2,
        [target] * 2,
        [duration] * 2,
        [1.0, 1.0],
    )
    p, v = min_jerk(np.array(start), np.array(target), duration, np.array([0.3]))[:2]
    assert m["endpoint_error"][0] == pytest.approx(np.linalg.norm(p[0] - target), rel=EXACT)
    assert m["terminal_speed"][0] == pytest.approx(np.linalg.norm(v[0]), rel=EXACT)
    assert m["success"][0] == 0.0 and np.isnan(m["movement_time"][0])
    assert m["peak_speed"][0] == pytest.approx(1.875 * a / duration, rel=EXACT)  # D/2 < 0.3


def test_nan_padded_episode_equals_unpadded():
    start, target, duration = [0.0, 0.0], [0.1, 0.05], 0.4
    short = reach(start, target, duration, 41, hold=5, tremor=(8.0, 5e-4))
    long = reach([0.1, 0.0], [0.0, 0.1], 0.9, 91, hold=20)
    alone = metrics_of([short], [start], [target], [duration], [3.0], returns=np.array([2.0]))
    padded = metrics_of(
        [short, long],
        [start, [0.1, 0.0]],
        [target, [0.0, 0.1]],
        [duration, 0.9],
        [3.0, 4.0],
        returns=np.array([2.0, 1.0]),
    )
    assert_same_metrics(alone, {key: value[:1] for key, value in padded.items()})
    # NaN padding in pos/vel only (t is a shared grid) shortens the episode the same way.
    t, pos, vel = stack([short, long])
    t[0] = np.arange(t.shape[1]) * 0.01
    again = movement_metrics(
        t,
        pos,
        vel,
        np.array([start, [0.1, 0.0]]),
        np.array([target, [0.0, 0.1]]),
        np.array([duration, 0.9]),
        np.array([3.0, 4.0]),
        position_tolerance=1e-3,
        speed_tolerance=1e-2,
        returns=np.array([2.0, 1.0]),
    )
    assert_same_metrics(padded, again)


def test_batched_metrics_equal_row_by_row():
    rng = np.random.default_rng(7)
    episodes, starts, targets, durations, costs = [], [], [], [], []
    for i in range(12):
        start = rng.uniform(-0.2, 0.2, 2)
        target = start + rng.uniform(-0.2, 0.2, 2)
        duration = float(rng.choice([0.4, 0.5, 0.8]))
        samples = int(round(duration / 0.01)) + 1
        tremor = (float(rng.uniform(8, 12)), float(rng.uniform(0, 1e-3))) if i % 2 else None
        episodes.append(
            reach(start, target, duration, samples, hold=int(rng.integers(0, 20)), tremor=tremor)
        )
        starts.append(start), targets.append(target), durations.append(duration)
        costs.append(
            float(rng.uniform(1, 3)) * min_jerk_cost(np.linalg.norm(target - start), duration)
        )
    tolerance = rng.uniform(5e-4, 5e-3, 12)
    returns = rng.normal(size=12)
    batch = metrics_of(
        episodes,
        starts,
        targets,
        durations,
        costs,
        position_tolerance=tolerance,
        speed_tolerance=0.02,
        returns=returns,
    )
    assert batch["success"].sum() >= 1 and batch["success"].sum() <= 11  # a mix
    for i in range(12):
        alone = metrics_of(
            [episodes[i]],
            [starts[i]],
            [targets[i]],
            [durations[i]],
            [costs[i]],
            position_tolerance=tolerance[i : i + 1],
            speed_tolerance=0.02,
            returns=returns[i : i + 1],
        )
        assert_same_metrics(alone, {key: value[i : i + 1] for key, value in batch.items()})


def test_movement_time_of_min_jerk_is_the_first_sample_within_tolerance():
    # Distance to target A (1 - P(t/D)) decreases monotonically: it settles at the first
    # grid time at or after t* where A (1 - P(t*/D)) = tolerance (brentq to 1e-14 s).
    amplitude, duration, tolerance = 0.1, 0.5, 2e-3
    t, pos, vel = reach([0.0], [amplitude], duration, 51, hold=10)
    m = metrics_of(
        [(t, pos, vel)], [[0.0]], [[amplitude]], [duration], [1.0], position_tolerance=tolerance
    )

    def gap(time):
        return amplitude - min_jerk(0.0, amplitude, duration, np.array([time]))[0][0] - tolerance

    crossing = brentq(gap, 0.0, duration, xtol=1e-14)
    assert m["movement_time"][0] == t[np.searchsorted(t, crossing)]
    assert 0.4 < m["movement_time"][0] < duration


def test_movement_time_overshoot_never_settles_and_already_there():
    t = np.arange(0, 1.0, 0.1)
    pos = np.zeros((3, 10, 1))
    pos[0, :, 0] = [0, 0.05, 0.1, 0.1, 0.1, 0.1, 0.12, 0.1, 0.1, 0.1]  # leaves at 0.6 s
    pos[1, :, 0] = np.linspace(0, 0.09, 10)  # never reaches 0.1 within 1 mm
    pos[2, :, 0] = 0.1  # starts at the target (zero amplitude)
    start = np.array([[0.0], [0.0], [0.1]])
    target = np.full((3, 1), 0.1)
    m = movement_metrics(
        np.tile(t, (3, 1)),
        pos,
        np.zeros_like(pos),
        start,
        target,
        np.full(3, 0.5),
        np.zeros(3),
        position_tolerance=1e-3,
        speed_tolerance=1e-3,
    )
    assert m["movement_time"][0] == pytest.approx(0.7, abs=1e-12)
    assert np.isnan(m["movement_time"][1])
    assert m["movement_time"][2] == 0.0
    # Zero amplitude: the ratios are undefined.
    assert np.isnan(m["jerk_ratio"][2]) and np.isnan(m["peak_speed_ratio"][2])
    assert m["success"].tolist() == [1.0, 0.0, 1.0]  # at t = D = 0.5 s: at 0.1, 0.05, 0.1 m


def test_success_needs_both_tolerances():
    t, pos, vel = reach([0.0], [0.1], 0.5, 51)
    pos_end, vel_end = pos.copy(), vel.copy()
    pos_end[-1] += 2e-3  # ends 2 mm beyond the target
    vel_end[-1] += 0.05  # still moving at the end
    m = metrics_of(
        [(t, pos, vel), (t, pos_end, vel), (t, pos, vel_end)],
        [[0.0]] * 3,
        [[0.1]] * 3,
        [0.5] * 3,
        [1.0] * 3,
        position_tolerance=1e-3,
        speed_tolerance=0.01,
    )
    assert m["success"].tolist() == [1.0, 0.0, 0.0]
    assert m["endpoint_error"][1] == pytest.approx(2e-3, rel=1e-9)
    assert m["terminal_speed"][2] == pytest.approx(0.05, rel=1e-9)


def test_path_deviation_is_the_perpendicular_distance():
    # A square 2 cm bump across a 10 cm line along x, and one along the line (no deviation).
    t = np.linspace(0, 0.5, 6)
    line = np.zeros((6, 2))
    line[:, 0] = np.linspace(0, 0.1, 6)
    bumped = line.copy()
    bumped[3, 1] = 0.02
    overshoot = line.copy()
    overshoot[4, 0] = 0.15  # past the target, on the line
    pos = np.stack([bumped, overshoot])
    m = movement_metrics(
        np.tile(t, (2, 1)),
        pos,
        np.zeros_like(pos),
        np.zeros((2, 2)),
        np.tile([0.1, 0.0], (2, 1)),
        np.full(2, 0.5),
        np.zeros(2),
        position_tolerance=1e-3,
        speed_tolerance=1e-3,
    )
    assert m["max_path_deviation"][0] == pytest.approx(0.02, rel=EXACT)
    assert m["max_path_deviation"][1] == 0.0


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


def _good_inputs():
    t, pos, vel = reach([0.0, 0.0], [0.1, 0.05], 0.5, 51)
    return dict(
        t=t[None],
        pos=pos[None],
        vel=vel[None],
        start=np.zeros((1, 2)),
        target=np.array([[0.1, 0.05]]),
        duration=np.array([0.5]),
        cost=np.array([1.0]),
        position_tolerance=1e-3,
        speed_tolerance=1e-2,
    )


def _with(**changes):
    inputs = _good_inputs()
    for key, value in changes.items():
        inputs[key] = value(inputs) if callable(value) else value
    return inputs


def _nan_at(key, index):
    def change(inputs):
        array = np.array(inputs[key], dtype=float)
        array[index] = np.nan
        return array

    return change


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        (dict(t=lambda d: d["t"][0]), "t"),
        (dict(t=lambda d: d["t"][:, ::-1]), "t"),  # does not start at 0
        (dict(t=lambda d: np.where(np.arange(51) == 30, 0.1, d["t"])), "t"),  # not increasing
        (dict(t=_nan_at("t", (0, 0))), "t"),
        (dict(pos=lambda d: d["pos"][:, :, 0]), "pos"),
        (dict(pos=lambda d: np.zeros((1, 51, 4)), vel=lambda d: np.zeros((1, 51, 4))), "pos"),
        (dict(pos=lambda d: d["pos"][:, :50]), "pos"),
        (dict(pos=_nan_at("pos", (0, 0, 1))), "pos"),
        (dict(vel=lambda d: d["vel"][..., :1]), "vel"),
        (dict(vel=_nan_at("vel", (0, 0, 0))), "vel"),
        (dict(start=np.zeros((1, 3))), "start"),
        (dict(start=np.zeros(2)), "start"),
        (dict(start=np.array([[np.nan, 0.0]])), "start"),
        (dict(target=np.array([[0.1, np.nan]])), "target"),
        (dict(target=np.zeros((2, 2))), "target"),
        (dict(duration=np.array([np.nan])), "duration"),
        (dict(duration=np.array([0.0])), "duration"),
        (dict(duration=np.array([-0.5])), "duration"),
        (dict(duration=np.array([0.5, 0.5])), "duration"),
        (dict(duration=0.5), "duration"),
        (dict(cost=np.array([np.nan])), "cost"),
        (dict(cost=np.array([-1.0])), "cost"),
        (dict(cost=np.ones(2)), "cost"),
        (dict(cost=1.0), "cost"),
        (dict(position_tolerance=-1e-3), "position_tolerance"),
        (dict(position_tolerance=np.ones(3)), "position_tolerance"),
        (dict(speed_tolerance=np.nan), "speed_tolerance"),
        (dict(returns=np.ones(2)), "returns"),
        (dict(order=1), "order"),
        (dict(order=7), "order"),
        (dict(order=3.0), "order"),
    ],
)
def test_movement_metrics_bad_input_names_the_parameter(changes, name):
    with pytest.raises(ValueError, match=name):
        movement_metrics(**_with(**changes))


def test_good_inputs_are_accepted():
    m = movement_metrics(**_good_inputs())
    assert m["success"][0] == 1.0 and np.isnan(m["return"][0])


# --------------------------------------------------------------------------------------------
# Keys and frozen values
# --------------------------------------------------------------------------------------------

#: The keys of movement_metrics for order 3, in the order the environments list them
#: (envs.point_reach/arm_reach.episode_metric_keys append their own after these).
JERK_KEYS = (
    "jerk_cost",
    "jerk_ratio",
    "endpoint_error",
    "terminal_speed",
    "success",
    "movement_time",
    "peak_speed",
    "peak_speed_ratio",
    "max_path_deviation",
    "ldlj",
    "sparc",
    "amplitude",
    "duration",
    "return",
)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_metric_keys_are_the_keys_movement_metrics_returns_in_order(n):
    name = ("acceleration", "jerk", "snap", "crackle", "pop")[n - 2]
    expected = tuple(key.replace("jerk", name) for key in JERK_KEYS)
    assert metric_keys(n) == expected
    m = movement_metrics(**_with(order=n))
    assert tuple(m) == expected
    assert all(value.dtype == np.float64 and value.shape == (1,) for value in m.values())


def test_metric_keys_checks_the_order():
    assert metric_keys() == JERK_KEYS
    for bad in (1, 7, 3.0):
        with pytest.raises(ValueError, match="order"):
            metric_keys(bad)


# Three 2-D episodes on a 10 ms grid: a noisy minimum-jerk reach held after D = 0.05 s that
# settles at 0.05 s; one cut after 5 samples (NaN padded; t one sample longer than pos and vel);
# one of zero amplitude. Positions and velocities are rounded decimals; the expected values
# are those of movement_metrics at the commit that split it into metric groups (and before),
# written with repr, so they round-trip exactly.
NAN = np.nan
FROZEN_T = np.array(
    [
        [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07],
        [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, NAN, NAN],
        [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07],
    ]
)
FROZEN_POS = np.array(
    [
        [
            [0.0, 0.0],
            [0.0031, 0.0011],
            [0.0158, 0.0062],
            [0.0342, 0.0136],
            [0.0473, 0.0185],
            [0.0503, 0.02],
            [0.0501, 0.02],
            [0.0499, 0.0201],
        ],
        [
            [0.02, -0.01],
            [0.0184, -0.0083],
            [0.0096, 0.0007],
            [-0.005, 0.0148],
            [-0.0194, 0.0296],
            [NAN, NAN],
            [NAN, NAN],
            [NAN, NAN],
        ],
        [
            [0.03, 0.03],
            [0.0301, 0.03],
            [0.0301, 0.0299],
            [0.0302, 0.0301],
            [0.03, 0.0301],
            [0.0303, 0.0304],
            [0.0297, 0.0302],
            [0.0301, 0.03],
        ],
    ]
)
FROZEN_VEL = np.array(
    [
        [
            [0.0, 0.0],
            [0.765, 0.321],
            [1.711, 0.661],
            [1.736, 0.678],
            [0.73, 0.291],
            [-0.009, -0.024],
            [-0.03, 0.001],
            [0.018, -0.005],
        ],
        [
            [0.0, 0.0],
            [-0.455, 0.499],
            [-1.222, 1.243],
            [-1.543, 1.536],
            [-1.222, 1.247],
            [NAN, NAN],
            [NAN, NAN],
            [NAN, NAN],
        ],
        [
            [0.0, 0.0],
            [-0.025, 0.011],
            [0.026, -0.032],
            [-0.006, -0.026],
            [0.005, 0.03],
            [0.04, -0.036],
            [-0.011, 0.014],
            [0.032, 0.008],
        ],
    ]
)
FROZEN_EXPECTED = {
    "jerk_cost": [9.5, 20.25, 0.5],
    "jerk_ratio": [1.4218151340996165e-06, 4.3739999999999974e-06, NAN],
    "endpoint_error": [0.0002999999999999947, 0.014849915824677255, 9.99999999999994e-05],
    "terminal_speed": [0.025632011235952594, 1.7459361385801029, 0.0304138126514911],
    "success": [1.0, 0.0, 1.0],
    "movement_time": [0.05, NAN, 0.0],
    "peak_speed": [1.863700619734833, 2.1771874058059404, 0.0412310562561766],
    "peak_speed_ratio": [1.7304025842122044, 1.8474047742711932, NAN],
    "max_path_deviation": [0.00038996021017180846, 0.00021213203435596297, 0.0002236067977499807],
    "ldlj": [-4.966770659379609, -3.538018356222179, -4.578205815260578],
    "sparc": [-1.013485546126914, -1.0150035027017457, -1.0232980428367786],
    "amplitude": [0.05385164807134505, 0.07071067811865477, 0.0],
    "duration": [0.05, 0.06, 0.04],
    "return": [-1.5, -2.25, 0.0],
}


def test_movement_metrics_of_a_frozen_input_are_bit_identical():
    m = movement_metrics(
        FROZEN_T,
        FROZEN_POS,
        FROZEN_VEL,
        np.array([[0.0, 0.0], [0.02, -0.01], [0.03, 0.03]]),
        np.array([[0.05, 0.02], [-0.03, 0.04], [0.03, 0.03]]),
        np.array([0.05, 0.06, 0.04]),
        np.array([9.5, 20.25, 0.5]),
        position_tolerance=np.array([2e-3, 2e-3, 1e-3]),
        speed_tolerance=0.1,
        returns=np.array([-1.5, -2.25, 0.0]),
    )
    assert tuple(m) == tuple(FROZEN_EXPECTED)
    for key, expected in FROZEN_EXPECTED.items():
        assert np.array_equal(m[key], np.array(expected), equal_nan=True), key

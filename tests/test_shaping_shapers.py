"""Input shapers of the shaping chapter: closed forms, zero residual vibration, the Table III/V
erratum checks, convolution properties, shaped derivatives, bad input."""

import math

import numpy as np
import pytest

from course_pkg.shaping import reproduce
from course_pkg.shaping.shapers import (convolve_shapers, derivative_constraints, discretize, ei_shaper, fmis_zv_shaper, multimode_shaper,
                                        poles_to_modal, residual_vibration, robust_shaper, shape, shaped_derivatives,
                                        shaper_delay, zv_shaper, zvd_shaper)
from course_pkg.shaping.trajectory import RestToRest, time_grid


def damped_period(f, z):
    return 1.0 / (f * math.sqrt(1 - z * z))


@pytest.mark.parametrize("f,z", [(1.0, 0.01), (1.806, 0.385), (12.0, 0.2), (40.0, 0.7)])
def test_zv_and_zvd_closed_forms(f, z):
    K = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    a, t = zv_shaper(f, z)
    np.testing.assert_allclose(a, [1 / (1 + K), K / (1 + K)], rtol=1e-12)
    np.testing.assert_allclose(t, [0, damped_period(f, z) / 2], rtol=1e-12)
    assert residual_vibration((a, t), f, z) < 1e-12
    a2, t2 = zvd_shaper(f, z)
    np.testing.assert_allclose(a2, np.array([1, 2 * K, K * K]) / (1 + K) ** 2, rtol=1e-12)
    # ZVD is ZV convolved with itself, and its sensitivity is flat (second order) at the design frequency
    ca, ct = convolve_shapers((a, t), (a, t))
    np.testing.assert_allclose(ca, a2, rtol=1e-12)
    np.testing.assert_allclose(ct, t2, rtol=1e-12)
    # the derivative constraints (28): zero for ZVD (robustness type 1), not for ZV
    assert np.max(np.abs(derivative_constraints((a2, t2), f, z))) < 1e-12 * t2[-1]
    assert np.max(np.abs(derivative_constraints((a, t), f, z))) > 1e-3 * t[-1]
    eps = 1e-3
    assert residual_vibration((a2, t2), f * (1 + eps), z) < 10 * eps ** 2
    assert residual_vibration((a, t), f * (1 + eps), z) > 0.1 * eps


def test_ei_undamped_limit_is_the_closed_form():
    v = 0.05
    a, t = ei_shaper(2.0, 1e-7, v)
    np.testing.assert_allclose(a, [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4], atol=1e-5)
    np.testing.assert_allclose(t, [0, 0.25, 0.5], atol=1e-6)


@pytest.mark.parametrize("z", [0.05, 0.1, 0.2, 0.385])
def test_ei_damped_conditions(z):
    v = 0.05
    a, t = ei_shaper(3.0, z, v)
    assert abs(a.sum() - 1) < 1e-12 and np.all(a > 0) and np.all(np.diff(t) > 0)
    assert abs(residual_vibration((a, t), 3.0, z) - v) < 1e-9
    f = np.linspace(1.5, 5.0, 7001)
    curve = residual_vibration((a, t), f, z)
    near = (f > 2.7) & (f < 3.3)
    assert abs(f[near][np.argmax(curve[near])] - 3.0) < 2e-3    # the hump sits at the design frequency
    assert curve[f < 3.0].min() < 2e-3 and curve[f > 3.0].min() < 2e-3   # a zero either side


def test_ei_matches_singhose_fit_at_light_damping():
    # Singhose's curve fit of the damped EI shaper (valid 0 <= zeta <= 0.3), first amplitude
    v, z = 0.05, 0.1
    a1 = 0.24968 + 0.24961 * v + 0.80008 * z + 1.23328 * v * z + 0.49599 * z * z + 3.17316 * v * z * z
    assert abs(ei_shaper(1.0, z, v)[0][0] - a1) < 2e-3


def test_fmis_zv_spans_one_damped_period_and_cancels():
    f, z, dt = 1.806, 0.385, 1e-3
    a, t = fmis_zv_shaper(f, z, dt)
    td = damped_period(f, z)
    n = a.size
    assert n == math.ceil(td / dt) - 1
    np.testing.assert_allclose(np.diff(t), td / n, rtol=1e-12)
    assert abs(t[-1] - (n - 1) * td / n) < 1e-12
    assert abs(a.sum() - 1) < 1e-12
    assert residual_vibration((a, t), f, z) < 1e-12


def test_fmis_zv_with_two_impulses_is_zv():
    f, z = 2.0, 0.1
    td = damped_period(f, z)
    a, t = fmis_zv_shaper(f, z, td / 2.5)         # N = 2
    za, zt = zv_shaper(f, z)
    np.testing.assert_allclose(a, za, rtol=1e-12)
    np.testing.assert_allclose(t, zt, rtol=1e-12)


def test_table3_delays_erratum():
    """FMIS-ZV spans ~one damped period and R_T means R_T + 1 copies: only this reading gives
    Table III's 2.4 / 1.19 / 0.6 s."""
    alt = reproduce.table3_alternatives()
    ours = alt["FMIS-ZV, R_T + 1 copies (ours)"]
    assert np.max(np.abs(np.array(ours) - reproduce.TABLE_III_DELAY)) <= 0.01
    for name, delays in alt.items():
        if name.endswith("(ours)"):
            continue
        assert np.max(np.abs(np.array(delays) - reproduce.TABLE_III_DELAY)) > 0.25, name


def test_table5_delays_within_five_percent():
    for ours, paper in zip(reproduce.table5_delays(), reproduce.TABLE_V_DELAY_MMR):
        assert abs(ours - paper) <= 0.05 * paper


def test_paper_reduction_claims():
    claims = reproduce.paper_reduction_claims()
    assert abs(min(claims["table4_vs_3_per_joint"]) - 33.3) < 0.1     # "at least 33.3 %" is joint 3
    assert abs(claims["table4_vs_3_max_delays"] - 33.3) > 30          # ... not 0.7 s vs 2.4 s (70.8 %)
    lo, hi = reproduce.table5_claim_interval()
    assert lo <= 75.8 <= hi


def test_convolution_properties():
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = (rng.uniform(0.1, 1, 3), np.sort(rng.uniform(0, 1, 3)))
        b = (rng.uniform(0.1, 1, 4), np.sort(rng.uniform(0, 1, 4)))
        a = (a[0] / a[0].sum(), a[1] - a[1][0])
        b = (b[0] / b[0].sum(), b[1] - b[1][0])
        c = convolve_shapers(a, b)
        assert abs(c[0].sum() - 1) < 1e-12
        assert np.all(np.diff(c[1]) > 0)
        assert abs(shaper_delay(c) - shaper_delay(a) - shaper_delay(b)) < 1e-12
        f, z = rng.uniform(0.5, 5, 6), 0.07
        # residual vibration of a convolution is the product of the residual vibrations
        np.testing.assert_allclose(residual_vibration(c, f, z),
                                   residual_vibration(a, f, z) * residual_vibration(b, f, z), rtol=1e-9)


def test_robust_shaper_copies_and_delay():
    base = fmis_zv_shaper(3.0, 0.05, 1e-3)
    assert robust_shaper(base, 0)[0].size == base[0].size
    for r in (1, 3):
        s = robust_shaper(base, r)
        assert abs(shaper_delay(s) - (r + 1) * shaper_delay(base)) < 1e-12
        assert abs(s[0].sum() - 1) < 1e-12
        assert s[0].size == (r + 1) * (base[0].size - 1) + 1    # coincident times merged


def test_multimode_shaper_cancels_every_mode():
    modes = [(11.3528, 0.0586), (13.0124, 0.0436)]
    a, t = multimode_shaper(modes, [2, 1], 1e-3)
    assert abs(a.sum() - 1) < 1e-12 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(t / 1e-3, np.round(t / 1e-3), atol=1e-9)  # on the sample grid
    for f, z in modes:
        assert residual_vibration((a, t), f, z) < 1e-3
        assert residual_vibration((a, t), 1.05 * f, z) < 0.02        # robust to a 5 % frequency error


def test_shape_properties():
    dt = 1e-3
    const = np.full(50, 2.5)
    shaper = zv_shaper(10.0, 0.1)
    np.testing.assert_allclose(shape(const, shaper, dt), 2.5)
    step = np.concatenate([np.zeros(10), np.ones(100)])
    y = shape(step, ((np.array([0.3, 0.7])), np.array([0.0, 0.02])), dt)
    assert y.shape == (130,)
    assert abs(y[15] - 0.3) < 1e-12 and abs(y[40] - 1.0) < 1e-12
    # an impulse between two samples is split between them (linear interpolation)
    seq = discretize((np.array([1.0]), np.array([2.25e-3])), dt)
    np.testing.assert_allclose(seq, [0, 0, 0.75, 0.25])
    two = shape(np.column_stack([step, 2 * step]), shaper, dt)
    np.testing.assert_allclose(two[:, 1], 2 * two[:, 0])


def test_shaped_derivatives_match_finite_differences():
    dt = 1e-3
    t = time_grid(2.0, dt)
    traj = RestToRest(np.array([0.0]), np.array([1.0]), 0.8)
    Q = traj.derivatives(t)[:, :, 0]
    S = shaped_derivatives(Q, multimode_shaper([(3.0, 0.05), (7.0, 0.1)], 1, dt), dt)
    for k in range(4):
        fd = np.gradient(S[k], dt)
        scale = np.abs(S[k + 1]).max()
        assert np.abs(fd[5:-5] - S[k + 1][5:-5]).max() < 2e-3 * scale, k


def test_trajectory_end_conditions_and_alpha():
    traj = RestToRest(np.array([0.1, -0.2]), np.array([1.1, 0.3]), 0.5)
    Q = traj.derivatives(np.array([0.0, 0.5, 0.7]))
    np.testing.assert_allclose(Q[0, 0], [0.1, -0.2])
    np.testing.assert_allclose(Q[0, 1], [1.1, 0.3])
    np.testing.assert_allclose(Q[1:, :2], 0, atol=1e-9)
    t = np.linspace(0, 0.5, 11)
    a = 0.6
    Qa = traj.derivatives(t * a, alpha=a)
    Q1 = traj.derivatives(t)
    for k in range(5):
        np.testing.assert_allclose(Qa[k], Q1[k] / a ** k, rtol=1e-9, atol=1e-12)


def test_poles_to_modal():
    f, z = poles_to_modal([-0.1 * 2 * np.pi * 5 + 2j * np.pi * 5 * np.sqrt(1 - 0.01)])
    np.testing.assert_allclose([f[0], z[0]], [5.0, 0.1])


@pytest.mark.parametrize("call,name", [
    (lambda: zv_shaper(2.0, 0.0), "zeta"), (lambda: zv_shaper(2.0, 1.0), "zeta"),
    (lambda: zvd_shaper(2.0, -0.1), "zeta"), (lambda: ei_shaper(2.0, 1.5), "zeta"),
    (lambda: zv_shaper(0.0, 0.1), "freq_hz"), (lambda: fmis_zv_shaper(-1.0, 0.1, 1e-3), "freq_hz"),
    (lambda: fmis_zv_shaper(10.0, 0.1, 0.06), "dt"), (lambda: fmis_zv_shaper(10.0, 0.1, 0.0), "dt"),
    (lambda: shape(np.ones(10), (np.array([0.5, 0.5]), np.array([0, 5e-4])), 1e-3), "dt"),
    (lambda: robust_shaper(zv_shaper(1, 0.1), -1), "r_t"), (lambda: robust_shaper(zv_shaper(1, 0.1), 1.5), "r_t"),
    (lambda: multimode_shaper([(2.0, 0.1)], [1, 2], 1e-3), "r_t"),
    (lambda: residual_vibration(zv_shaper(1, 0.1), 1.0, 1.0), "zeta"),
    (lambda: residual_vibration(zv_shaper(1, 0.1), -1.0, 0.1), "freq_hz"),
    (lambda: shape(np.ones(10), ([1.0], [np.nan]), 1e-3), "times"),
    (lambda: poles_to_modal([0.0]), "poles"),
])
def test_bad_input_raises_value_error_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()

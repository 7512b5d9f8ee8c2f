"""The shaping chapter's simulator exercise (``shaping.shaped_command``: the student's shaped command
drives the elastic arm in DART), and independent checks of every shaping exercise's reference:
scipy.signal's simulation of a second-order mode, brute-force enumeration, known poles."""

import itertools
import math
import time

import numpy as np
import pytest
from scipy import signal

from course_pkg.checker import get_exercise, run_checks, simulate
from course_pkg.shaping import exercises, shaped_move
from course_pkg.shaping.control import elastic_inverse_dynamics
from course_pkg.shaping.model import ElasticArm
from course_pkg.shaping.shapers import fmis_zv_shaper, residual_vibration, zv_shaper, zvd_shaper
from course_pkg.shaping.simulation import Q_HOME, gains

EX = get_exercise("shaping.shaped_command")
BOUNDS = {b.metric: b.limit for b in EX.simulation.bounds}


def _zv_variant(half_periods=1.0, freq_scale=1.0, robust=False):
    """A ZV-per-mode shaped command written out (np.interp for the delays), with a slip."""
    def shaped(command, modes, dt):
        u = np.asarray(command, dtype=float)
        t = np.arange(u.size) * dt
        amps, times = np.array([1.0]), np.array([0.0])
        for f, z in modes:
            f = f * freq_scale
            K = math.exp(-z * math.pi / math.sqrt(1 - z * z))
            td = 1 / (f * math.sqrt(1 - z * z))
            for _ in range(2 if robust else 1):
                amps = np.outer(amps, [1 / (1 + K), K / (1 + K)]).ravel()
                times = np.add.outer(times, [0.0, half_periods * td / 2]).ravel()
        return sum(a * np.interp(t - ti, t, u) for a, ti in zip(amps, times))
    return shaped


def _metrics(func, seed=20261213):
    return [shaped_move.run_shaped_moves(func, *c.args) for c in EX.cases(seed)]


# --- the simulator exercise -----------------------------------------------------------------------

@pytest.mark.parametrize("seed", [20261213, 5])
def test_the_reference_meets_the_bounds_with_margin(seed):
    for m in _metrics(shaped_move.shaped_command, seed):
        assert m["vibration_ratio"] <= 0.7 * BOUNDS["vibration_ratio"], m["vibration_ratio"]
        assert m["move_time_s"] <= BOUNDS["move_time_s"] - 0.03, m["move_time_s"]
        assert m["unshaped_residual_rad"] > 2e-4           # the unshaped moves really ring
    assert run_checks(EX, shaped_move.shaped_command).status == "passed"


def test_a_written_out_solution_passes_and_the_check_is_quick():
    start = time.perf_counter()
    result = run_checks(EX, _zv_variant(), watch=True)
    assert result.status == "passed", result.message
    assert time.perf_counter() - start < 20.0              # aim 8 s (about 3 s here); the cap 20 s


@pytest.mark.parametrize("wrong, why", [
    (lambda c, m, d: np.asarray(c, float), "the unshaped command"),
    (_zv_variant(half_periods=2.0), "the second impulse a whole damped period late"),
    (_zv_variant(freq_scale=2 * math.pi), "omega_n in rad/s read as Hz"),
    (_zv_variant(robust=True), "ZVD: no vibration, but twice the delay"),
    (lambda c, m, d: np.full_like(np.asarray(c, float), np.asarray(c)[0]), "the arm left where it is"),
])
def test_wrong_shapers_fail(wrong, why):
    result = run_checks(EX, wrong)
    assert result.status == "failed" and result.points < EX.points, (why, result.message)


def test_unshaped_and_full_period_fail_on_vibration_zvd_on_the_move_time():
    unshaped = _metrics(lambda c, m, d: c)
    assert all(abs(m["vibration_ratio"] - 1.0) < 1e-12 for m in unshaped)
    late = _metrics(_zv_variant(half_periods=2.0))
    assert max(m["vibration_ratio"] for m in late) > 0.5
    zvd = _metrics(_zv_variant(robust=True))
    assert all(m["move_time_s"] > BOUNDS["move_time_s"] for m in zvd)


def test_the_loop_rejects_unusable_commands_and_is_deterministic():
    args = EX.cases(1)[0].args
    for bad, match in ((lambda c, m, d: c[:-1], "shape"), (lambda c, m, d: c * np.nan, "non-finite"),
                       (lambda c, m, d: "x", "expected")):
        with pytest.raises(ValueError, match=match):
            shaped_move.run_shaped_moves(bad, *args)
    a = shaped_move.run_shaped_moves(shaped_move.shaped_command, *args)
    b = shaped_move.run_shaped_moves(shaped_move.shaped_command, *args)
    assert a["vibration_ratio"] == b["vibration_ratio"] and a["move_time_s"] == b["move_time_s"]


def test_simulate_returns_the_trace():
    run = simulate("shaping.shaped_command", shaped_move.shaped_command, 1)
    tr = run["trace"]
    assert tr["t"].shape == tr["link_0"].shape == tr["shaped_command_1"].shape
    after = tr["t"] >= shaped_move.SETTLE_TIME
    assert np.abs(tr["link_0"][after]).max() < 0.05 * np.abs(tr["link_unshaped_0"][after]).max()


def test_rigid_feedforward_is_eq6_with_infinite_stiffness():
    """The loop's one-pass feedforward equals the chapter's eq. (6) (elastic_inverse_dynamics, K -> inf)."""
    arm = ElasticArm(0.5)
    t, command, _ = shaped_move.move_setup(1, 0.5, 0.5, 0.8)
    u_ff, ref, ref_d = shaped_move.rigid_feedforward(arm, 1, Q_HOME, command)
    Q = np.zeros((5, t.size, 6))
    Q[0] = Q_HOME
    Q[0, :, 1] = command
    Q[1, :, 1] = np.gradient(command, shaped_move.DT)
    Q[2, :, 1] = np.gradient(Q[1, :, 1], shaped_move.DT)
    ff = elastic_inverse_dynamics(arm, Q, shaped_move.DT, stiffness=np.inf)
    scale = np.abs(ff.u_ff).max()
    assert np.abs(u_ff - ff.u_ff).max() < 2e-3 * scale        # 2nd- vs 4th-order differences
    np.testing.assert_allclose(ref, ff.ref, atol=1e-12)


def test_the_modes_given_are_what_the_simulated_link_rings_at():
    """The unshaped move's residual (the DART simulation) fitted by a damped sinusoid: its frequency
    is the first mode handed to the student (from the linearised closed loop)."""
    from scipy.optimize import curve_fit

    t, _, modes = shaped_move.move_setup(1, 0.0, 0.5, 0.8)
    _, _, q = shaped_move._unshaped(1, 0.0, 0.5, 0.8)
    rest = shaped_move._unshaped(1, 0.0, 0.5, 0.8)[1]
    keep = t >= 0.6
    y, tt = q[keep] - rest, t[keep] - 0.6
    f0, z0 = modes[0]

    def ring(tt, a, b, f, sigma, c):
        return np.exp(-sigma * tt) * (a * np.cos(2 * np.pi * f * tt) + b * np.sin(2 * np.pi * f * tt)) + c

    p, _ = curve_fit(ring, tt, y, p0=[y[0], 0.0, f0, 2 * np.pi * f0 * z0, 0.0])
    assert abs(p[2] - f0 * math.sqrt(1 - z0 * z0)) < 0.03 * f0


def test_the_exercise_table():
    ids = [e.id for e in exercises.EXERCISES]
    assert ids == [f"shaping.{e.function}" for e in exercises.EXERCISES]
    assert "shaping.shaped_command" in ids and exercises.NOTEBOOKS == {"shaping": ids}
    labels = [c.label for c in EX.cases(7)]
    assert labels[0].startswith("edge") and labels[-1].startswith("random")
    assert repr([c.args for c in EX.cases(7)]) != repr([c.args for c in EX.cases(8)])
    assert len(EX.hints) == 2


# --- independent checks of the other exercises' references ------------------------------------

def _mode_system(f, z):
    wn = 2 * math.pi * f
    return signal.lti([wn * wn], [1.0, 2 * z * wn, wn * wn])


def _residual_by_lsim(shaper, f, z):
    """Residual vibration of a shaped unit step through x'' + 2 z wn x' + wn^2 x = wn^2 u (scipy's
    lsim), as eqs. (20)-(22) define it: the ringing's amplitude at the last impulse, as a share of
    the amplitude an unshaped unit step starts with (1 / sqrt(1 - z^2))."""
    amps, times = shaper
    td = 1 / (f * math.sqrt(1 - z * z))
    t = np.linspace(0, times[-1] + td, 10001)
    u_shaped = sum(a * (t >= ti) for a, ti in zip(amps, times))
    y = signal.lsim(_mode_system(f, z), u_shaped, t)[1]
    sigma, wd = z * 2 * math.pi * f, 2 * math.pi * f * math.sqrt(1 - z * z)
    i = np.flatnonzero(t >= times[-1] + 1e-9)[0] + 2        # just after the last impulse
    x, v = y[i] - 1.0, np.gradient(y, t)[i]
    amplitude = math.hypot(x, (v + sigma * x) / wd) * math.exp(sigma * (t[i] - times[-1]))
    return amplitude * math.sqrt(1 - z * z)


@pytest.mark.parametrize("f,z", [(1.806, 0.385), (5.0, 0.05), (2.0, 0.6)])
def test_zv_fmis_and_robust_shapers_cancel_the_mode_in_scipy(f, z):
    assert _residual_by_lsim(zv_shaper(f, z), f, z) < 2e-3
    assert _residual_by_lsim(fmis_zv_shaper(f, z, 0.01), f, z) < 2e-3
    assert _residual_by_lsim(exercises.robust_multimode_zv([(f, z)], 1), f, z) < 2e-3
    # the undamped half period leaves vibration where the damping is large
    K = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    wrong = (np.array([1, K]) / (1 + K), np.array([0.0, 0.5 / f]))
    assert _residual_by_lsim(wrong, f, z) > (0.05 if z > 0.3 else 1e-4)


@pytest.mark.parametrize("seed", range(4))
def test_residual_vibration_equals_the_scipy_simulation(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    amps = rng.uniform(0.1, 1, n)
    amps /= amps.sum()
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.8, n - 1))])
    f, z = float(rng.uniform(0.8, 4.0)), float(rng.uniform(0.02, 0.4))
    ours = residual_vibration((amps, times), f, z)
    assert abs(ours - _residual_by_lsim((amps, times), f, z)) < 3e-3 * max(ours, 0.1)


def test_robust_multimode_equals_brute_force_enumeration():
    modes, r_t = [(2.0, 0.1), (3.1, 0.05)], 1
    impulses = {}
    singles = [zv_shaper(f, z) for f, z in modes for _ in range(r_t + 1)]
    for combo in itertools.product(*[range(2)] * len(singles)):
        t = sum(s[1][i] for s, i in zip(singles, combo))
        a = math.prod(s[0][i] for s, i in zip(singles, combo))
        key = round(t, 9)
        impulses[key] = impulses.get(key, 0.0) + a
    times = np.array(sorted(impulses))
    amps, t_ours = exercises.robust_multimode_zv(modes, r_t)
    np.testing.assert_allclose(t_ours, times, atol=1e-9)
    np.testing.assert_allclose(amps, [impulses[k] for k in sorted(impulses)], rtol=1e-12)
    # r_t = 1 is ZVD for one mode
    np.testing.assert_allclose(exercises.robust_multimode_zv([(2.0, 0.1)], 1)[0], zvd_shaper(2.0, 0.1)[0])


def test_shaped_derivative_equals_a_direct_sum():
    rng = np.random.default_rng(4)
    u = rng.standard_normal(50).cumsum()
    amps, steps = np.array([0.2, 0.5, 0.3]), np.array([0, 3, 7])
    y = exercises.shaped_derivative(u, (amps, steps * 0.01), 0.01)
    held = lambda k: u[min(max(k, 0), u.size - 1)]  # noqa: E731
    direct = [sum(a * held(k - s) for a, s in zip(amps, steps)) for k in range(u.size + 7)]
    np.testing.assert_allclose(y, direct, rtol=1e-12, atol=1e-12)


def test_modes_from_denominator_recovers_known_poles():
    """A denominator built from continuous poles with numpy's poly (z = exp(s dt)): the modes come back."""
    from course_pkg.shaping.modal import modes_from_denominator

    freqs, zetas, dt = np.array([3.0, 11.0, 24.0]), np.array([0.02, 0.1, 0.3]), 0.005
    wn = 2 * np.pi * freqs
    s = -zetas * wn + 1j * wn * np.sqrt(1 - zetas ** 2)
    z = np.exp(np.concatenate([s, s.conj()]) * dt)
    alpha = np.real(np.poly(z))[::-1] * 3.7                 # any scale
    f_out, z_out = modes_from_denominator(alpha, dt)
    np.testing.assert_allclose(f_out, freqs, rtol=1e-8)
    np.testing.assert_allclose(z_out, zetas, rtol=1e-7)

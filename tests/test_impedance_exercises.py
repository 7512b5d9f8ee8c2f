"""The impedance chapter's new exercises (issue 15): each reference checked against an independent
computation — DART's mass matrix, Coriolis/gravity vector and Jacobian, a closed-loop DART run
against the hand-solved error dynamics, scipy's integration of the target impedance and its
hand-derived steady states, the virtual work of the load — and the simulator exercise's bounds
against the reference, the printed erratum, a sign error and trivial answers."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from course_pkg.impedance import exercises as EX
from course_pkg.impedance import force_loop as FL
from course_pkg.impedance.contact_force import contact_force
from course_pkg.impedance.device import HANDLE, handle_offset, load_device_data, make_plant
from course_pkg.impedance.dynamics import L1, L2, PHI_PAPER, forward_kinematics, inverse_kinematics
from course_pkg.impedance.observer import KO_PAPER, ibp_observer_step


def _by_id(exercise_id):
    return next(e for e in EX.EXERCISES if e.id == exercise_id)


def _friction(w):
    """B(θ̇) from the device's data file (the simulator's friction), not from φ."""
    fr = load_device_data()["friction"]
    return np.array(fr["coulomb_Nm"]) * np.sign(w) + np.array(fr["viscous_Nms"]) * w


# --- computed torque (eq. 6) ------------------------------------------------------------------

def test_computed_torque_matches_darts_equations_of_motion():
    """τm = M_DART v + (C θ̇ + G)_DART + B(θ̇) - τ̂d at random states, v the bracket of eq. (6)."""
    _, skel = make_plant()
    rng = np.random.default_rng(5)
    for _ in range(25):
        thr, dthr, ddthr = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        th, w = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        kp, kd, tau_hat = rng.uniform(50, 500, 2), rng.uniform(5, 50, 2), rng.uniform(-5, 5, 2)
        skel.setPositions(th)
        skel.setVelocities(w)
        v = ddthr + kp * (thr - th) + kd * (dthr - w)
        expected = np.array(skel.getMassMatrix()) @ v + np.array(skel.getCoriolisAndGravityForces()) \
            + _friction(w) - tau_hat
        got = EX.computed_torque_reference(np.array([thr, dthr, ddthr]), th, w, PHI_PAPER, kp, kd, tau_hat)
        np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-7)


def test_printed_h21_disagrees_with_dart_when_the_joints_move_differently():
    _, skel = make_plant()
    th, w, z = np.array([0.7, 1.1]), np.array([0.8, -1.5]), np.zeros(2)
    kp, kd = np.array([400.0, 400.0]), np.array([40.0, 40.0])
    skel.setPositions(th)
    skel.setVelocities(w)
    dart = np.array(skel.getCoriolisAndGravityForces()) + _friction(w)
    wrong = EX.computed_torque_printed_h21(np.array([th, w, z]), th, w, PHI_PAPER, kp, kd, z)
    assert abs(wrong[1] - dart[1]) > 0.1
    right = EX.computed_torque_reference(np.array([th, w, z]), th, w, PHI_PAPER, kp, kd, z)
    np.testing.assert_allclose(right, dart, atol=1e-8)


def test_computed_torque_in_dart_gives_the_hand_solved_error_dynamics():
    """Exact model and exact state: each joint's error obeys ë + Kd ė + Kp e = 0; with Kp = 400,
    Kd = 40 (ζ = 1, ωn = 20) e(t) = (e0 + (ė0 + 20 e0) t) e^(-20 t)."""
    dt = 1e-4
    world, skel = make_plant(dt)
    e0 = np.array([0.05, -0.08])
    c, a, om = np.array([0.6, 1.2]), np.array([0.3, 0.4]), np.array([2.0, 2.5])
    ref = lambda t: (c + a * np.sin(om * t), a * om * np.cos(om * t), -a * om ** 2 * np.sin(om * t))
    thr0, dthr0, _ = ref(0.0)
    skel.setPositions(thr0 - e0)
    skel.setVelocities(dthr0)
    kp, kd = np.array([400.0, 400.0]), np.array([40.0, 40.0])
    errs, ts = [], []
    for k in range(3000):
        t = k * dt
        th, w = np.array(skel.getPositions()), np.array(skel.getVelocities())
        thr, dthr, ddthr = ref(t)
        errs.append(thr - th)
        ts.append(t)
        tau = EX.computed_torque_reference(np.array([thr, dthr, ddthr]), th, w, PHI_PAPER, kp, kd, np.zeros(2))
        skel.setForces(tau - _friction(w))      # the plant's friction, as in the simulator
        world.step()
    t = np.array(ts)[:, None]
    expected = (e0 + 20 * e0 * t) * np.exp(-20 * t)
    assert np.max(np.abs(np.array(errs) - expected)) < 2e-4   # measured 5e-5


# --- impedance law (eqs. 13-16) -----------------------------------------------------------------

def _iterate(F, p0, x0, dx0, M, B, K, g, dt, T):
    p, v = np.array(p0, dtype=float), np.zeros(2)
    for _ in range(int(round(T / dt))):
        _, v, p = EX.impedance_force_reference(F, p, v, x0, dx0, M, B, K, g, dt)
    return p, v


def test_impedance_step_follows_scipys_mass_spring_damper():
    F, M, B, K, g = np.array([12.0, -7.0]), np.array([4.0, 2.0]), np.array([30.0, 10.0]), np.array([80.0, 60.0]), \
        np.array([10.0, 0.0])
    x0, p0 = np.array([0.2, 0.2]), np.array([0.3, 0.5])

    def rhs(t, y):
        p, v = y[:2], y[2:]
        return np.concatenate([v, (F - B * v - K * (p - x0)) / M + g])

    sol = solve_ivp(rhs, (0, 1.5), np.concatenate([p0, [0, 0]]), rtol=1e-10, atol=1e-12)
    p, v = _iterate(F, p0, x0, np.zeros(2), M, B, K, g, 1e-4, 1.5)
    np.testing.assert_allclose(p, sol.y[:2, -1], atol=2e-4)
    np.testing.assert_allclose(v, sol.y[2:, -1], atol=2e-3)


def test_impedance_step_steady_states_by_hand():
    F, M, B, g, x0 = np.array([12.0, -7.0]), np.array([4.0, 4.0]), np.array([50.0, 50.0]), np.array([10.0, 0.0]), \
        np.array([0.2, 0.2])
    K = np.array([80.0, 80.0])
    p, v = _iterate(F, x0, x0, np.zeros(2), M, B, K, g, 1e-3, 8.0)
    np.testing.assert_allclose(p, x0 + (F + M * g) / K, atol=1e-6)   # spring: x0 + (F + Mz g)/Kz
    # pure damper: terminal velocity ẋ0 + (F + Mz g)/Bz
    dx0 = np.array([0.05, 0.0])
    _, v = _iterate(F, x0, x0, dx0, M, B, np.zeros(2), g, 1e-3, 3.0)
    np.testing.assert_allclose(v, dx0 + (F + M * g) / B, rtol=1e-6)
    # the user holding the virtual weight (F = -Mz g) keeps it still
    a, v, p = EX.impedance_force_reference(-M * g, x0, np.zeros(2), x0, np.zeros(2), M, B, np.zeros(2), g, 1e-3)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)


# --- the load as joint torques (§V-A) --------------------------------------------------------------

def _dart_torques(theta, F):
    _, skel = make_plant()
    body, off = skel.getBodyNode(HANDLE), handle_offset()
    out = []
    for th, f in zip(theta, F):
        skel.setPositions(np.asarray(th, dtype=float))
        J = np.array(body.getLinearJacobian(off))[:2]
        out.append(J.T @ f)
    return np.array(out)


def test_load_torques_match_darts_jacobian():
    rng = np.random.default_rng(2)
    th = np.column_stack([rng.uniform(-1.5, 1.5, 12), rng.uniform(0.2, 2.6, 12)])
    (M, h), tau = EX.load_torques_reference(th, "mass", 40.0, 10.0, 0.3, (0.2, 0.2), L1, L2)
    assert (M, h) == pytest.approx((4.0, 0.25))
    np.testing.assert_allclose(tau, _dart_torques(th, np.tile([M * 10.0, 0.0], (12, 1))), atol=1e-9)
    x0 = np.array([0.2, 0.2])
    (k, dx), tau = EX.load_torques_reference(th, "spring", 40.0, 10.0, 0.6, x0, L1, L2)
    assert (k, dx) == pytest.approx((80.0, 0.5))
    _, skel = make_plant()
    body = skel.getBodyNode(HANDLE)
    p = []
    for q in th:   # the handle from DART's kinematics
        skel.setPositions(q)
        T = body.getWorldTransform().matrix()
        p.append((T[:3, :3] @ handle_offset() + T[:3, 3])[:2])
    np.testing.assert_allclose(tau, _dart_torques(th, -k * (np.array(p) - x0)), atol=1e-9)


def _path(p_start, p_end, n=2001):
    s = np.linspace(0, 1, n)[:, None]
    return np.array([inverse_kinematics(q) for q in (1 - s) * np.asarray(p_start) + s * np.asarray(p_end)])


@pytest.mark.parametrize("E", [10.0, 20.0])
def test_load_torques_do_the_designed_work(E):
    """Virtual work ∫ τ·dθ along the lift equals -M g h (the lift costs the user M g h <= Ê)."""
    (M, h), _ = EX.load_torques_reference(np.zeros((1, 2)), "mass", 40.0, E, 0.3, (0.2, 0.2), L1, L2)
    th = _path((0.45, 0.4), (0.45 - h, 0.4))
    _, tau = EX.load_torques_reference(th, "mass", 40.0, E, 0.3, (0.2, 0.2), L1, L2)
    mid = 0.5 * (tau[1:] + tau[:-1])
    work = float(np.sum(mid * np.diff(th, axis=0)))
    assert work == pytest.approx(-M * 10.0 * h, rel=1e-5)
    assert -work <= E + 1e-9 and M * 10.0 <= 40.0 + 1e-9


def test_spring_torques_store_the_energy_limit():
    x0 = np.array([0.2, 0.2])
    (k, dx), _ = EX.load_torques_reference(np.zeros((1, 2)), "spring", 40.0, 10.0, 0.6, x0, L1, L2)
    th = _path(x0, x0 + [0.0, dx])
    _, tau = EX.load_torques_reference(th, "spring", 40.0, 10.0, 0.6, x0, L1, L2)
    work = float(np.sum(0.5 * (tau[1:] + tau[:-1]) * np.diff(th, axis=0)))
    assert work == pytest.approx(-10.0, rel=1e-5)    # -k Δx²/2 = -Ê
    np.testing.assert_allclose(np.abs(forward_kinematics(th[-1]) - x0)[1] * k, 40.0, rtol=1e-6)


# --- the simulator exercise: the force estimate in the DART loop --------------------------------------

def _erratum_tau_d1_twice(state, theta, dtheta, tau_m, dt):
    """Eq. (2) as printed, τd = [τd1 τd1]: the shoulder's estimate used for both joints."""
    tau, s = ibp_observer_step(state, theta, dtheta, tau_m, PHI_PAPER, KO_PAPER, dt)
    return contact_force(np.array([tau[0], tau[0]]), theta, L1, L2, singular_tol=0.05), s


def _sign_error(state, theta, dtheta, tau_m, dt):
    F, s = FL.force_estimate(state, theta, dtheta, tau_m, dt)
    return -F, s


def _ignores_dt(state, theta, dtheta, tau_m, dt):
    return FL.force_estimate(state, theta, dtheta, tau_m, 1e-3)


BOUND_N = EX.FORCE_RMSE_BOUND_N


def test_reference_estimator_is_well_inside_the_bound_and_fast():
    t0 = time.perf_counter()
    rmse = {sc: FL.run_force_estimate(FL.force_estimate, sc)["force_rmse_N"] for sc in FL.SCENARIOS}
    assert time.perf_counter() - t0 < 8.0
    assert all(v < 0.6 * BOUND_N for v in rmse.values()), rmse   # measured 0.94, 0.97, 0.58 N


@pytest.mark.parametrize("wrong", [_erratum_tau_d1_twice, _sign_error])
def test_erratum_and_sign_error_fail_every_scenario(wrong):
    for sc in FL.SCENARIOS:
        assert FL.run_force_estimate(wrong, sc)["force_rmse_N"] > 1.5 * BOUND_N


def test_the_simulator_exercise_scores_the_reference_and_the_wrong_variants():
    from course_pkg.checker import run_checks

    ex = _by_id("impedance.force_estimate")
    assert ex.simulation is not None and ex.function == "force_estimate"
    assert run_checks(ex, FL.force_estimate).status == "passed"
    for wrong in (_erratum_tau_d1_twice, _sign_error):
        r = run_checks(ex, wrong)
        assert r.status == "failed" and r.points == 0.0, r.message
    r = run_checks(ex, _ignores_dt)
    assert r.status == "failed" and 0 < r.points < ex.points   # only the 4 ms scenario catches it


def test_ignoring_dt_fails_the_coarse_scenario():
    assert FL.run_force_estimate(_ignores_dt, "coarse")["force_rmse_N"] > BOUND_N


def test_zero_estimate_fails_and_bad_returns_raise():
    for sc in FL.SCENARIOS:
        assert FL.run_force_estimate(lambda s, *a: (np.zeros(2), s), sc)["force_rmse_N"] > 3 * BOUND_N
    for bad in (lambda s, *a: np.zeros(2), lambda s, *a: s, lambda s, *a: (np.full(2, np.nan), s),
                lambda s, *a: (np.zeros(3), s)):
        with pytest.raises(ValueError, match="step returned"):
            FL.run_force_estimate(bad, "steady")


def test_the_loop_applies_the_stated_force_through_dart():
    """The logged F is what DART applied: with the user's force the PD-tracked arm lags differently
    than without, and the package's estimate follows F (not zero) — the trace is of a real run."""
    out = FL.run_force_estimate(FL.force_estimate, "steady")
    tr = out["trace"]
    k = tr["t"] > 0.5
    np.testing.assert_allclose(tr["F"][k], np.tile([15.0, -8.0], (int(k.sum()), 1)))
    assert np.max(np.abs(tr["F_hat"][k] - tr["F"][k])) < 3.0


# --- the exercise definitions --------------------------------------------------------------------

NEW = ("impedance.computed_torque", "impedance.impedance_force", "impedance.load_torques")


@pytest.mark.parametrize("exercise_id", [e.id for e in EX.EXERCISES])
def test_label_convention_and_ids(exercise_id):
    ex = _by_id(exercise_id)
    assert ex.id == f"impedance.{ex.function}"
    cases = ex.cases(7)
    kinds = ["edge" if c.label.startswith("edge") else "bad" if c.label.startswith("bad input") else
             "random" if c.label.startswith("random") else "other" for c in cases]
    if getattr(ex, "simulation", None) is None:
        assert "other" not in kinds
        assert kinds == sorted(kinds, key=["edge", "bad", "random"].index), kinds
        for c, kind in zip(cases, kinds):
            assert (ex.expected(c).error == "ValueError") == (kind == "bad"), c.label
    assert len(ex.hints) == 2


@pytest.mark.parametrize("exercise_id", NEW)
def test_new_exercises_a_wrong_answer_fails(exercise_id):
    from course_pkg.checker import run_checks

    ex = _by_id(exercise_id)
    assert run_checks(ex, ex.reference).status == "passed"

    def off(*args):
        out = ex.reference(*args)
        if isinstance(out, tuple):
            return tuple(np.asarray(o) * 1.01 for o in out)
        return np.asarray(out) * 1.01

    assert run_checks(ex, off).status != "passed"


def test_printed_h21_is_caught_by_the_key_cases():
    from course_pkg.checker import run_checks

    ex = _by_id("impedance.computed_torque")
    r = run_checks(ex, EX.computed_torque_printed_h21)
    assert r.status != "passed"
    assert r.points <= 0.25 * ex.points + 1e-9


def test_at_least_six_exercises():
    assert len(EX.EXERCISES) >= 6 and len({e.id for e in EX.EXERCISES}) == len(EX.EXERCISES)

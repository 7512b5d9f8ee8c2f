"""§III-V of paper 1: observers, contact force (incl. θ2 = 0), impedance, load design, simulator."""

import math

import numpy as np
import pytest

from course_pkg.impedance import contact_force as CF
from course_pkg.impedance import dynamics as D
from course_pkg.impedance import load_design as LD
from course_pkg.impedance import observer as OB
from course_pkg.impedance import scenarios as S
from course_pkg.impedance.computed_torque import computed_torque
from course_pkg.impedance.impedance_control import ImpedanceController, impedance_acceleration, joint_reference
from course_pkg.impedance.simulator import LoopConfig, rmse, simulate


@pytest.fixture(scope="module")
def table2_log():
    return S.table2_run(8.0)


def test_ibp_observer_tracks_injected_disturbance(table2_log):
    log = table2_log
    k = log.t > 0.5
    err = rmse(log.tau_hat[k] - log.tau_d[k])
    # first-order lag 1/Ko of a 10 N m, 0.125 Hz sinusoid: 10 × 0.785 / 30 ≈ 0.26 N m amplitude
    assert err[0] < 0.3 and err[1] < 0.15
    assert np.corrcoef(log.tau_hat[k, 0], log.tau_d[k, 0])[0, 1] > 0.999


def test_direct_form_equals_ibp_in_discrete_time(table2_log):
    """With backward differences, Euler-integrating eq. (7) telescopes into eq. (8): the direct
    estimate is the integration-by-parts one, one sample later."""
    log = table2_log
    gap = rmse(log.tau_hat_direct[1:] - log.tau_hat[:-1])
    assert np.all(gap < 0.02)
    assert np.all(rmse(log.tau_hat_direct - log.tau_hat) > 5 * gap)  # (not the same sample)
    # but the acceleration itself is noisy: one count per sample is ~13 rad/s² at 1 kHz
    acc = np.diff(log.dtheta_m, axis=0) / 1e-3
    true_acc = np.diff(log.dtheta, axis=0) / 1e-3
    assert np.all(rmse(acc - true_acc) > 5.0)


def test_offline_replay_of_direct_form_matches_the_loop(table2_log):
    log = table2_log
    acc = np.zeros_like(log.dtheta_m)
    acc[1:] = np.diff(log.dtheta_m, axis=0) / 1e-3
    est = OB.replay_direct(log.theta_m, log.dtheta_m, acc, log.tau_m)
    np.testing.assert_allclose(est, log.tau_hat_direct, atol=1e-9)
    filtered = OB.replay_direct(log.theta_m, log.dtheta_m, acc, log.tau_m, acc_cutoff_hz=10.0)
    assert np.all(rmse(filtered - est) > 0.02)
    with pytest.raises(ValueError):
        OB.replay_direct(log.theta_m, log.dtheta_m, acc[:-1], log.tau_m)


def test_observer_step_function_matches_class():
    rng = np.random.default_rng(4)
    obs = OB.IBPObserver(D.PHI_PAPER, (30, 30), 1e-3)
    state = obs.state
    for _ in range(20):
        t, w, u = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        tau_ref = obs.update(t, w, u)
        tau, state = OB.ibp_observer_step(state, t, w, u, D.PHI_PAPER, (30, 30), 1e-3)
        np.testing.assert_allclose(tau, tau_ref, rtol=1e-13)
        np.testing.assert_allclose(state, obs.state, rtol=1e-13)


def test_ibp_observer_converges_with_ko_rate():
    """Constant disturbance, exact model, exact sensing: τ̂d → τd as 1 - exp(-Ko t)."""
    tau_d = np.array([2.0, -1.0])
    obs = OB.IBPObserver(D.PHI_PAPER, (30, 30), 1e-4)
    t, w = np.array([0.5, 0.8]), np.zeros(2)
    u = D.gravity_vector(t)  # holds the arm, the disturbance then accelerates it
    dt, hist = 1e-4, []
    for k in range(2000):
        a = D.forward_dynamics(t, w, u + tau_d)
        hist.append(obs.update(t, w, u))
        w = w + dt * a
        t = t + dt * w
    hist = np.array(hist)
    assert np.allclose(hist[-1], tau_d, atol=0.02)
    k33 = int(round(1 / 30 / dt))
    np.testing.assert_allclose(hist[k33] / tau_d, 1 - math.exp(-1), atol=0.03)


def test_contact_force_inverts_jacobian_transpose():
    rng = np.random.default_rng(5)
    for _ in range(30):
        t = np.array([rng.uniform(-3, 3), rng.uniform(0.1, 3.0)])
        F = rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(CF.contact_force(CF.joint_torque(F, t), t), F, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(CF.joint_torque(F, t), D.jacobian(t).T @ F, atol=1e-12)


def test_contact_force_straight_arm_branch():
    """θ2 = 0: only the tangential part t·F is observable; eq. (9) returns t τd1/(l1+l2)."""
    t1 = 0.4
    tang = np.array([-math.sin(t1), math.cos(t1)])
    F = 7.0 * tang + 5.0 * np.array([math.cos(t1), math.sin(t1)])  # radial part unobservable
    tau = CF.joint_torque(F, [t1, 0.0])
    np.testing.assert_allclose(tau[1], tau[0] * D.L2 / (D.L1 + D.L2))
    np.testing.assert_allclose(CF.contact_force(tau, [t1, 0.0]), 7.0 * tang, atol=1e-12)
    assert np.all(np.isfinite(CF.contact_force(tau, [t1, 1e-9])))


@pytest.mark.parametrize("tau, theta", [
    ([1.0, 2.0], [0.2, math.pi]),
    ([1.0, 2.0], [0.2, -math.pi + 0.01]),
    ([math.nan, 2.0], [0.2, 1.0]),
    ([1.0, 2.0], [0.2, math.inf]),
])
def test_contact_force_singular_or_nan_raises(tau, theta):
    with pytest.raises(ValueError):
        CF.contact_force(tau, theta)


def test_contact_force_estimate_in_dart_run():
    log = S.table3_run(6.0)
    k = log.t > 0.5
    r = rmse(log.F_hat[k] - log.F[k])
    assert r[0] < 5.0 and r[1] < 2.5
    far = k & (np.abs(np.sin(log.theta[:, 1])) > 0.3)
    assert np.all(rmse(log.F_hat[far] - log.F[far]) < 1.0)


def test_weight_training_rule_otherwise_branch():
    """Corrected 'otherwise': h = ĥ, M = F̂/g; both limits hold. M = Ê/(gĥ) would break the force limit."""
    rng = np.random.default_rng(6)
    for _ in range(50):
        F, E, h = rng.uniform(10, 100), rng.uniform(1, 50), rng.uniform(0.05, 0.6)
        M, hh = LD.weight_training_load(F, E, h, 10.0)
        assert M * 10.0 <= F * (1 + 1e-12) and M * 10.0 * hh <= E * (1 + 1e-12) and hh <= h * (1 + 1e-12)
        if E / F > h:
            assert hh == h
            assert (E / (10.0 * h)) * 10.0 > F   # the alternative M = Ê/(g ĥ) would need more than F̂
    assert LD.weight_training_load(40, 10, 0.3) == (4.0, 0.25)


def test_spring_and_damper_rules():
    assert LD.spring_load(40, 10, 0.6) == (80.0, 0.5)
    k, dx = LD.spring_load(40, 10, 0.3)
    assert dx == 0.3 and k * dx == pytest.approx(40) and k * dx ** 2 / 2 <= 10
    b, P, v = LD.damper_load(40, 40)
    bs = np.linspace(5, 200, 400)
    assert bs[np.argmax([LD.damper_power(x, 40, 40) for x in bs])] == pytest.approx(b, rel=0.02)
    assert P == pytest.approx(10.0) and v == pytest.approx(0.5)
    assert LD.rehabilitation_spring(20, 0.5) == pytest.approx(40.0)
    assert LD.hill_b0(40, 1.0) == 40.0
    for call in (lambda: LD.spring_load(0, 1, 1), lambda: LD.damper_power(-1, 40, 40),
                 lambda: LD.weight_training_load(40, 10, 0.3, g=0)):
        with pytest.raises(ValueError):
            call()


def test_impedance_validation_and_acceleration():
    a = impedance_acceleration([40.0, 0.0], [0.3, 0.3], [0.1, 0.0], [0.2, 0.2], [0, 0], [4, 4], [50, 50], [80, 80], [10, 0])
    np.testing.assert_allclose(a, [(40 - 50 * 0.1 - 80 * 0.1) / 4 + 10, (0 - 0 - 80 * 0.1) / 4])
    with pytest.raises(ValueError, match="Mz"):
        ImpedanceController([0.0, 4.0], [50, 50], [0, 0], p0=(0.3, 0.3))
    with pytest.raises(ValueError, match="both"):
        ImpedanceController([4.0, 4.0], [0, 50], [0, 0], p0=(0.3, 0.3))
    with pytest.raises(ValueError, match="p0"):
        ImpedanceController([4.0, 4.0], [50, 50], [0, 0], p0=(0.9, 0.3))
    imp = ImpedanceController([4.0, 4.0], [50, 50], [0, 0], p0=(0.3, 0.3))
    with pytest.raises(ValueError, match="finite"):
        imp.step((math.nan, 0.0), 0.0)
    with pytest.raises(ValueError):
        joint_reference([0.9, 0.3], [0, 0], [0, 0])


def test_impedance_saturates_at_workspace_boundary():
    imp = ImpedanceController([1.0, 1.0], [5, 5], [0, 0], p0=(0.3, 0.5))
    for k in range(3000):
        p, v, a = imp.step((0.0, 100.0), k * 1e-3)
    assert imp.saturated > 0
    assert math.hypot(*imp.p) <= imp.r_max + 1e-12 and all(math.isfinite(x) for x in imp.p + imp.v)


def test_joint_reference_is_consistent_with_kinematics():
    th = np.array([0.4, 1.1])
    w, acc = np.array([0.3, -0.5]), np.array([1.0, 2.0])
    p = D.forward_kinematics(th)
    dp = D.jacobian(th) @ w
    ddp = D.jacobian(th) @ acc + D.jacobian_dot_times_dtheta(th, w)
    tr, dtr, ddtr = joint_reference(p, dp, ddp)
    np.testing.assert_allclose(tr, th, atol=1e-10)
    np.testing.assert_allclose(dtr, w, atol=1e-10)
    np.testing.assert_allclose(ddtr, acc, atol=1e-8)


def test_computed_torque_with_exact_model_is_inverse_dynamics():
    th, w, a = np.array([0.4, 1.1]), np.array([0.3, -0.5]), np.array([1.0, 2.0])
    tau = computed_torque(th, w, a, th, w, D.PHI_PAPER, tau_d_hat=[1.0, -1.0])
    np.testing.assert_allclose(tau, D.inverse_dynamics(th, w, a) - [1.0, -1.0], atol=1e-12)
    with pytest.raises(ValueError, match="Kp"):
        computed_torque(th, w, a, th, w, D.PHI_PAPER, Kp=[0, 1])


def test_computed_torque_tracking_in_dart():
    """Eq. (6) drives the DART plant along the identification reference with small error."""
    ref = S._reference(S.W_DOB)
    log = simulate(LoopConfig(T=3.0, mode="pd", reference=ref, Kp=(400.0, 400.0), Kd=(40.0, 40.0)))
    pd_err = rmse(log.theta - np.array([ref(t)[0] for t in log.t]))
    imp = ImpedanceController([4, 4], [50, 50], [80, 80], x0=(0.3, 0.4), p0=(0.3, 0.4))
    log = simulate(LoopConfig(T=2.0, mode="impedance", impedance=imp, force_source="sensor", user=S.ProfileUser()))
    ct_err = rmse(log.p - log.p_r)
    assert np.all(ct_err < 2e-3)      # computed torque + observer: millimetres
    assert pd_err[0] > 1e-2            # the PD law alone sags under gravity at the shoulder


def test_simulator_rejects_bad_configs():
    for cfg in (LoopConfig(T=1.0, mode="pd"), LoopConfig(T=-1.0, mode="pd", reference=lambda t: ((0, 0), (0, 0))),
                LoopConfig(T=1.0, mode="dance"), LoopConfig(T=1.0, mode="impedance")):
        with pytest.raises(ValueError):
            simulate(cfg)


def test_nan_user_force_raises_instead_of_a_nan_trajectory():
    class Broken:
        def force(self, t, p, dp):
            return (math.nan, 0.0) if t > 0.1 else (0.0, 0.0)
    imp = ImpedanceController([4, 4], [50, 50], [0, 0], p0=(0.3, 0.4))
    with pytest.raises(ValueError, match="non-finite"):
        simulate(LoopConfig(T=0.5, mode="impedance", impedance=imp, user=Broken()))


def test_rehab_x0_derivative_as_printed():
    ts = np.linspace(0, 8, 801)
    y = np.array([S.rehab_x0(t)[0][1] for t in ts])
    dy = np.array([S.rehab_x0(t)[1][1] for t in ts])
    np.testing.assert_allclose(np.gradient(y, ts)[2:-2], dy[2:-2], atol=2e-4)

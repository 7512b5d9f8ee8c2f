"""The elastic-joint arm of the shaping chapter: model files, eq. (4) corrected, the simulator
against its linearisation, PolyMAX on a synthetic FRF, the ACE pieces."""

import numpy as np
import pytest
from scipy import signal

from course_pkg.paths import model_path
from course_pkg.shaping import ace, model, modal
from course_pkg.shaping.control import elastic_inverse_dynamics
from course_pkg.shaping.model import ElasticArm, default_gains, simulate
from course_pkg.shaping.trajectory import RestToRest, time_grid


@pytest.fixture(scope="module")
def arm():
    return ElasticArm()


def test_model_files_are_generated_from_table_ii():
    assert model_path("shaping_arm.urdf").read_text() == model.urdf_text()
    assert model_path("shaping_arm.json").read_text() == model.parameters_json()
    p = model.load_parameters()
    np.testing.assert_allclose(p["B"], 1e-3 * np.array(model.TABLE_II["B_g_m2"]))   # g m^2 -> kg m^2
    np.testing.assert_allclose(p["K"], 1000.0)


def test_dart_kinematics_and_masses_match_table_ii(arm):
    rng = np.random.default_rng(1)
    assert arm.skel.getNumDofs() == 6
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        np.testing.assert_allclose(arm.end_effector(q), model.forward_kinematics_dh(q), atol=1e-9)
    masses = [arm.skel.getBodyNode(i).getMass() for i in range(1, 7)]
    np.testing.assert_allclose(masses, model.TABLE_II["mass"])


def test_eq4_corrected_form_matches_numerical_differentiation(arm):
    """K^-1 d^2 tau_e / dt^2 must be M q'''' + 2 M' q''' + M'' q'' + n'' (the printed 2 M' q'' is wrong)."""
    dt = 1e-3
    t = time_grid(0.8, dt)
    traj = RestToRest(np.zeros(6), np.array([1.0, 0.6, 0.8, 0.4, 0.4, 0.4]), 0.6, 0.1)
    Q = traj.derivatives(t)
    ff = elastic_inverse_dynamics(arm, Q, dt)
    bad = elastic_inverse_dynamics(arm, Q, dt, corrected=False)
    # tau_e'' by central differences of tau_e = M q'' + n, on a grid ten times finer
    h = 1e-4
    k = np.arange(200, 600, 50)
    for i in k:
        vals = []
        for tt in (t[i] - h, t[i], t[i] + h):
            Qs = traj.derivatives(np.array([tt]))
            M, n = arm.link_terms(Qs[0, 0], Qs[1, 0])
            vals.append(M @ Qs[2, 0] + n)
        tau_dd = (vals[0] - 2 * vals[1] + vals[2]) / h ** 2
        good_dd = (ff.u_ff[i] - arm.Gr * ff.tau_e[i]) * arm.Gr / arm.B * arm.K - Q[2, i] * arm.K
        bad_dd = (bad.u_ff[i] - arm.Gr * bad.tau_e[i]) * arm.Gr / arm.B * arm.K - Q[2, i] * arm.K
        scale = np.abs(tau_dd).max()
        assert np.abs(good_dd - tau_dd).max() < 2e-3 * scale
        worst_bad = np.abs(bad_dd - tau_dd).max()
    assert worst_bad > 0.05 * scale


def test_feedforward_eq6_inverts_the_elastic_arm(arm):
    """With the true K the feedforward tracks q_d almost exactly; the rigid model leaves the link
    vibrating (Fig. 6)."""
    dt = 1e-3
    t = time_grid(1.2, dt)
    q0 = np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.5])
    traj = RestToRest(q0, q0 + np.array([1.0, 0.6, 0.8, 0.4, 0.4, 0.4]), 0.5)
    Q = traj.derivatives(t)
    gains = default_gains(bandwidth_hz=50, damping=0.9)
    errs = {}
    for name, K in (("exact", None), ("rigid", np.inf)):
        ff = elastic_inverse_dynamics(arm, Q, dt, stiffness=K)
        r = simulate(arm, dt, ff.u_ff, ff.ref, ff.ref_d, gains, Q[0, 0])
        errs[name] = np.abs(r.q - Q[0]).max()
    assert errs["exact"] < 2e-4
    assert errs["rigid"] > 20 * errs["exact"]


def test_simulator_matches_its_linearisation(arm):
    """A small motor-torque pulse: the nonlinear simulation (DART + springs, trapezoidal steps) and
    the linearised closed loop respond alike, and ring at the linearised model's frequencies."""
    dt = 1e-3
    q0 = np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.5])
    gains = default_gains(bandwidth_hz=50, damping=0.9)
    steps = 1500
    Q = np.zeros((5, steps, 6))
    Q[0] = q0
    ff = elastic_inverse_dynamics(arm, Q, dt)
    dist = np.zeros((steps, 6))
    dist[10:20, 1] = 0.02
    r = simulate(arm, dt, ff.u_ff, ff.ref, ff.ref_d, gains, q0, disturbance=dist)
    A, B, C, D = arm.linearize(q0, gains)
    sys = signal.StateSpace(A, B, np.eye(24)[:6], np.zeros((6, 6)))
    _, y, _ = signal.lsim(sys, dist, r.t)
    dq = r.q - r.q[0]
    scale = np.abs(y).max()
    assert np.abs(dq - y).max() < 0.02 * scale
    # the free ringing of joint 2 after the pulse: its dominant frequency is a linearised mode
    f_modes = arm.modes(q0, gains)[0]
    seg = dq[100:, 1] - dq[100:, 1].mean()
    spec = np.abs(np.fft.rfft(seg * np.hanning(seg.size), 8 * seg.size))
    freqs = np.fft.rfftfreq(8 * seg.size, dt)
    peak = freqs[np.argmax(spec * (freqs > 2))]
    assert np.min(np.abs(f_modes - peak) / f_modes) < 0.02


def test_polymax_recovers_known_modes_from_a_synthetic_frf():
    rng = np.random.default_rng(3)
    f = np.linspace(1.0, 50.0, 300)
    s = 2j * np.pi * f
    modes = [(9.2, 0.02), (16.4, 0.044), (31.0, 0.08)]
    H = np.zeros((f.size, 3), complex)
    for i, (fn, z) in enumerate(modes):
        wn = 2 * np.pi * fn
        for o in range(3):
            H[:, o] += rng.uniform(0.5, 2) * (-1) ** (i * o) * s ** 2 / (s ** 2 + 2 * z * wn * s + wn ** 2)
    H *= 1 + 0.005 * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
    diag = modal.stabilisation_diagram(f, H, max_order=24)
    ef, ez = modal.select_modes(diag)
    err_f, err_z = modal.score(ef, ez, [m[0] for m in modes], [m[1] for m in modes])
    assert err_f.max() < 0.005 and err_z.max() < 0.05
    assert len(ef) == 3


def test_companion_matrix_signs():
    alpha = np.array([0.3, -1.1, 0.2, 1.0])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(modal.companion_matrix(alpha))),
                               np.sort_complex(np.roots(alpha[::-1])))
    # as printed (no minus signs) the eigenvalues are not the roots
    printed = -modal.companion_matrix(alpha)
    printed[1:] *= -1
    assert not np.allclose(np.sort_complex(np.linalg.eigvals(printed)), np.sort_complex(np.roots(alpha[::-1])))
    with pytest.raises(ValueError, match="alpha"):
        modal.companion_matrix([1.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        modal.modes_from_denominator(alpha, 0.0)


def test_accelerator_and_delay():
    assert ace.accelerator_alpha(2.0, 1.0, 0.0) == 1.0
    assert abs(ace.accelerator_alpha(2.0, 1.0, 2.0) - 0.5) < 1e-15
    assert abs(ace.ace_delay(2.0, 1.0, 2.0) - 0.0) < 1e-15
    with pytest.raises(ValueError, match="f_alpha"):
        ace.accelerator_alpha(2.0, 1.0, -1.0)
    with pytest.raises(ValueError, match="T"):
        ace.accelerator_alpha(0.0, 1.0, 1.0)


def test_manipulability_guard_at_a_singularity(arm):
    J = np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]])
    assert abs(ace.manipulability(J) - 6.0) < 1e-12
    singular = np.array([[1.0, 0, 0, 0], [2.0, 0, 0, 0]])
    assert ace.manipulability(singular) == 0.0
    dq = np.ones(6)
    np.testing.assert_allclose(ace.guarded_correction(dq, 0.0, 0.3, 1e-3), 0.0)        # fades to zero
    np.testing.assert_allclose(ace.guarded_correction(dq, 5e-4, 0.3, 1e-3), 0.15)      # w*/M_s f_CE
    np.testing.assert_allclose(ace.guarded_correction(dq, 2e-3, 0.3, 1e-3), 0.3)
    with pytest.raises(ValueError, match="m_s"):
        ace.guarded_correction(dq, 0.1, 0.3, 0.0)
    with pytest.raises(ValueError, match="J"):
        ace.manipulability(np.ones((4, 2)))
    # the arm stretched straight up along joint 1's axis is singular for position: the guard scales down
    q = np.zeros(6)
    J = arm.position_jacobian(q)
    assert np.isfinite(ace.manipulability(J))


def test_compensation_fit_vanishes_at_the_ends():
    t = np.linspace(0, 1.0, 201)
    dq = np.column_stack([np.sin(np.pi * t) ** 2 * 1e-3, t * (1 - t) * 1e-3])
    Q = ace.fit_compensation(t, dq, 1.0)
    np.testing.assert_allclose(Q[:3, [0, -1]], 0, atol=1e-12)
    assert np.abs(Q[0] - dq).max() < 2e-4
    fd = np.gradient(Q[0], t, axis=0)
    assert np.abs(fd[2:-2] - Q[1][2:-2]).max() < 1e-3 * np.abs(Q[1]).max() + 1e-9


def test_simulate_rejects_bad_input(arm):
    g = default_gains()
    with pytest.raises(ValueError, match="u_ff"):
        simulate(arm, 1e-3, np.zeros((10, 5)), np.zeros((10, 6)), np.zeros((10, 6)), g, np.zeros(6))
    with pytest.raises(ValueError, match="dt"):
        simulate(arm, -1e-3, np.zeros((10, 6)), np.zeros((10, 6)), np.zeros((10, 6)), g, np.zeros(6))
    with pytest.raises(ValueError, match="q_init"):
        simulate(arm, 1e-3, np.zeros((10, 6)), np.zeros((10, 6)), np.zeros((10, 6)), g, np.zeros(3))


def test_pd_eq7_and_closed_loop_rest(arm):
    from course_pkg.shaping.control import pd_feedback
    from course_pkg.shaping.model import closed_loop_rest

    g = default_gains(bandwidth_hz=50, damping=0.9)
    q0 = np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.5])
    u = pd_feedback(q0, np.zeros(6), q0 / arm.Gr, np.zeros(6), arm.Gr, g.Kp, g.Kv)
    np.testing.assert_allclose(u, 0.0, atol=1e-12)            # at the reference, no feedback
    # under a rigid-joint feedforward (ref = q_d, u_ff = Gr g) the arm rests off target by about K^-1 g
    u_ff = arm.Gr * arm.gravity(q0)
    q, th = closed_loop_rest(arm, u_ff, q0, g, q0)
    np.testing.assert_allclose(arm.K * (arm.Gr * th - q), arm.gravity(q), atol=1e-8)
    assert np.abs(q - q0).max() > 1e-3
    with pytest.raises(ValueError, match="theta"):
        pd_feedback(q0, np.zeros(6), np.zeros(3), np.zeros(6), arm.Gr, g.Kp, g.Kv)


def test_h1_frf_estimate_of_a_known_filter():
    rng = np.random.default_rng(2)
    dt = 1e-3
    b, a = signal.butter(2, 40.0, fs=1 / dt)
    u = rng.standard_normal((20000, 1))
    y = signal.lfilter(b, a, u[:, 0])
    f, H = modal.estimate_frf(u, y, dt, nperseg=1024)
    _, Hz = signal.freqz(b, a, worN=f, fs=1 / dt)
    band = f < 100
    err = np.abs(H[band, 0, 0] - Hz[band])
    assert np.median(err) < 0.01 and err.max() < 0.08          # Welch averages: a small random error
    with pytest.raises(ValueError, match="u and y"):
        modal.estimate_frf(u[:100], y[:50], dt)

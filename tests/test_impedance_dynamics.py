"""§II-A of paper 1: the analytic model (errata fixed) against DART, the URDF against φ."""

import numpy as np
import pytest

from course_pkg.impedance import _fast, device
from course_pkg.impedance import dynamics as D
from course_pkg.paths import model_path


@pytest.fixture(scope="module")
def plant():
    return device.make_plant()[1]


def _states(n=25, seed=1):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, 2), rng.uniform(-4, 4, 2)) for _ in range(n)]


def test_model_files_are_generated_from_phi():
    assert model_path("impedance_arm.urdf").read_text() == device.urdf_text()
    assert model_path("impedance_arm.json").read_text() == device.json_text()
    np.testing.assert_allclose(D.phi_from_parameters(D.DEVICE), D.PHI_PAPER, rtol=1e-12)


def test_urdf_masses_and_reach(plant):
    assert plant.getNumDofs() == 2
    assert plant.getBodyNode("upper_arm").getMass() == pytest.approx(D.DEVICE.m1, rel=1e-8)
    assert plant.getBodyNode("forearm").getMass() == pytest.approx(D.DEVICE.m2, rel=1e-8)
    for target in [(0.45, 0.4), (0.2, 0.4), (0.2, 0.2), (0.2, 0.7)]:
        assert D.is_reachable(target)


def test_mass_matrix_matches_dart(plant):
    for t, w in _states():
        M, _, _ = device.dart_dynamics(plant, t, w)
        np.testing.assert_allclose(D.mass_matrix(t), M, atol=1e-7)


def test_coriolis_corrected_H_matches_dart(plant):
    """Erratum: H11 (printed 'M11') = -2 h θ̇2, H21 = h θ̇1 (of the two printed), H22 = 0."""
    for t, w in _states():
        _, C, _ = device.dart_dynamics(plant, t, w)
        np.testing.assert_allclose(D.coriolis_matrix(t, w) @ w, C, atol=1e-7)


def test_printed_H21_with_theta2_dot_is_wrong(plant):
    t, w = np.array([0.3, 1.0]), np.array([1.5, -0.7])
    _, C, _ = device.dart_dynamics(plant, t, w)
    h = D.PHI_PAPER[2] * np.sin(t[1])
    H_printed = np.array([[-2 * h * w[1], -h * w[1]], [h * w[1], 0.0]])
    assert abs((H_printed @ w)[1] - C[1]) > 0.1


def test_gravity_matches_dart_with_x_down(plant):
    for t, w in _states():
        _, _, G = device.dart_dynamics(plant, t, w)
        np.testing.assert_allclose(D.gravity_vector(t), G, atol=1e-6)


def test_kinematics_match_dart(plant):
    for t, _ in _states(10):
        plant.setPositions(t)
        np.testing.assert_allclose(D.forward_kinematics(t), device.handle_position(plant), atol=1e-9)
        J = np.array(plant.getBodyNode("forearm").getLinearJacobian(device.handle_offset()))[:2]
        np.testing.assert_allclose(D.jacobian(t), J, atol=1e-9)


def test_inverse_kinematics_round_trip_and_unreachable():
    rng = np.random.default_rng(3)
    for _ in range(20):
        t = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.05, 3.0)])
        p = D.forward_kinematics(t)
        np.testing.assert_allclose(D.forward_kinematics(D.inverse_kinematics(p)), p, atol=1e-9)
        assert D.inverse_kinematics(p)[1] >= 0
    with pytest.raises(ValueError, match="unreachable"):
        D.inverse_kinematics([0.9, 0.1])
    with pytest.raises(ValueError, match="unreachable"):
        D.inverse_kinematics([0.01, 0.0])


def test_free_motion_follows_the_model(plant):
    """DART's acceleration under a torque equals M⁻¹(τ - Hθ̇ - G) of the analytic model."""
    world, sk = device.make_plant()
    t, w, tau = np.array([0.4, 0.9]), np.array([0.5, -1.0]), np.array([2.0, -1.0])
    sk.setPositions(t)
    sk.setVelocities(w)
    sk.setForces(tau)
    world.step()
    acc = (sk.getVelocities() - w) / 1e-3
    expected = np.linalg.solve(D.mass_matrix(t), tau - D.coriolis_matrix(t, w) @ w - D.gravity_vector(t))
    np.testing.assert_allclose(acc, expected, rtol=1e-6, atol=1e-6)


def test_fast_kernels_agree():
    for t, w in _states(10):
        m11, m12, m22 = _fast.mass(t[1], tuple(D.PHI_PAPER))
        np.testing.assert_allclose([[m11, m12], [m12, m22]], D.mass_matrix(t), rtol=1e-14)
        n = _fast.bias(*t, *w, tuple(D.PHI_PAPER))
        np.testing.assert_allclose(n, D.inverse_dynamics(t, w, [0, 0]), rtol=1e-12)


def test_parameters_from_phi_round_trip_and_infeasible():
    p = D.parameters_from_phi(D.PHI_PAPER, k1=0.2, k2=0.25, l2=0.4)
    np.testing.assert_allclose(D.phi_from_parameters(p), D.PHI_PAPER, rtol=1e-12)
    with pytest.raises(ValueError, match="I1"):
        D.parameters_from_phi(D.PHI_PAPER, k1=0.4, k2=0.3, l2=0.45)
    with pytest.raises(ValueError, match="k2"):
        D.parameters_from_phi(D.PHI_PAPER, k1=0.2, k2=-0.3, l2=0.45)


@pytest.mark.parametrize("call", [
    lambda: D.mass_matrix([0.1, np.nan]),
    lambda: D.mass_matrix([0.1, 0.2, 0.3]),
    lambda: D.check_phi(np.r_[D.PHI_PAPER[:2], 1.0, D.PHI_PAPER[3:]]),
    lambda: D.check_phi(np.r_[D.PHI_PAPER[:5], -1.0, D.PHI_PAPER[6:]]),
    lambda: D.forward_kinematics([0.1, 0.2], l1=0.0),
    lambda: D.inverse_kinematics([0.3, 0.3], elbow=0),
])
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()


def test_device_scene_animates_force_arrow():
    from course_pkg.impedance import scenarios as S
    from course_pkg.impedance.view import _arrow_pose, device_scene
    pose, length = _arrow_pose([0.0, 30.0], [0.2, 0.5], 0.01)
    np.testing.assert_allclose(pose[:3, 1], [0, 1, 0], atol=1e-12)     # cylinder axis along +y
    np.testing.assert_allclose(pose[:2, 3], [0.2, 0.5 + 0.15])        # centred half-way along the arrow
    assert length == pytest.approx(0.3)
    pose, _ = _arrow_pose([10.0, 0.0], [0.2, 0.5], 0.01)
    np.testing.assert_allclose(pose[:3, 1], [1, 0, 0], atol=1e-12)
    world, arm = device.make_plant()
    log = S.shoulder(T=0.3)
    scene = device_scene(arm, log, fps=20, x0=(0.2, 0.2), mode="inline")
    html = scene.html(300)
    assert "course-meshcat" in html and len(scene._window.commands) > 5
    with pytest.raises(ValueError):
        device_scene(arm, log, fps=0)

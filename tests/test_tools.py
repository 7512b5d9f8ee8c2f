"""The tools chapter's references against DART's own kinematics of models/two_link_arm.urdf."""

import numpy as np
import pytest

import dartpy as dart
from course_pkg.dartsim import load_skeleton, make_world
from course_pkg.paths import model_path
from course_pkg.tools import L1, L2, two_link_forward_kinematics, two_link_jacobian


@pytest.fixture(scope="module")
def arm():
    return load_skeleton("two_link_arm.urdf")


def test_fixed_base_has_only_the_two_joints(arm):
    assert arm.getNumDofs() == 2
    free = load_skeleton("two_link_arm.urdf", fixed_base=False)
    assert free.getNumDofs() == 8  # the loader's FREE root joint adds six


def test_forward_kinematics_matches_dart(arm):
    rng = np.random.default_rng(3)
    for theta in rng.uniform(-np.pi, np.pi, size=(20, 2)):
        arm.setPositions(theta)
        hand = arm.getBodyNode("hand").getWorldTransform().translation()
        np.testing.assert_allclose(two_link_forward_kinematics(theta, L1, L2), hand[:2], atol=1e-12)
        assert abs(hand[2]) < 1e-12


def test_jacobian_matches_dart(arm):
    rng = np.random.default_rng(4)
    for theta in rng.uniform(-np.pi, np.pi, size=(20, 2)):
        arm.setPositions(theta)
        J = arm.getBodyNode("hand").getLinearJacobian(dart.dynamics.Frame.World())
        np.testing.assert_allclose(two_link_jacobian(theta, L1, L2), J[:2], atol=1e-12)


def test_jacobian_is_the_derivative_of_forward_kinematics():
    theta, h = np.array([0.4, -1.1]), 1e-6
    numeric = np.column_stack([(two_link_forward_kinematics(theta + h * e, 0.3, 0.7)
                                - two_link_forward_kinematics(theta - h * e, 0.3, 0.7)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(two_link_jacobian(theta, 0.3, 0.7), numeric, atol=1e-8)


def test_simulation_conserves_energy_roughly(arm):
    world = make_world(arm, gravity=(0, -9.81, 0), time_step=1e-3)
    arm.setPositions([0.2, 0.0]); arm.setVelocities([0.0, 0.0])
    e0 = arm.computeKineticEnergy() + arm.computePotentialEnergy()
    for _ in range(1000):
        world.step()
    e1 = arm.computeKineticEnergy() + arm.computePotentialEnergy()
    assert abs(e1 - e0) < 0.1
    assert np.linalg.norm(arm.getVelocities()) > 1.0  # it did swing


def test_bad_input():
    with pytest.raises(ValueError, match="l1 must be positive"):
        two_link_forward_kinematics([0, 0], 0.0, 1.0)
    with pytest.raises(ValueError, match=r"theta must have shape \(2,\)"):
        two_link_jacobian([0, 0, 0], 1.0, 1.0)
    with pytest.raises(ValueError, match="is not a model file"):
        model_path("no_such.urdf")
    with pytest.raises(ValueError, match="inside the models folder"):
        model_path("../README.md")
    with pytest.raises(ValueError, match="time_step must be positive"):
        make_world(load_skeleton("two_link_arm.urdf"), time_step=0)


def test_dart_mass_matrix_and_gravity_of_the_urdf_are_the_two_rods():
    """The DART page's claim: DART's mass matrix and gravity forces of models/two_link_arm.urdf are
    those of the two uniform rods (a link without an inertial block would weigh 1 kg in DART)."""
    import numpy as np

    from course_pkg.dartsim import load_skeleton, make_world

    arm = load_skeleton("two_link_arm.urdf")
    make_world(arm, gravity=(0.0, -9.81, 0.0), time_step=1e-3)
    m1, m2, l1, l2 = 2.0, 1.0, 0.5, 0.4
    r1, r2, i1, i2 = l1 / 2, l2 / 2, m1 * l1**2 / 12, m2 * l2**2 / 12
    for theta in np.random.default_rng(3).uniform(-np.pi, np.pi, size=(5, 2)):
        arm.setPositions(theta)
        arm.setVelocities([0.0, 0.0])
        c2 = np.cos(theta[1])
        m12 = i2 + m2 * (r2**2 + l1 * r2 * c2)
        mass = np.array([[i1 + i2 + m1 * r1**2 + m2 * (l1**2 + r2**2 + 2 * l1 * r2 * c2), m12], [m12, i2 + m2 * r2**2]])
        np.testing.assert_allclose(arm.getMassMatrix(), mass, atol=1e-6)
        g1 = 9.81 * ((m1 * r1 + m2 * l1) * np.cos(theta[0]) + m2 * r2 * np.cos(theta.sum()))
        g2 = 9.81 * m2 * r2 * np.cos(theta.sum())
        np.testing.assert_allclose(arm.getGravityForces(), [g1, g2], atol=1e-6)

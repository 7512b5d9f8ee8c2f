"""DLS IK: the step against its least-squares twin, DART's Jacobian against finite differences,
convergence to <= 1 mm on reachable targets, and clear failures."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from course_pkg.vision import bracket, ik, robot, scenes


@pytest.fixture(scope="module")
def skel():
    return robot.load_robot()


def test_dls_step_equals_damped_least_squares_twin():
    rng = np.random.default_rng(1)
    for m, n in [(6, 7), (3, 7), (6, 4)]:
        J = rng.normal(size=(m, n))
        e = rng.normal(size=m)
        for lam in (0.0, 0.05, 1.0):
            if lam == 0.0 and m > n:
                continue
            np.testing.assert_allclose(ik.dls_step(J, e, lam), ik.dls_step_lstsq(J, e, lam), atol=1e-10)


def test_dls_step_is_bounded_at_a_singularity():
    J = np.array([[1.0, 0.0], [0.0, 1e-9]])  # the second direction nearly lost
    dq = ik.dls_step(J, np.array([0.0, 1.0]), 0.05)
    assert np.linalg.norm(dq) < 1e-3  # the pseudo-inverse would return 1e9
    with pytest.raises(ValueError, match="damping"):
        ik.dls_step(np.zeros((6, 7)), np.ones(6), 0.0)


@pytest.mark.parametrize("kwargs, name", [
    (dict(J=np.ones((6, 7)), error=np.ones(5), damping=0.1), "error"),
    (dict(J=np.ones((6, 7)), error=np.ones(6), damping=-0.1), "damping"),
    (dict(J=np.ones(6), error=np.ones(6), damping=0.1), "J"),
    (dict(J=np.ones((6, 7)), error=[np.nan] * 6, damping=0.1), "error"),
])
def test_dls_step_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ik.dls_step(**kwargs)


def test_rotation_error_matches_scipy():
    for k in range(300):
        A = Rotation.random(random_state=k).as_matrix()
        B = Rotation.random(random_state=1000 + k).as_matrix()
        if k % 3 == 1:  # near 180 degrees, where the trace formula loses the axis
            B = Rotation.from_rotvec([0, 0, np.pi * (1 - 1e-7)]).as_matrix().T @ A
        if k % 3 == 2:
            B = A
        np.testing.assert_allclose(ik.rotation_error(A, B), Rotation.from_matrix(A @ B.T).as_rotvec(), atol=1e-9)


def test_dart_jacobian_matches_finite_differences(skel):
    rng = np.random.default_rng(2)
    q0 = robot.home_positions(skel)
    q0[robot.arm_dofs(skel, "left")] += rng.normal(0, 0.3, 7)
    dofs = [robot.dof_index(skel, robot.WAIST_JOINT)] + robot.arm_dofs(skel, "left")
    skel.setPositions(q0)
    J = ik.jacobian(skel, "left_tcp", dofs)
    T0 = robot.tcp_pose(skel, "left")
    h = 1e-6
    J_fd = np.zeros_like(J)
    for col, d in enumerate(dofs):
        q = q0.copy()
        q[d] += h
        skel.setPositions(q)
        T = robot.tcp_pose(skel, "left")
        J_fd[:3, col] = ik.rotation_error(T[:3, :3], T0[:3, :3]) / h
        J_fd[3:, col] = (T[:3, 3] - T0[:3, 3]) / h
    np.testing.assert_allclose(J, J_fd, atol=1e-5)
    # a DOF the TCP does not depend on (the other arm) has a zero column
    assert np.all(ik.jacobian(skel, "left_tcp", robot.arm_dofs(skel, "right")) == 0)


def _targets(n, seed):
    """Grasp poses on the tabs of seeded bracket poses (the scenes' range), both arms."""
    out = []
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        T = scenes.random_bracket_pose(rng)
        h = bracket.transform_points(T, bracket.HOLDING_POINTS_BRACKET)
        h = h[np.argsort(-h[:, 1])]
        for side, p in zip(robot.SIDES, h):
            out.append((side, ik.grasp_pose(p + [0, 0, rng.uniform(0, 0.1)], T[:3, 0])))
    return out


def test_solve_reaches_reachable_targets_within_1_mm(skel):
    worst, iters = 0.0, []
    for side, T in _targets(15, seed=3):
        q0 = robot.home_positions(skel)
        res = ik.solve(skel, f"{side}_tcp", T, robot.arm_dofs(skel, side), q0=q0)
        assert res.converged, (side, T[:3, 3], res)
        worst = max(worst, res.position_error)
        iters.append(res.iterations)
        # only the arm's DOFs moved
        other = np.setdiff1d(np.arange(skel.getNumDofs()), robot.arm_dofs(skel, side))
        np.testing.assert_array_equal(res.q[other], q0[other])
        np.testing.assert_allclose(robot.tcp_pose(skel, side), T, atol=2e-3)
    assert worst <= 1e-3
    assert max(iters) <= 12  # the page says "a few iterations" from the bent home pose


def test_from_the_straight_arm_it_does_not_converge(skel):
    res = ik.solve(skel, "left_tcp", ik.nominal_grasp_target("left"), robot.arm_dofs(skel, "left"),
                   q0=np.zeros(skel.getNumDofs()), max_iterations=100)
    assert not res.converged and res.position_error > 0.1  # pickup.md: "0.3 m from the target"
    elbow = robot.dof_index(skel, "left_elbow")
    assert res.q[elbow] == pytest.approx(skel.getPositionUpperLimits()[elbow])  # stuck on its limit
    assert res.history.shape == (101, 2)
    home = ik.solve(skel, "left_tcp", ik.nominal_grasp_target("left"), robot.arm_dofs(skel, "left"),
                    q0=robot.home_positions(skel), max_iterations=100)
    assert home.converged and home.iterations < 10


def test_unreachable_target_reports_failure(skel):
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.5, 0.0]
    res = ik.solve(skel, "left_tcp", T, robot.arm_dofs(skel, "left"), q0=robot.home_positions(skel),
                   max_iterations=50)
    assert not res.converged and res.position_error > 1.0


def test_solve_bad_input(skel):
    dofs = robot.arm_dofs(skel, "left")
    bad = np.eye(4)
    bad[:3, :3] *= 2
    with pytest.raises(ValueError, match="T_target"):
        ik.solve(skel, "left_tcp", bad, dofs)
    with pytest.raises(ValueError, match="T_target"):
        ik.solve(skel, "left_tcp", np.full((4, 4), np.nan), dofs)
    with pytest.raises(ValueError, match="dofs"):
        ik.solve(skel, "left_tcp", np.eye(4), [0, 0])
    with pytest.raises(ValueError, match="dofs"):
        ik.solve(skel, "left_tcp", np.eye(4), [999])
    with pytest.raises(ValueError, match="body_name"):
        ik.solve(skel, "no_tcp", np.eye(4), dofs)
    with pytest.raises(ValueError, match="damping"):
        ik.solve(skel, "left_tcp", np.eye(4), dofs, damping=0)
    with pytest.raises(ValueError, match="closing_axis"):
        ik.grasp_pose([0, 0, 0], [0, 0, 1])


def test_bench_callable_solves_from_home():
    run = ik.bench_ik()
    res = run()
    assert res.converged and res.position_error <= ik.POSITION_TOL
    assert run().iterations == res.iterations  # each call starts again from home

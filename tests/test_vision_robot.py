"""The dual-arm URDF: generated from Table I + stated assumptions, fixed root, camera link = DH chain."""

import math

import numpy as np
import pytest

from course_pkg.paths import model_path
from course_pkg.vision import camera, robot


@pytest.fixture(scope="module")
def skel():
    return robot.load_robot()


def test_committed_models_are_what_the_code_generates():
    assert model_path(robot.URDF_NAME).read_text(encoding="utf-8") == robot.urdf_text()
    assert model_path(robot.JSON_NAME).read_text(encoding="utf-8") == robot.dimensions_json()


def test_every_assumed_dimension_says_where_it_comes_from():
    import json

    data = json.loads(model_path(robot.JSON_NAME).read_text(encoding="utf-8"))
    for name, (value, why) in robot.DIMENSIONS.items():
        assert value > 0 and why.startswith("assumed"), name
    assert [row["joint"] for row in data["from_the_paper"]["table_I_as_used"]] == ["P1", "P2", "P3", "P4", "Image"]
    assert data["from_the_paper"]["theta_h_rad"] == pytest.approx(math.radians(-50))


def test_root_is_fixed_and_dofs_are_the_robots(skel):
    # a FREE root joint would add 6 DOFs (COURSE.md's dartpy gotcha)
    assert skel.getRootJoint().getType() == "WeldJoint"
    assert skel.getNumDofs() == 1 + 1 + 2 * 7 + 2 * 2
    names = [skel.getDof(i).getName() for i in range(skel.getNumDofs())]
    for side in robot.SIDES:
        assert [names[i] for i in robot.arm_dofs(skel, side)] == [f"{side}_{j}" for j in robot.ARM_JOINTS]


def test_fingers_are_independent_joints_not_mimic(skel):
    import dartpy as dart

    assert "<mimic" not in robot.urdf_text()
    for side in robot.SIDES:
        for f in robot.FINGER_JOINTS:
            joint = skel.getJoint(f"{side}_{f}")
            assert joint.getType() == "PrismaticJoint"
            assert joint.getActuatorType() != dart.dynamics.ActuatorType.MIMIC


@pytest.mark.parametrize("waist", [0.0, 0.4, -0.9, 1.3])
@pytest.mark.parametrize("theta_h", [camera.THETA_H, 0.0, math.radians(-80)])
def test_camera_link_is_the_table_i_chain(skel, waist, theta_h):
    robot.set_waist_and_tilt(skel, waist, theta_h)
    np.testing.assert_allclose(robot.camera_link_pose(skel), camera.camera_pose(waist, theta_h), atol=1e-12)


def test_camera_link_moves_with_the_waist(skel):
    # a camera link fixed to the base instead of the torso would pass at waist 0 only
    robot.set_waist_and_tilt(skel, 0.0)
    T0 = robot.camera_link_pose(skel)
    robot.set_waist_and_tilt(skel, 0.5)
    assert np.linalg.norm(robot.camera_link_pose(skel)[:3, 3] - T0[:3, 3]) > 0.01


def test_home_pose_hands_down_above_the_table_in_front(skel):
    from course_pkg.vision import bracket

    skel.setPositions(robot.home_positions(skel))
    for side, sign in zip(robot.SIDES, (1, -1)):
        T = robot.tcp_pose(skel, side)
        np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-9)  # fingers point down
        assert T[0, 3] == pytest.approx(0.52, abs=0.005) and sign * T[1, 3] > 0.15
        assert T[2, 3] - bracket.TABLE_TOP_Z == pytest.approx(0.16, abs=0.005)  # robot.md says so
    # the mirror: the right hand is the left one reflected in the x-z plane
    left, right = robot.tcp_pose(skel, "left")[:3, 3], robot.tcp_pose(skel, "right")[:3, 3]
    np.testing.assert_allclose(right, left * [1, -1, 1], atol=1e-12)


def test_home_elbow_is_bent(skel):
    q = robot.home_positions(skel)
    for side in robot.SIDES:
        assert abs(q[robot.dof_index(skel, f"{side}_elbow")]) > 0.5


def test_bad_input(skel):
    with pytest.raises(ValueError, match="side"):
        robot.arm_dofs(skel, "middle")
    with pytest.raises(ValueError, match="waist_angle"):
        robot.home_positions(skel, waist_angle=float("nan"))
    with pytest.raises(ValueError, match="joint_name"):
        robot.dof_index(skel, "no_such_joint")
    with pytest.raises(ValueError, match="q"):
        robot.tcp_positions(skel, np.zeros(3))

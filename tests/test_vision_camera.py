"""The head camera: deprojection, the Table I chain (erratum: α of P4 and Image), eq. (23)."""

import math

import numpy as np
import pytest

from course_pkg.vision import camera


def test_deproject_inverts_project():
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.2, 0.2, 50), rng.uniform(0.3, 2.0, 50)])
    px = camera.project(pts)
    np.testing.assert_allclose(camera.deproject(px, pts[:, 2], camera.K), pts, atol=1e-12)


def test_deproject_principal_point_is_on_axis():
    cx, cy = camera.K[0, 2], camera.K[1, 2]
    np.testing.assert_allclose(camera.deproject([[cx, cy]], [0.7]), [[0, 0, 0.7]], atol=1e-15)
    # one focal length to the right at depth z is z to the right (45 degrees)
    np.testing.assert_allclose(camera.deproject([[cx + camera.K[0, 0], cy]], [0.7]), [[0.7, 0, 0.7]])


@pytest.mark.parametrize("kwargs, name", [
    (dict(pixels=[[1, 2]], depth_m=[np.nan]), "depth_m"),
    (dict(pixels=[[1, 2]], depth_m=[0.0]), "depth_m"),
    (dict(pixels=[[1, 2]], depth_m=[1.0], K=np.zeros((3, 3))), "K"),
    (dict(pixels=[[1, 2]], depth_m=[1.0], K=[[1, 0, 0], [0, 1, 0], [0, 0, 0]]), "K"),
    (dict(pixels=[1, 2], depth_m=[1.0]), "pixels"),
    (dict(pixels=[[1, 2], [3, 4]], depth_m=[1.0]), "depth_m"),
])
def test_deproject_bad_input_names_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        camera.deproject(**kwargs)


def test_camera_axes_look_forward_and_down_fifty_degrees():
    """Independent of the DH algebra: the geometry the paper describes (a camera on the head,
    tilted down by |θh| = 50°, image x to the robot's right) fixes the three axes."""
    T = camera.camera_pose(0.0)
    t = math.radians(50)
    np.testing.assert_allclose(T[:3, 2], [math.cos(t), 0, -math.sin(t)], atol=1e-12)  # optical axis
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-12)  # image right = robot's right
    np.testing.assert_allclose(T[:3, 1], np.cross(T[:3, 2], T[:3, 0]), atol=1e-12)  # right-handed
    # the optical centre: up LH1, forward LH2, then LH3 along the optical axis
    np.testing.assert_allclose(T[:3, 3], [camera.LH2 + camera.LH3 * math.cos(t), 0,
                                          camera.LH1 - camera.LH3 * math.sin(t)], atol=1e-12)


def test_table_i_printed_alpha_looks_backwards():
    """Erratum: Table I's α = +90° for P4 and Image puts the optical axis backwards and up."""
    T_printed = camera.head_chain(table=camera.TABLE_I_AS_PRINTED)
    t = math.radians(50)
    forward_down = np.array([math.cos(t), 0, -math.sin(t)])
    assert T_printed[:3, 2] @ forward_down < -0.99  # looks into the head
    assert camera.head_chain()[:3, 2] @ forward_down > 0.999999


def test_eq22_printed_matrices_are_the_corrected_rows():
    """The P3, P4 and Image matrices printed in eq. (22) equal our corrected DH rows."""
    th = camera.THETA_H
    c, s = math.cos(th), math.sin(th)
    rows = {r[0]: r for r in camera.TABLE_I}
    A = lambda name, extra=0.0: camera.dh_transform(rows[name][1] + extra, *rows[name][2:5])
    np.testing.assert_allclose(A("P3")[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(A("P4", th)[0], [c, 0, -s, camera.LH3 * c], atol=1e-15)
    np.testing.assert_allclose(A("Image")[:3, :3], [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-15)


def test_waist_turns_the_camera_about_z():
    w = math.radians(30)
    T0, T1 = camera.camera_pose(0.0), camera.camera_pose(w)
    Rz = camera.rot_z(w)
    np.testing.assert_allclose(T1, Rz @ T0, atol=1e-15)


def test_camera_to_robot_round_trip_and_eq23_full_vector():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 1, (20, 3))
    back = camera.robot_to_camera(camera.camera_to_robot(pts, 0.3), 0.3)
    np.testing.assert_allclose(back, pts, atol=1e-12)
    # eq. (23) as printed feeds [x_cam, x_cam, 1]: it loses y and z, so it cannot equal this
    p = np.array([[0.05, -0.02, 0.7]])
    printed = camera.camera_pose(0.0)[:3, :3] @ [p[0, 0], p[0, 0], 1.0] + camera.camera_pose(0.0)[:3, 3]
    assert np.linalg.norm(printed - camera.camera_to_robot(p, 0.0)[0]) > 0.1


def test_table_point_seen_where_the_pinhole_says():
    """A point on the table below the head: through robot_to_camera and project it lands where a
    ray cast from the optical centre through that pixel meets the table (an independent path)."""
    T = camera.camera_pose(0.0)
    p_robot = np.array([[0.48, 0.07, -0.2]])
    uv = camera.project(camera.robot_to_camera(p_robot, 0.0))
    ray_cam = np.linalg.solve(camera.K, [uv[0, 0], uv[0, 1], 1.0])
    ray = T[:3, :3] @ ray_cam
    s = (-0.2 - T[2, 3]) / ray[2]
    np.testing.assert_allclose(T[:3, 3] + s * ray, p_robot[0], atol=1e-12)

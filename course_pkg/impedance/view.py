"""The chapter's 3D view of the device (meshcat, through :class:`course_pkg.viz.Scene3D`).

The device frame is turned so that the paper's +x (gravity) points down the screen, and shifted
so that the workspace sits in front of the camera. During an exercise the user's force at the
handle is a red arrow (``arrow_scale`` m per N), and the impedance's rest point x0 a green ball.
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.validation import as_float_array, positive

#: Device frame in meshcat's world (z up): x_device → -z, y_device → y, z_device → x, shifted.
DEVICE_POSE = np.array([[0, 0, 1, 0], [0, 1, 0, -0.25], [-1, 0, 0, 0.35], [0, 0, 0, 1.0]])
CAMERA_EYE = (1.25, 0.2, 0.1)


def _arrow_pose(force, point, scale):
    f = as_float_array("force", force, (2,))
    mag = math.hypot(f[0], f[1])
    length = max(mag * scale, 1e-4)
    ux, uy = (f / mag) if mag > 1e-9 else (1.0, 0.0)
    a = math.atan2(-ux, uy)                   # turns the cylinder's y axis onto the force
    T = np.eye(4)
    T[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    T[:3, 3] = [point[0] + ux * length / 2, point[1] + uy * length / 2, 0.04]
    return T, length


def device_scene(skeleton, log=None, *, fps: float = 20.0, arrow_scale: float = 0.01, x0=None, mode=None):
    """A :class:`~course_pkg.viz.Scene3D` of the device ``skeleton``; with a simulation ``log``
    (from :mod:`~course_pkg.impedance.simulator`), the animated exercise with the force arrow.

    x0 : a fixed rest point (m, shape (2,)) to mark, or None.
    """
    import meshcat.geometry as mg

    from course_pkg.viz import Scene3D

    rate = positive("fps", fps)
    scale = positive("arrow_scale", arrow_scale)
    scene = Scene3D(mode)
    scene.vis["/Grid"].set_property("visible", False)
    scene.vis["/Axes"].set_property("visible", False)
    scene.vis["device"].set_transform(DEVICE_POSE)
    scene.add_skeleton(skeleton, prefix="device/arm")
    if x0 is not None:
        c = as_float_array("x0", x0, (2,))
        scene.vis["device/x0"].set_object(mg.Sphere(0.02), mg.MeshLambertMaterial(color=0x22AA22))
        scene.vis["device/x0"].set_transform(np.array([[1, 0, 0, c[0]], [0, 1, 0, c[1]], [0, 0, 1, 0.04], [0, 0, 0, 1.0]]))
    if log is not None:
        dt = float(log.t[1] - log.t[0])
        step = max(1, int(round(1.0 / (rate * dt))))
        frames, forces, handles = log.theta[::step], log.F[::step], log.p[::step]
        scene.vis["device/force"].set_object(mg.Cylinder(1.0, 0.008), mg.MeshLambertMaterial(color=0xDD2222))

        def arrow(frame, k):
            # meshcat's animation tracks keep position and rotation only: the length is a scale track
            pose, length = _arrow_pose(forces[k], handles[k], scale)
            frame["device/force"].set_transform(pose)
            frame["device/force"].set_property("scale", "vector3", [1.0, length, 1.0])

        scene.animate_skeleton(skeleton, frames, fps=rate, prefix="device/arm", extra=arrow)
    scene.set_camera(eye=CAMERA_EYE)
    return scene

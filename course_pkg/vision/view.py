"""The pick-up in 3D (meshcat through :class:`course_pkg.viz.Scene3D`): both arms, the bracket, the
table, the head camera's frame and frustum, the detected marks and the holding points used.

Everything is drawn under one root whose transform centres the work space on the viewer's target
(meshcat's camera looks at the origin): the shoulders, the table and the lifted grippers all stay
in view.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array
from course_pkg.vision import bracket as br
from course_pkg.vision import camera, pickup, robot

ROOT = "pickup"
#: Where the work space's centre (m, robot frame) is moved to: the viewer looks at the origin.
CENTRE = np.array([0.3, 0.0, -0.1])


def frustum_corners(waist_angle: float, table_z: float = br.TABLE_TOP_Z) -> tuple[np.ndarray, np.ndarray]:
    """The camera's optical centre (3,) and where the rays through the image's four corners meet
    the table plane ``z = table_z`` (4, 3), m, robot frame (order: top-left, top-right,
    bottom-right, bottom-left of the image)."""
    T = camera.camera_pose(waist_angle)
    w, h = camera.IMAGE_SIZE
    px = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    rays_cam = camera.deproject(px, np.ones(4))
    rays = rays_cam @ T[:3, :3].T
    o = T[:3, 3]
    if np.any(rays[:, 2] >= 0):
        raise ValueError("waist_angle: the image's top corners look above the horizon; no footprint")
    t = (table_z - o[2]) / rays[:, 2]
    return o, o + t[:, None] * rays


def _lines(points_pairs, colour: int):
    import meshcat.geometry as g

    pts = np.asarray(points_pairs, dtype=np.float32).reshape(-1, 3).T
    return g.LineSegments(g.PointsGeometry(pts), g.LineBasicMaterial(color=colour, linewidth=2))


def pickup_scene(result: pickup.PickupResult, marks_robot=None, *, max_frames: int = 90,
                 show_frustum: bool = True):
    """A :class:`course_pkg.viz.Scene3D` of ``result`` (a :func:`course_pkg.vision.pickup.pick_up`
    run with ``record=True``), animated: the robot through ``result.q``, the bracket through
    ``result.bracket_T``. ``marks_robot`` (4, 3): the detected marks (blue dots); the holding points
    used (``result.targets``) are red dots. At most ``max_frames`` frames are kept (evenly spaced).
    """
    import meshcat.geometry as g

    from course_pkg.viz import Scene3D

    if len(result.q) == 0:
        raise ValueError("result has no recorded frames (run pick_up with record=True)")
    skel = pickup._robot_template().clone()
    bracket = pickup.bracket_skeleton()
    table = pickup.table_skeleton()
    scene = Scene3D()
    root = scene.vis[ROOT]
    root.set_transform(np.block([[np.eye(3), -CENTRE[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    skel.setPositions(result.q[0])
    pickup.set_bracket_pose(bracket, result.bracket_T[0])
    scene.add_skeleton(table, prefix=f"{ROOT}/table")
    scene.add_skeleton(bracket, prefix=f"{ROOT}/bracket")
    scene.add_skeleton(skel, prefix=f"{ROOT}/robot")

    # the camera: its frame (x red, y green, z blue = the optical axis) and the frustum to the table
    T_cam = camera.camera_pose(result.waist_angle)
    root["camera_frame"].set_object(g.triad(0.08))
    root["camera_frame"].set_transform(T_cam)
    if show_frustum:
        o, corners = frustum_corners(result.waist_angle)
        edges = [(o, c) for c in corners] + [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
        root["frustum"].set_object(_lines(edges, 0x3377cc))
    if marks_robot is not None:
        marks = as_float_array("marks_robot", marks_robot, (4, 3))
        for i, p in enumerate(marks):
            root[f"detected/mark{i}"].set_object(g.Sphere(0.007), g.MeshLambertMaterial(color=0x1f4fff))
            root[f"detected/mark{i}"].set_transform(_translation(p))
    if result.targets is not None:
        for i, p in enumerate(result.targets):
            root[f"detected/holding{i}"].set_object(g.Sphere(0.006), g.MeshLambertMaterial(color=0xdd2222))
            root[f"detected/holding{i}"].set_transform(_translation(p))

    keep = np.unique(np.linspace(0, len(result.q) - 1, min(max_frames, len(result.q))).round().astype(int))
    dt = np.diff(result.times).mean() if len(result.times) > 1 else 0.05
    fps = float(np.clip(len(result.q) / max(len(keep), 1) / max(dt, 1e-3), 5.0, 60.0))

    def move_bracket(frame, k):
        pickup.set_bracket_pose(bracket, result.bracket_T[keep[k]])
        scene.set_skeleton_pose(bracket, f"{ROOT}/bracket", frame=frame)

    scene.animate_skeleton(skel, result.q[keep], fps=fps, prefix=f"{ROOT}/robot", extra=move_bracket)
    scene.vis["/Grid"].set_property("visible", False)  # the floor grid would cut through the table
    scene.vis["/Axes"].set_property("visible", False)
    scene.set_camera(eye=[0.3, -0.85, 0.38])
    return scene


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def projection_png(result: pickup.PickupResult, path, frame_indices=None, marks_robot=None) -> None:
    """A quick matplotlib look (side and top projections) at the robot's TCPs, shoulders, the
    bracket and the camera frustum at a few frames; written to ``path`` (PNG). For checking the
    3D composition without a browser."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    skel = pickup._robot_template().clone()
    idx = frame_indices if frame_indices is not None else np.linspace(0, len(result.q) - 1, 5).astype(int)
    fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.4))
    o, corners = frustum_corners(result.waist_angle)
    for ax, (a, b), name in zip(axes, [(0, 2), (0, 1)], ["side (x-z)", "top (x-y)"]):
        for c in corners:
            ax.plot([o[a], c[a]], [o[b], c[b]], color="tab:blue", lw=0.8)
        for k in idx:
            skel.setPositions(result.q[k])
            for side in robot.SIDES:
                pts = [skel.getBodyNode(f"{side}_{n}").getWorldTransform().translation()
                       for n in ("shoulder_pitch_link", "elbow_link", "wrist_pitch_link", "tcp")]
                pts = np.array(pts)
                ax.plot(pts[:, a], pts[:, b], "-o", ms=2, color="tab:orange", alpha=0.6)
            hp = br.transform_points(result.bracket_T[k], br.HOLDING_POINTS_BRACKET)
            ax.plot(hp[:, a], hp[:, b], "s", color="grey", ms=4)
        if marks_robot is not None:
            ax.plot(marks_robot[:, a], marks_robot[:, b], ".", color="blue")
        ax.set_title(name)
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

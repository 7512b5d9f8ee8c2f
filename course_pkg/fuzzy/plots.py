"""Figures of the fuzzy chapter that several pages share: the robot's box, the obstacle, and the
animated anti-collision run (HTML, no network needed)."""

from __future__ import annotations

import numpy as np

from course_pkg.fuzzy.anticollision import GOAL, OBSTACLE, AvoidanceRun, body_polygon
from course_pkg.fuzzy.robot import Infrared, RobotParams
from course_pkg.viz.animation import animation_html


def draw_segments(ax, segments, **style):
    """Walls (S, 2, 2) (m) as thick black lines."""
    for a, b in np.asarray(segments, dtype=float):
        ax.plot([a[0], b[0]], [a[1], b[1]], **{"color": "k", "lw": 3, **style})


def avoidance_animation(run: AvoidanceRun, obstacle=OBSTACLE, goal=GOAL, every: int = 3, fps: float = 10.0,
                        size=(8.0, 4.0)) -> str:
    """HTML player of ``run``: the robot's box, its seven IR rays (red where they see the wall) and
    the path so far, every ``every``-th control step."""
    import matplotlib.pyplot as plt

    p = RobotParams.from_model()
    ir = Infrared.from_model()
    idx = np.arange(0, len(run.t), every)
    fig, ax = plt.subplots(figsize=size)
    draw_segments(ax, obstacle)
    ax.plot(*goal, "*", color="tab:green", ms=14)
    ax.plot(*run.pose[:, :2].T, color="tab:blue", lw=0.6, alpha=0.3)
    (path,) = ax.plot([], [], color="tab:blue", lw=1.5)
    (box,) = ax.plot([], [], color="tab:blue", lw=1.2)
    rays = [ax.plot([], [], lw=0.8)[0] for _ in ir.angles]
    title = ax.set_title("")
    ax.set_aspect("equal")
    ax.set_xlim(run.pose[:, 0].min() - 0.6, max(run.pose[:, 0].max(), goal[0]) + 0.4)
    ax.set_ylim(min(run.pose[:, 1].min(), np.min(np.asarray(obstacle)[..., 1])) - 0.5,
                max(run.pose[:, 1].max(), np.max(np.asarray(obstacle)[..., 1])) + 0.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")

    def frame(i):
        k = idx[i]
        pose = run.pose[k]
        corners = body_polygon(pose, p.length, p.width)
        box.set_data(*np.vstack([corners, corners[:1]]).T)
        path.set_data(*run.pose[: k + 1, :2].T)
        front = pose[:2] + p.length / 2 * np.array([np.cos(pose[2]), np.sin(pose[2])])
        for ray, a, d in zip(rays, ir.angles, run.ir_distances[k]):
            end = front + d * np.array([np.cos(pose[2] + a), np.sin(pose[2] + a)])
            ray.set_data([front[0], end[0]], [front[1], end[1]])
            ray.set_color("tab:red" if d < 0.95 * ir.max_range else "0.7")   # noise alone stays near 0.8 m
        title.set_text(f"t = {run.t[k]:4.1f} s   u_R = {run.u[k, 0]:5.2f} V   u_L = {run.u[k, 1]:5.2f} V")
        return [box, path, title, *rays]

    return animation_html(fig, frame, len(idx), fps)

"""Figures of the localization chapter: the floor plan, scans and lines, trajectories (Figs. 8-10),
and the animated particle cloud (a matplotlib animation as HTML/JS, no network needed)."""

from __future__ import annotations

import numpy as np

from course_pkg.localization.world import World
from course_pkg.viz.animation import animation_html


def draw_world(ax, world: World, route: bool = True, unmapped: bool = True):
    """Walls (black), unmapped obstacles (brown, dashed), the planned route (grey) and its start."""
    for a, b in world.walls:
        ax.plot(*zip(a, b), color="k", lw=1.6, solid_capstyle="round")
    if unmapped:
        for i, (a, b) in enumerate(world.unmapped):
            ax.plot(*zip(a, b), color="tab:brown", lw=2, ls="--", label="not in the map" if i == 0 else None)
    if route:
        pts = np.vstack([world.start[:2], world.waypoints[:, :2]])
        ax.plot(*pts.T, color="0.6", lw=1, ls=":", marker="o", ms=3, label="planned waypoints")
        ax.plot(*world.start[:2], "g*", ms=12, label="start / return pose")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return ax


def draw_robot(ax, pose, radius=0.22, color="tab:red"):
    """The robot as a circle with a heading tick."""
    from matplotlib.patches import Circle

    x, y, th = pose
    ax.add_patch(Circle((x, y), radius, fill=False, color=color, lw=1.5))
    ax.plot([x, x + 1.6 * radius * np.cos(th)], [y, y + 1.6 * radius * np.sin(th)], color=color, lw=1.5)


def to_world(points, pose):
    """Robot-frame points (N, 2) into the world frame for ``pose`` [x, y, θ]."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    p = np.asarray(points, dtype=float)
    return np.column_stack([pose[0] + c * p[:, 0] - s * p[:, 1], pose[1] + s * p[:, 0] + c * p[:, 1]])


def particle_animation(result, world: World, every: int = 1, fps: int = 8, size=(8, 4.8)):
    """HTML (JavaScript player) of the particle cloud along ``result`` (a RouteResult with clouds)."""
    import matplotlib.pyplot as plt

    clouds, times = result.clouds[::every], result.cloud_times[::every]
    fig, ax = plt.subplots(figsize=size)
    draw_world(ax, world, route=False, unmapped=True)
    ax.plot(*result.true[:, :2].T, color="tab:blue", lw=0.6, alpha=0.4)
    cloud = ax.scatter([], [], s=2, color="tab:orange", label="particles")
    (truth,) = ax.plot([], [], "o", color="tab:blue", ms=4, label="true pose")
    title = ax.set_title("")
    ax.legend(loc="upper right", fontsize=9)
    idx = np.searchsorted(result.time, times + 1e-9)
    idx = np.clip(idx, 0, len(result.time) - 1)

    def frame(i):
        cloud.set_offsets(clouds[i][:, :2])
        truth.set_data([result.true[idx[i], 0]], [result.true[idx[i], 1]])
        spread = np.sqrt(np.trace(np.cov(clouds[i][:, :2].T)))
        title.set_text(f"t = {times[i]:5.1f} s   cloud spread {100 * spread:4.1f} cm")
        return cloud, truth, title

    return animation_html(fig, frame, len(clouds), fps)

"""Figures the restaurant pages share: the floor with its graph."""

from __future__ import annotations

import numpy as np

from course_pkg.restaurant.world import load_restaurant


def draw_floor(ax, restaurant=None, labels: bool = True):
    """Walls, the eight circle points and their edges, the task points and the standby star on
    ``ax`` (metres, equal aspect)."""
    rest = restaurant or load_restaurant()
    for a, b in rest.walls:
        ax.plot(*np.array([a, b]).T, color="k", lw=2.5, solid_capstyle="butt")
    for i, j in rest.edges:
        ax.plot(*rest.circle_points[[i, j]].T, color="0.75", lw=1, ls="--", zorder=1)
    ax.plot(*rest.circle_points.T, "o", color="0.5", ms=11, mfc="white", zorder=2)
    for k, c in enumerate(rest.circle_points):
        ax.text(*c, str(k), ha="center", va="center", fontsize=8, color="0.3", zorder=3, clip_on=True)
    for name, (at, _) in rest.task_points.items():
        ax.plot(*at, "^", ms=9, color="tab:orange", zorder=2)
        if labels:
            ax.annotate(name, at, xytext=(0, -14), textcoords="offset points", ha="center", fontsize=8)
    ax.plot(*rest.standby[0], "*", ms=14, color="tab:green", zorder=3)
    w, h = rest.data["size"]
    ax.set_aspect("equal")
    ax.set_xlim(-0.3, w + 0.3)
    ax.set_ylim(-0.3, h + 0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")

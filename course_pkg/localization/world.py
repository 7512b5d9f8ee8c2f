"""The indoor environment (paper 2, section V): wall segments, the built-in line map, pymunk geometry.

The floor plan lives in ``models/localization_world.json``: ``walls`` are the segments of the
built-in map that the robot knows; ``unmapped`` are obstacles that exist in the simulated world but
not in the map (real rooms have furniture), so that the scanner sees lines the map cannot explain.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pymunk

from course_pkg.paths import model_path
from course_pkg.planar import ROBOT_GROUP, static_space  # noqa: F401  (ROBOT_GROUP: re-exported)
from course_pkg.validation import as_float_array


@dataclass(frozen=True)
class World:
    """A floor plan. ``walls``: (W, 2, 2) segment end points (m), the built-in map;
    ``unmapped``: (U, 2, 2) segments present in the world but not in the map;
    ``start``: (3,) start pose [x, y, θ]; ``waypoints``: (K, 3) route poses."""

    walls: np.ndarray
    unmapped: np.ndarray
    start: np.ndarray
    waypoints: np.ndarray
    wall_names: tuple
    description: str = ""

    @property
    def all_segments(self) -> np.ndarray:
        """Every segment the scanner can hit, (W + U, 2, 2)."""
        return np.concatenate([self.walls, self.unmapped]) if len(self.unmapped) else self.walls

    def map_polar(self) -> np.ndarray:
        """The built-in map as infinite lines in the world frame, (W, 2) rows [ρ, α] (m, rad).

        ``x cos α + y sin α = ρ`` with ρ ≥ 0: α is the direction of the normal from the origin.
        """
        return segments_to_polar(self.walls)

    def route_length(self) -> float:
        """Length (m) of the polyline start → waypoints."""
        pts = np.vstack([self.start[:2], self.waypoints[:, :2]])
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))

    def build_space(self) -> pymunk.Space:
        """A pymunk ``Space`` (no gravity: the floor is the plane) with every segment as static geometry."""
        return static_space(self.all_segments)


def segments_to_polar(segments) -> np.ndarray:
    """Infinite-line parameters [ρ, α] (m, rad) of segments (S, 2, 2), ρ ≥ 0, α in (-π, π]."""
    seg = as_float_array("segments", segments, (None, 2, 2))
    d = seg[:, 1] - seg[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    if np.any(length <= 0):
        raise ValueError("segments must have distinct end points")
    alpha = np.arctan2(d[:, 0], -d[:, 1])          # normal = direction rotated by -90°
    rho = seg[:, 0, 0] * np.cos(alpha) + seg[:, 0, 1] * np.sin(alpha)
    flip = rho < 0
    rho = np.abs(rho)
    alpha = np.where(flip, alpha + np.pi, alpha)
    alpha = np.arctan2(np.sin(alpha), np.cos(alpha))
    return np.column_stack([rho, alpha])


@lru_cache(maxsize=4)
def _load(name: str) -> World:
    data = json.loads(model_path(name).read_text(encoding="utf-8"))
    walls = np.array([[w["a"], w["b"]] for w in data["walls"]], dtype=float)
    unmapped = np.array([[w["a"], w["b"]] for w in data.get("unmapped", [])], dtype=float).reshape(-1, 2, 2)
    route = data["route"]
    return World(walls=walls, unmapped=unmapped, start=np.array(route["start"], dtype=float),
                 waypoints=np.array(route["waypoints"], dtype=float),
                 wall_names=tuple(w["name"] for w in data["walls"]), description=data.get("description", ""))


def load_world(name: str = "localization_world.json") -> World:
    """The floor plan ``models/<name>`` (cached; the arrays are shared, do not modify them)."""
    return _load(name)


def load_params(name: str = "localization_robot.json") -> dict:
    """The robot, scanner, feature-extraction and filter parameters (``models/<name>``) as a dict."""
    return json.loads(model_path(name).read_text(encoding="utf-8"))

"""The restaurant floor (``models/restaurant_world.json``): walls, the eight transition ("circle")
points of Fig. 8 and their adjacency (eq. 1), the task points and the standby point.

The paper's floor plan is only in its missing figures; the file says what is assumed. Units: m.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pymunk

from course_pkg.paths import model_path
from course_pkg.planar import static_space


@dataclass(frozen=True)
class Restaurant:
    """``walls`` (W, 2, 2); ``circle_points`` (8, 2); ``edges`` (E, 2) index pairs; ``task_points``
    name → (position (2,), circle point index); ``standby`` (position, index); ``data``: the file."""

    walls: np.ndarray
    circle_points: np.ndarray
    edges: np.ndarray
    task_points: dict
    standby: tuple
    data: dict

    def adjacency_matrix(self) -> np.ndarray:
        """Eq. (1): the 8 × 8 0/1 matrix, 1 where two circle points are connected (symmetric)."""
        n = len(self.circle_points)
        a = np.zeros((n, n), dtype=int)
        a[self.edges[:, 0], self.edges[:, 1]] = 1
        a[self.edges[:, 1], self.edges[:, 0]] = 1
        return a

    def metric_weights(self) -> np.ndarray:
        """The same graph weighted by straight-line length (m); 0 where not connected."""
        a = self.adjacency_matrix().astype(float)
        d = np.linalg.norm(self.circle_points[:, None, :] - self.circle_points[None, :, :], axis=-1)
        return a * d

    def build_space(self) -> pymunk.Space:
        """A pymunk space with every wall (5 cm thick) as static geometry."""
        return static_space(self.walls, radius=0.025)


@lru_cache(maxsize=2)
def load_restaurant(name: str = "restaurant_world.json") -> Restaurant:
    """The floor ``models/<name>`` (cached; do not modify its arrays)."""
    d = json.loads(model_path(name).read_text(encoding="utf-8"))
    walls = np.array([[w["a"], w["b"]] for w in d["walls"]], dtype=float)
    tasks = {k: (np.array(v["at"], dtype=float), int(v["via"])) for k, v in d["task_points"].items()}
    standby = (np.array(d["standby"]["at"], dtype=float), int(d["standby"]["via"]))
    return Restaurant(walls, np.array(d["circle_points"], dtype=float), np.array(d["circle_edges"], dtype=int),
                      tasks, standby, d)

"""The waist sweep of the first experiment (paper §V): turn until the two bottom marks line up.

"The waist motor continued to rotate until the object was detected and the coordinates of the
object corner were calculated. Furthermore, the coordinates in the x direction of the left bottom
corner and the right bottom corner should close to each other." In the waist frame (the robot frame
turned with the waist: the arms turn with it), x is forward: the bottom marks have the same x when
the waist faces the bracket square-on.

Our sweep: the waist turns at a constant step per frame while nothing is found; once the bracket is
located, the waist turns by the angle that would square the bottom edge (at most one step per
frame) and stops when the two bottom marks' x differ by less than :data:`STOP_DX_M`. The true stop
angle is known from the scene (the bracket's heading + 90°), so the error of the stop is measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from course_pkg.validation import as_float, positive
from course_pkg.vision import bracket as br
from course_pkg.vision import camera as cam
from course_pkg.vision import detect, scenes

#: Stop when |x_BR − x_BL| (waist frame) is below this (m): 1 mm over the 0.21 m between the
#: bottom marks is 0.27°.
STOP_DX_M = 0.001
#: Waist step per frame while searching (rad): 3° per frame (90°/s at 30 frames/s).
SEARCH_STEP = math.radians(3.0)


@dataclass
class SweepFrame:
    waist_angle: float
    found: bool
    reason: str
    dx_m: float = float("nan")  # x_BR - x_BL in the waist frame
    scene: scenes.Scene | None = field(default=None, repr=False)
    detection: detect.Detection | None = field(default=None, repr=False)


@dataclass
class SweepResult:
    stopped: bool
    stop_angle: float
    true_stop_angle: float
    frames: list

    @property
    def error_deg(self) -> float:
        return abs(math.degrees(self.stop_angle - self.true_stop_angle))


def bottom_dx(marks_robot: np.ndarray, waist_angle: float) -> tuple[float, float]:
    """(x_BR − x_BL, y_BR − y_BL) of the bottom marks in the waist frame (m)."""
    c, s = math.cos(waist_angle), math.sin(waist_angle)
    d = marks_robot[2] - marks_robot[3]
    return c * d[0] + s * d[1], -s * d[0] + c * d[1]


def true_stop_angle(T_robot_bracket: np.ndarray) -> float:
    """The waist angle (rad) at which the bracket's bottom edge is square to the waist's x axis:
    its heading + 90° (the bottom edge runs along the bracket's x)."""
    return math.atan2(T_robot_bracket[1, 0], T_robot_bracket[0, 0]) + math.pi / 2


def sweep_pose(rng: np.random.Generator, azimuth: float) -> np.ndarray:
    """A bracket on the table at ``azimuth`` (rad) round the waist axis, 0.50 m ± 3 cm out, facing
    the waist axis within ±10°."""
    r = br.NOMINAL_POSITION[0] + rng.uniform(-0.03, 0.03)
    yaw = azimuth - math.pi / 2 + rng.uniform(-0.17, 0.17)
    return br.bracket_pose(r * math.cos(azimuth), r * math.sin(azimuth), yaw)


def run_sweep(T_robot_bracket, rng: np.random.Generator, start_angle: float = 0.0, max_frames: int = 40,
              conditions: dict | None = None, keep_frames: bool = False, method: str = "face") -> SweepResult:
    """Turn the waist from ``start_angle`` (rad) until the bottom marks line up (see module doc).

    Every frame is rendered afresh at the current waist angle (same table, light and bracket,
    new sensor noise) and goes through :func:`detect.detect_bracket` and :func:`detect.locate_bracket`.
    """
    start_angle = as_float("start_angle", start_angle)
    positive("max_frames", max_frames)
    cond = dict(conditions or {})
    truth = true_stop_angle(T_robot_bracket)
    w = start_angle
    direction = 1.0 if truth >= start_angle else -1.0
    frames = []
    for _ in range(int(max_frames)):
        scene = scenes.render(T_robot_bracket, w, rng, **cond)
        det = detect.detect_bracket(scene.image)
        loc = detect.locate_bracket(det, scene.depth, w, method)
        frame = SweepFrame(w, loc.found, loc.reason, scene=scene if keep_frames else None,
                           detection=det if keep_frames else None)
        frames.append(frame)
        if not loc.found:
            if not any(f.found for f in frames):  # still searching: keep turning
                w += direction * SEARCH_STEP
            continue  # lost it after seeing it (noise, a bad frame): look again from here
        dx, dy = bottom_dx(loc.marks_robot, w)
        frame.dx_m = dx
        if abs(dx) < STOP_DX_M:
            return SweepResult(True, w, truth, frames)
        # the bottom edge's angle from the waist's -y: turning by it squares the edge
        correction = math.atan2(dx, -dy)
        w += float(np.clip(correction, -SEARCH_STEP, SEARCH_STEP))
    return SweepResult(False, w, truth, frames)

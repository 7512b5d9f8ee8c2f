"""Fig. 2: the posture controller that drives the robot through the planned waypoints.

Posture error ``e = [x_g − x_t, y_g − y_t, wrap(θ_g − θ_t)]`` (world frame) → speed command
``[ẋ, ẏ]_cmd = K_p · e_xy`` (its norm saturated at the top speed, direction kept),
``θ̇_cmd = K_θ · e_θ`` (saturated) → body frame → wheel speeds ``v_cmd = J · twist``. The "current
posture" fed back is the *estimate* (particle filter, or odometry alone): a wrong estimate steers
the real robot wrong, which is why the return-pose error of Table I measures the localization.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.localization.robot import wrap_angle
from course_pkg.localization.world import load_params
from course_pkg.validation import as_float_array, positive


@dataclass(frozen=True)
class PostureGains:
    """Gains and limits: ``k_position`` (1/s), ``k_heading`` (1/s), speeds in m/s and rad/s;
    ``switch_radius`` (m): an intermediate waypoint counts as passed inside it; the last one is
    reached within ``goal_position_tolerance`` (m) and ``goal_heading_tolerance`` (rad)."""

    k_position: float = 1.5
    k_heading: float = 2.0
    max_speed: float = 0.5
    max_turn_rate: float = 1.0
    switch_radius: float = 0.35
    goal_position_tolerance: float = 0.02
    goal_heading_tolerance: float = np.radians(1.0)

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            positive(name, getattr(self, name))

    @classmethod
    def from_model(cls, name: str = "localization_robot.json") -> "PostureGains":
        d = load_params(name)
        c, r = d["controller"], d["robot"]
        return cls(k_position=c["k_position"], k_heading=c["k_heading"], max_speed=r["max_speed"],
                   max_turn_rate=r["max_turn_rate"], switch_radius=c["switch_radius"],
                   goal_position_tolerance=c["goal_position_tolerance"],
                   goal_heading_tolerance=np.radians(c["goal_heading_tolerance_deg"]))


def posture_command(goal, pose, gains: PostureGains) -> np.ndarray:
    """Body twist command [v_x, v_y, ω] (m/s, m/s, rad/s) that drives ``pose`` toward ``goal`` (Fig. 2)."""
    g = as_float_array("goal", goal, (3,))
    p = as_float_array("pose", pose, (3,))
    e = g - p
    e[2] = wrap_angle(e[2])
    v = gains.k_position * e[:2]
    speed = np.hypot(*v)
    if speed > gains.max_speed:
        v *= gains.max_speed / speed
    w = float(np.clip(gains.k_heading * e[2], -gains.max_turn_rate, gains.max_turn_rate))
    c, s = np.cos(p[2]), np.sin(p[2])
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], w])


class WaypointFollower:
    """Steps through ``waypoints`` (K, 3): :meth:`command` gives the twist toward the current one."""

    def __init__(self, waypoints, gains: PostureGains):
        self.waypoints = as_float_array("waypoints", waypoints, (None, 3))
        if len(self.waypoints) == 0:
            raise ValueError("waypoints must not be empty")
        self.gains = gains
        self.index = 0
        self.done = False

    def command(self, pose) -> np.ndarray:
        """Twist command for the estimated ``pose``; advances past waypoints and sets :attr:`done`."""
        g = self.gains
        last = len(self.waypoints) - 1
        while self.index < last and np.hypot(*(self.waypoints[self.index, :2] - pose[:2])) < g.switch_radius:
            self.index += 1
        goal = self.waypoints[self.index]
        if self.index == last:
            e = goal - pose
            if np.hypot(e[0], e[1]) < g.goal_position_tolerance and abs(wrap_angle(e[2])) < g.goal_heading_tolerance:
                self.done = True
                return np.zeros(3)
        return posture_command(goal, pose, g)

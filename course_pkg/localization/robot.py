"""Section II: the tri-omni wheeled robot (Fig. 1), its encoders (eq. 1) and dead reckoning.

Three omni wheels sit at angles β_i (body frame) on a circle of radius L around the centre. Wheel i
drives along the tangent (-sin β_i, cos β_i), so its rim speed for a body twist [v_x, v_y, ω]
(body frame, m/s and rad/s) is

    v_i = -sin β_i · v_x + cos β_i · v_y + L · ω,            i.e.  v = J · twist,

and J (3 × 3) is invertible for three wheels at 120°: any twist is reachable (in-situ rotation,
sideways motion), which is why the paper picked the platform.

Encoders return pulses per control cycle ΔT; eq. (1) turns them into rim speeds,
``v_i = pulses_i · 2π r / (ΔT · n · ι)`` (r wheel radius, n pulses per motor revolution, ι gear
ratio). Integrating the twist over ΔT onto the previous pose is dead reckoning; it drifts because
the wheels slip and their effective radii are not the nominal one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pymunk

from course_pkg.localization.world import load_params
from course_pkg.planar import add_driven_body, wrap_angle  # noqa: F401  (wrap_angle: re-exported)
from course_pkg.validation import as_float_array, non_negative, positive, positive_int


@dataclass(frozen=True)
class TriOmniParams:
    """Geometry and drive train of the robot (SI units). ``wheel_angles`` β_i in rad, shape (3,)."""

    wheel_radius: float = 0.05
    base_radius: float = 0.2
    wheel_angles: tuple = (np.pi / 2, 7 * np.pi / 6, 11 * np.pi / 6)
    encoder_pulses_per_rev: int = 500
    gear_ratio: float = 19.0
    control_period: float = 0.05
    body_radius: float = 0.22
    mass: float = 12.0
    max_speed: float = 0.5
    max_turn_rate: float = 1.0
    wheel_radius_error_std: float = 0.01
    wheel_slip_std: float = 0.03
    motor_noise_std: float = 0.005

    def __post_init__(self):
        for name in ("wheel_radius", "base_radius", "gear_ratio", "control_period", "body_radius", "mass",
                     "max_speed", "max_turn_rate"):
            positive(name, getattr(self, name))
        for name in ("wheel_radius_error_std", "wheel_slip_std", "motor_noise_std"):
            non_negative(name, getattr(self, name))
        positive_int("encoder_pulses_per_rev", self.encoder_pulses_per_rev)
        as_float_array("wheel_angles", self.wheel_angles, (3,))

    @classmethod
    def from_model(cls, name: str = "localization_robot.json") -> "TriOmniParams":
        """The parameters in ``models/<name>`` (key ``robot``)."""
        d = dict(load_params(name)["robot"])
        d["wheel_angles"] = tuple(np.radians(d.pop("wheel_angles_deg")))
        return cls(**d)

    @property
    def J(self) -> np.ndarray:
        """Wheel-speed matrix J (3 × 3): rim speeds v = J · [v_x, v_y, ω]."""
        return wheel_matrix(self.wheel_angles, self.base_radius)


def wheel_matrix(wheel_angles, base_radius: float) -> np.ndarray:
    """J with rows [-sin β_i, cos β_i, L] (shape (3, 3)): rim speeds (m/s) from a body twist."""
    beta = as_float_array("wheel_angles", wheel_angles, (3,))
    L = positive("base_radius", base_radius)
    J = np.column_stack([-np.sin(beta), np.cos(beta), np.full(3, L)])
    if abs(np.linalg.det(J)) < 1e-9 * L:
        raise ValueError(f"wheel_angles {beta} give a singular wheel matrix (wheels must not be parallel)")
    return J


def twist_to_wheel_speeds(twist, params: TriOmniParams) -> np.ndarray:
    """Rim speeds v (m/s, shape (3,)) for a body twist [v_x, v_y, ω] (m/s, m/s, rad/s)."""
    return params.J @ as_float_array("twist", twist, (3,))


def wheel_speeds_to_twist(wheel_speeds, params: TriOmniParams) -> np.ndarray:
    """Body twist [v_x, v_y, ω] from rim speeds (shape (3,)): twist = J⁻¹ v."""
    return np.linalg.solve(params.J, as_float_array("wheel_speeds", wheel_speeds, (3,)))


def pulses_to_wheel_speed(pulses, wheel_radius: float, pulses_per_rev: int, gear_ratio: float,
                          dt: float) -> np.ndarray:
    """Eq. (1): rim speed v_i = pulses_i · 2π r / (ΔT · n · ι) (m/s), shape of ``pulses``."""
    p = as_float_array("pulses", pulses)
    r, g, T = positive("wheel_radius", wheel_radius), positive("gear_ratio", gear_ratio), positive("dt", dt)
    n = positive_int("pulses_per_rev", pulses_per_rev)
    return p * 2 * np.pi * r / (T * n * g)


def wheel_speed_to_pulses(speed, wheel_radius: float, pulses_per_rev: int, gear_ratio: float,
                          dt: float) -> np.ndarray:
    """Inverse of eq. (1) without quantisation: pulses (float) counted in ``dt`` at rim ``speed``."""
    v = as_float_array("speed", speed)
    r, g, T = positive("wheel_radius", wheel_radius), positive("gear_ratio", gear_ratio), positive("dt", dt)
    n = positive_int("pulses_per_rev", pulses_per_rev)
    return v * T * n * g / (2 * np.pi * r)


def compose(pose, delta) -> np.ndarray:
    """Pose ⊕ body-frame displacement: x += cos(θ+δθ/2)δx − sin(θ+δθ/2)δy, etc.

    ``pose`` (3,) or (M, 3); ``delta`` (3,) or (M, 3) [δx, δy, δθ] in the frame of ``pose``.
    Heading is wrapped to (-π, π]. This is the motion model of eq. (2) without noise.
    """
    p = np.asarray(pose, dtype=float)
    d = np.asarray(delta, dtype=float)
    th = p[..., 2] + 0.5 * d[..., 2]
    c, s = np.cos(th), np.sin(th)
    out = np.empty(np.broadcast_shapes(p.shape, d.shape))
    out[..., 0] = p[..., 0] + c * d[..., 0] - s * d[..., 1]
    out[..., 1] = p[..., 1] + s * d[..., 0] + c * d[..., 1]
    out[..., 2] = wrap_angle(p[..., 2] + d[..., 2])
    return out


class Odometry:
    """Dead reckoning from encoder pulses: eq. (1), then J⁻¹, then ``pose ⊕ twist·ΔT``."""

    def __init__(self, params: TriOmniParams, pose):
        self.params = params
        self.pose = as_float_array("pose", pose, (3,)).copy()
        self._Jinv = np.linalg.inv(params.J)

    def delta(self, pulses) -> np.ndarray:
        """Body-frame displacement [δx, δy, δθ] over one control cycle from the pulse counts (3,)."""
        p = self.params
        v = pulses_to_wheel_speed(pulses, p.wheel_radius, p.encoder_pulses_per_rev, p.gear_ratio,
                                  p.control_period)
        return (self._Jinv @ v) * p.control_period

    def update(self, pulses) -> np.ndarray:
        """Advance the dead-reckoned pose by one cycle; returns the body-frame displacement."""
        d = self.delta(pulses)
        self.pose = compose(self.pose, d)
        return d


@dataclass
class TriOmniRobot:
    """The simulated robot: a pymunk body driven by its wheels, with encoders, slip and radius errors.

    Each control cycle :meth:`step` takes commanded rim speeds (3,), adds motor noise (what the
    wheels really turn at, which the encoders count), then moves the body by what the floor makes
    of it: each wheel's effective radius is off by a fixed factor (drawn once, std
    ``wheel_radius_error_std``) and slips by a random fraction (std ``wheel_slip_std``). The body is
    a pymunk circle: walls stop it. Returns the encoder pulses (ints) of the cycle.
    """

    space: pymunk.Space
    params: TriOmniParams
    pose0: np.ndarray
    rng: np.random.Generator
    radius_factor: np.ndarray = field(init=False)

    def __post_init__(self):
        p = self.params
        pose = as_float_array("pose0", self.pose0, (3,))
        self.body = pymunk.Body(p.mass, pymunk.moment_for_circle(p.mass, 0, p.body_radius))
        self.body.position = (float(pose[0]), float(pose[1]))
        self.body.angle = float(pose[2])
        self.shape = pymunk.Circle(self.body, p.body_radius)
        self.shape.friction = 0.3
        self.control = add_driven_body(self.space, self.body, self.shape, 50.0 * p.mass,
                                       50.0 * p.mass * p.body_radius)
        self.radius_factor = 1.0 + p.wheel_radius_error_std * self.rng.standard_normal(3)
        self._Jinv = np.linalg.inv(p.J)
        self._pulse_remainder = np.zeros(3)
        self._turned_prev = np.zeros(3)

    @property
    def pose(self) -> np.ndarray:
        """True pose [x, y, θ] (m, rad), θ wrapped to (-π, π]."""
        b = self.body
        return np.array([b.position.x, b.position.y, float(wrap_angle(b.angle))])

    def step(self, wheel_cmd) -> np.ndarray:
        p = self.params
        cmd = as_float_array("wheel_cmd", wheel_cmd, (3,))
        turned = cmd + p.motor_noise_std * self.rng.standard_normal(3)
        ground = turned * self.radius_factor * (1.0 + p.wheel_slip_std * self.rng.standard_normal(3))
        vx, vy, om = self._Jinv @ ground
        # Chipmunk integrates positions with the velocities solved in the previous step: the twist
        # set now moves the body during the next cycle, starting from the heading reached after
        # this one. The encoders therefore count the wheel speeds of the previous command.
        th = self.body.angle + self.body.angular_velocity * p.control_period + 0.5 * om * p.control_period
        c, s = np.cos(th), np.sin(th)
        self.control.velocity = (c * vx - s * vy, s * vx + c * vy)
        self.control.angular_velocity = om
        counts = wheel_speed_to_pulses(self._turned_prev, p.wheel_radius, p.encoder_pulses_per_rev, p.gear_ratio,
                                       p.control_period) + self._pulse_remainder
        pulses = np.floor(counts)
        self._pulse_remainder = counts - pulses
        self._turned_prev = turned
        self.space.step(p.control_period)
        return pulses.astype(int)


def dead_reckoning(pose, pulses, beta, base_radius: float, wheel_radius: float, pulses_per_rev: float,
                   dt: float) -> np.ndarray:
    """Dead reckoning over T control cycles: the poses (T, 3) after each cycle.

    ``pose`` (3,) the start [x, y, θ] (m, m, rad); ``pulses`` (T, 3) the encoder counts of the three
    wheels in each cycle of ``dt`` seconds; ``beta`` (3,) the wheel angles β_i (rad), ``base_radius``
    L (m), ``wheel_radius`` r (m), ``pulses_per_rev`` the pulses per *wheel* revolution (n · ι of
    eq. 1: motor pulses times gear ratio). Each cycle: eq. (1) rim speeds
    v_i = pulses_i · 2π r / (ΔT n ι), the body twist J⁻¹ v (:func:`wheel_matrix`), the body-frame
    displacement twist · ΔT, composed onto the pose at the mid-cycle heading (:func:`compose`);
    θ wrapped to (−π, π]. T = 0 gives an empty (0, 3) array.
    """
    p = as_float_array("pose", pose, (3,))
    n = as_float_array("pulses", pulses, (None, 3))
    J = wheel_matrix(as_float_array("beta", beta, (3,)), base_radius)
    T = positive("dt", dt)
    r = positive("wheel_radius", wheel_radius)
    per_rev = positive("pulses_per_rev", pulses_per_rev)
    v = n * (2 * np.pi * r / (T * per_rev))                                         # eq. (1), (T, 3)
    deltas = np.linalg.solve(J, v.T).T * T                                          # (T, 3) body frame
    out = np.empty((len(n), 3))
    for k, d in enumerate(deltas):
        p = compose(p, d)
        out[k] = p
    return out

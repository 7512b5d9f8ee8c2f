"""Section II: the wheeled mobile robot I90 — kinematics (eqs. 1-5), motors, encoders, sensors.

Kinematics (section II.D, with the errata fixed: eq. (1) is printed twice, and eq. (3) divides by
``h`` where the text defines the wheel base b):

    x(k+1) = x(k) + cos θ(k) · Δt/2 · f1(k)          f1 = V_R + V_L        (1), (4)
    y(k+1) = y(k) + sin θ(k) · Δt/2 · f1(k)                                (2)
    θ(k+1) = θ(k) + Δt/b · f2(k)                     f2 = V_R − V_L        (3), (5)

V_R, V_L are the wheel rim speeds (m/s). The motors are 12 V DC motors; the paper's controllers
output a voltage, so the simulated motor is first order, τ v̇ = k (u − u₀ sgn u) − v beyond a dead
band u₀ (static friction; k = top speed / (12 V − u₀)), zero inside it, and a small left/right gain mismatch: an open-loop straight drive
curves, as a real one does. The body is a pymunk box driven through the shared driven-body recipe,
so walls stop it; the rangers are ray casts (``course_pkg.planar``).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pymunk

from course_pkg.paths import model_path
from course_pkg.planar import add_driven_body, cast_rays, wrap_angle
from course_pkg.validation import as_float, as_float_array, non_negative, positive, positive_int


@lru_cache(maxsize=2)
def load_params(name: str = "fuzzy_robot.json") -> dict:
    """``models/<name>`` as a dict (cached: do not modify it)."""
    return json.loads(model_path(name).read_text(encoding="utf-8"))


def kinematics_step(pose, v_right, v_left, dt: float, wheel_base: float) -> np.ndarray:
    """One step of eqs. (1)-(5): pose [x, y, θ] (m, rad), (3,) or (M, 3),
    after ``dt`` (s) at rim speeds ``v_right``, ``v_left`` (m/s, scalars or
    (M,)); ``wheel_base`` b (m)."""
    p = as_float_array("pose", pose)
    if p.ndim not in (1, 2) or p.shape[-1:] != (3,):
        raise ValueError(f"pose must have shape (3,) or (M, 3), got {p.shape}")
    dt = positive("dt", dt)
    b = positive("wheel_base", wheel_base)
    vr = as_float_array("v_right", v_right)
    vl = as_float_array("v_left", v_left)
    f1 = vr + vl
    f2 = vr - vl
    out = np.empty(np.broadcast_shapes(p.shape, f1.shape + (3,)))
    out[..., 0] = p[..., 0] + np.cos(p[..., 2]) * dt / 2 * f1
    out[..., 1] = p[..., 1] + np.sin(p[..., 2]) * dt / 2 * f1
    out[..., 2] = p[..., 2] + dt / b * f2
    return out


def encoder_counts_to_speed(counts, dt: float, wheel_diameter: float, counts_per_rev: int) -> np.ndarray:
    """Rim speed (m/s) from encoder counts in ``dt`` (s): counts · π D / (n · dt)."""
    c = as_float_array("counts", counts)
    return c * np.pi * positive("wheel_diameter", wheel_diameter) / (positive_int("counts_per_rev", counts_per_rev)
                                                                     * positive("dt", dt))


@dataclass(frozen=True)
class RobotParams:
    """The I90's numbers (``models/fuzzy_robot.json``, key ``robot``): SI units."""

    mass: float = 5.0
    length: float = 0.38
    width: float = 0.43
    wheel_diameter: float = 0.18
    wheel_base: float = 0.36
    encoder_counts_per_rev: int = 800
    top_speed: float = 0.75
    motor_voltage: float = 12.0
    motor_time_constant: float = 0.15
    motor_dead_band: float = 0.6
    motor_gain_mismatch: float = 0.04
    wheel_speed_noise_std: float = 0.004
    control_period: float = 0.1
    physics_substeps: int = 10

    def __post_init__(self):
        for name in ("mass", "length", "width", "wheel_diameter", "wheel_base", "top_speed", "motor_voltage",
                     "motor_time_constant", "control_period"):
            positive(name, getattr(self, name))
        for name in ("motor_dead_band", "wheel_speed_noise_std"):
            non_negative(name, getattr(self, name))
        if self.motor_dead_band >= self.motor_voltage:
            raise ValueError("motor_dead_band must be below motor_voltage")
        if not abs(as_float("motor_gain_mismatch", self.motor_gain_mismatch)) < 1:
            raise ValueError(f"motor_gain_mismatch must lie in (-1, 1), got {self.motor_gain_mismatch}")
        positive_int("encoder_counts_per_rev", self.encoder_counts_per_rev)
        positive_int("physics_substeps", self.physics_substeps)

    @classmethod
    def from_model(cls, name: str = "fuzzy_robot.json", **overrides) -> "RobotParams":
        d = {k: v for k, v in load_params(name)["robot"].items() if not k.endswith("_note")}
        d.update(overrides)
        return cls(**d)

    @property
    def motor_gain(self) -> float:
        """k (m/s per V) beyond the dead band: the top speed at full voltage,
        top_speed / (motor_voltage − motor_dead_band)."""
        return self.top_speed / (self.motor_voltage - self.motor_dead_band)


def motor_speed_target(u, params: RobotParams, gain_factor=1.0) -> np.ndarray:
    """Steady rim speed (m/s) for voltage ``u`` (V): k·(u − dead band·sgn u) beyond the dead band,
    0 inside it; ``u`` is clipped to ±motor_voltage first."""
    u = np.clip(np.asarray(u, dtype=float), -params.motor_voltage, params.motor_voltage)
    eff = np.sign(u) * np.maximum(np.abs(u) - params.motor_dead_band, 0.0)
    return gain_factor * params.motor_gain * eff


@dataclass(frozen=True)
class Ultrasonic:
    """Three ultrasonic rangers (front, left, right), 4-340 cm (section II.C)."""

    angles: dict = field(default_factory=lambda: {"front": 0.0, "left": np.pi / 2, "right": -np.pi / 2})
    min_range: float = 0.04
    max_range: float = 3.40
    noise_std: float = 0.003

    @classmethod
    def from_model(cls, name: str = "fuzzy_robot.json") -> "Ultrasonic":
        d = load_params(name)["ultrasonic"]
        return cls({k: np.radians(v) for k, v in d["angles_deg"].items()}, d["min_range"], d["max_range"],
                   d["noise_std"])


@dataclass(frozen=True)
class Infrared:
    """Seven infrared rangers C..I (Table 1), 10-80 cm, output 0-3 V on a V = k / (d + d0) curve."""

    names: tuple = ("C", "D", "E", "F", "G", "H", "I")
    angles: tuple = tuple(np.radians([60.0, 40.0, 20.0, 0.0, -20.0, -40.0, -60.0]))
    min_range: float = 0.10
    max_range: float = 0.80
    voltage_k: float = 0.3309
    voltage_d0: float = 0.02727
    voltage_noise_std: float = 0.01

    @classmethod
    def from_model(cls, name: str = "fuzzy_robot.json") -> "Infrared":
        d = load_params(name)["infrared"]
        return cls(tuple(d["names"]), tuple(np.radians(d["angles_deg"])), d["min_range"], d["max_range"],
                   d["voltage_k"], d["voltage_d0"], d["voltage_noise_std"])

    def voltage(self, distance) -> np.ndarray:
        """Sensor output (V) at ``distance`` (m): k / (d + d0), with d clipped to the 10-80 cm range
        (nearer reads like 10 cm, farther like 80 cm)."""
        d = np.clip(as_float_array("distance", distance), self.min_range, self.max_range)
        return self.voltage_k / (d + self.voltage_d0)

    def distance(self, voltage) -> np.ndarray:
        """Fig. 7, voltage → distance: d = k / V − d0, clipped to [min_range, max_range] (m).
        A voltage at or below 0 reads as max_range (nothing in sight)."""
        v = as_float_array("voltage", voltage)
        with np.errstate(divide="ignore"):
            d = np.where(v > 0, self.voltage_k / np.where(v > 0, v, 1.0) - self.voltage_d0, self.max_range)
        return np.clip(d, self.min_range, self.max_range)


def calibrate_infrared(distances, voltages, noise_std: float = 0.0) -> Infrared:
    """Fig. 7's curve from calibration samples: an :class:`Infrared` whose V = k / (d + d0) is fitted
    to the pairs (``distances`` (N,) m, ``voltages`` (N,) V) and whose range is the calibrated one.

    The law is linear in the reciprocal voltage, 1/V = d/k + d0/k, so the fit is the ordinary
    least-squares line 1/V_i ≈ a d_i + c (slope a = 1/k, intercept c = d0/k): k = 1/a, d0 = c/a.
    ``min_range``/``max_range`` are the smallest and largest calibration distance: the converted
    distance is clipped to what was measured (a curve is not trusted beyond its samples).

    Raises ``ValueError`` unless there are at least two different distances, as many voltages,
    all finite, the distances ≥ 0, the voltages > 0, and the fitted voltage falls with distance
    (a > 0)."""
    d = as_float_array("distances", distances, (None,))
    v = as_float_array("voltages", voltages, (None,))
    if len(v) != len(d):
        raise ValueError(f"voltages must have as many samples as distances ({len(d)}), got {len(v)}")
    if np.any(d < 0):
        raise ValueError(f"distances must be non-negative, got {d}")
    if np.any(v <= 0):
        raise ValueError(f"voltages must be positive (a sample at 0 V has no distance), got {v}")
    if len(np.unique(d)) < 2:
        raise ValueError("distances must hold at least two different values to fit a line")
    r = 1.0 / v
    dm, rm = d.mean(), r.mean()
    a = float(np.sum((d - dm) * (r - rm)) / np.sum((d - dm) ** 2))
    c = float(rm - a * dm)
    if not a > 0:
        raise ValueError(f"the calibration voltages must fall with distance (fitted 1/V slope {a:.4g} 1/(V m))")
    return dataclasses.replace(Infrared(), min_range=float(d.min()), max_range=float(d.max()),
                               voltage_k=1.0 / a, voltage_d0=c / a, voltage_noise_std=non_negative("noise_std",
                                                                                                   noise_std))


class I90Robot:
    """The simulated I90 in a pymunk space: motors, encoders and rangers.

    :meth:`step` applies wheel voltages (V) for one control period (the motors integrate over
    ``physics_substeps`` sub-steps); :meth:`ultrasonic` and :meth:`infrared` read the rangers.
    """

    def __init__(self, space: pymunk.Space, pose0, params: RobotParams | None = None,
                 rng: np.random.Generator | None = None, ultrasonic: Ultrasonic | None = None,
                 infrared: Infrared | None = None):
        self.params = p = params or RobotParams.from_model()
        self.us = ultrasonic or Ultrasonic.from_model()
        self.ir = infrared or Infrared.from_model()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        pose = as_float_array("pose0", pose0, (3,))
        self.space = space
        self.body = pymunk.Body(p.mass, pymunk.moment_for_box(p.mass, (p.length, p.width)))
        self.body.position = (float(pose[0]), float(pose[1]))
        self.body.angle = float(pose[2])
        self.shape = pymunk.Poly.create_box(self.body, (p.length, p.width))
        self.shape.friction = 0.5
        # the drive can push with about the wheels' grip (μ ≈ 1): enough to stall against a wall
        self.control = add_driven_body(space, self.body, self.shape, p.mass * 9.81, p.mass * 9.81 * p.width)
        self.gain = np.array([1.0 + p.motor_gain_mismatch, 1.0 - p.motor_gain_mismatch])   # right, left
        self.wheel_speed = np.zeros(2)             # rim speeds (m/s): right, left
        self.travel = np.zeros(2)                  # odometer of each wheel from its encoder (m)
        self.speed = 0.0                           # forward speed over the last period, from the encoders (m/s)
        self.encoder_speed = np.zeros(2)           # each wheel's rim speed over the last period, encoders (m/s)
        self._count_remainder = np.zeros(2)
        self.time = 0.0
        self.collided = False

    @property
    def pose(self) -> np.ndarray:
        """True pose [x, y, θ] (m, rad), θ wrapped to (-π, π]."""
        b = self.body
        return np.array([b.position.x, b.position.y, float(wrap_angle(b.angle))])

    @property
    def front_point(self) -> np.ndarray:
        """The middle of the front bumper (m), where the forward rangers sit."""
        x, y, th = self.pose
        h = self.params.length / 2
        return np.array([x + h * np.cos(th), y + h * np.sin(th)])

    def step(self, u_right: float, u_left: float) -> np.ndarray:
        """Apply voltages (V, clipped to ±12) for one control period; return the encoder counts (2,)
        [right, left] of the period."""
        p = self.params
        u = np.array([as_float("u_right", u_right), as_float("u_left", u_left)])
        target = motor_speed_target(u, p, self.gain)
        h = p.control_period / p.physics_substeps
        alpha = 1.0 - np.exp(-h / p.motor_time_constant)
        travelled = np.zeros(2)
        for _ in range(p.physics_substeps):
            self.wheel_speed += alpha * (target - self.wheel_speed)
            rim = self.wheel_speed + p.wheel_speed_noise_std * self.rng.standard_normal(2)
            v = 0.5 * (rim[0] + rim[1])
            om = (rim[0] - rim[1]) / p.wheel_base
            th = self.body.angle
            self.control.velocity = (v * np.cos(th), v * np.sin(th))
            self.control.angular_velocity = om
            self.space.step(h)
            travelled += rim * h
            if not self.collided and self.space.shape_query(self.shape):
                self.collided = True
        self.time += p.control_period
        counts = travelled * p.encoder_counts_per_rev / (np.pi * p.wheel_diameter) + self._count_remainder
        whole = np.trunc(counts)
        self._count_remainder = counts - whole
        rim = encoder_counts_to_speed(whole, p.control_period, p.wheel_diameter, p.encoder_counts_per_rev)
        self.travel += rim * p.control_period
        self.encoder_speed = rim
        self.speed = float(rim.mean())
        return whole.astype(int)

    def ultrasonic(self, which: str = "front", noise: bool = True) -> float:
        """Range (m) of one ultrasonic ranger, from the front bumper's middle (front) or the body
        centre's side (left/right), clipped to [4 cm, 340 cm]."""
        if which not in self.us.angles:
            raise ValueError(f"which must be one of {sorted(self.us.angles)}, got {which!r}")
        x, y, th = self.pose
        a = th + self.us.angles[which]
        half = self.params.length / 2 if which == "front" else self.params.width / 2
        origin = (x + half * np.cos(a), y + half * np.sin(a))
        d = float(cast_rays(self.space, origin, [a], self.us.max_range)[0])
        if noise and d < self.us.max_range:
            d += self.us.noise_std * float(self.rng.standard_normal())
        return float(np.clip(d, self.us.min_range, self.us.max_range))

    def infrared(self, noise: bool = True) -> np.ndarray:
        """Voltages (V) of the seven IR rangers C..I, from the front bumper's middle."""
        x, y, th = self.pose
        d = cast_rays(self.space, self.front_point, th + np.asarray(self.ir.angles), self.ir.max_range + 1.0)
        v = self.ir.voltage(d)
        if noise:
            v = v + self.ir.voltage_noise_std * self.rng.standard_normal(len(v))
        return np.clip(v, 0.0, 3.0)


def wheel_contact_turn_rate(v_right: float, v_left: float, wheel_base: float, mass: float = 5.0,
                            size=(0.38, 0.43), axle_offset: float = 0.05, grip: float = 1.0,
                            duration: float = 2.0, dt: float = 0.002) -> float:
    """Turn rate (rad/s) of a rigid body in pymunk driven only through its two wheels' ground
    contacts — the check on eq. (3) that does not use eq. (3).

    The chassis (``mass`` kg, box ``size`` (2,) m) carries its right and left wheels at
    (``axle_offset``, ∓``wheel_base``/2) in its frame: the axle need not pass through the centre
    of mass. Each wheel's contact is a pymunk pivot joint to a kinematic "ground patch" that moves
    at the wheel's rim speed along the chassis heading; the joint's force is capped at the
    wheel's grip, ``grip`` · m g / 2 (N), so the contact can slip, as tyres do. Nothing here sets
    the body's spin: pymunk's constraint solver finds the motion both contacts allow, and the
    turn rate is measured from the body's angle over the second half of ``duration`` (s).
    """
    vr, vl = as_float("v_right", v_right), as_float("v_left", v_left)
    b = positive("wheel_base", wheel_base)
    m = positive("mass", mass)
    w, l = (positive("size", s) for s in as_float_array("size", size, (2,)))
    positive("grip", grip)
    T = positive("duration", duration)
    h = positive("dt", dt)
    space = pymunk.Space()
    body = pymunk.Body(m, pymunk.moment_for_box(m, (float(w), float(l))))
    space.add(body, pymunk.Poly.create_box(body, (float(w), float(l))))
    contacts = []
    for rim, side in ((vr, -1.0), (vl, 1.0)):
        anchor = (float(axle_offset), side * b / 2)
        patch = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        patch.position = body.local_to_world(anchor)
        joint = pymunk.PivotJoint(patch, body, (0, 0), anchor)
        joint.max_bias, joint.max_force = 0.0, grip * m * 9.81 / 2
        space.add(patch, joint)
        contacts.append((patch, anchor, rim))
    steps = int(round(T / h))
    angles = []
    for k in range(steps):
        heading = (np.cos(body.angle), np.sin(body.angle))
        for patch, anchor, rim in contacts:
            patch.position = body.local_to_world(anchor)
            patch.velocity = (rim * heading[0], rim * heading[1])
        space.step(h)
        angles.append(body.angle)
    half = steps // 2
    return float((angles[-1] - angles[half - 1]) / ((steps - half) * h))

"""The simulated user: the force a person applies at the handle (what the handle's force sensor reads).

The paper's experiments had a person at the handle; here a model stands in, stated in full:

* **intent**: the person wants the handle to follow a planned motion x*(t) (a minimum-jerk
  stroke, or the therapist's trajectory), and anticipates the load they know about (``feedforward``);
* **muscle**: a stiff feedback around the plan, F* = F_ff + Ku (x* - x) + Du (ẋ* - ẋ);
* **force limit**: the magnitude is capped by the Hill-type line |F| <= max(0, F0 - b0 |ẋ|)
  (§V-B; F0 = the isometric force, b0 = its slope with speed);
* **passive limb** (patients): an optional spring-damper of the limb itself around a rest position,
  which the device has to move: F = F_muscle - k_limb (x - x_rest) - b_limb ẋ.

Forces in N, positions in m, in the handle frame [x (down), y (horizontal)].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from course_pkg.validation import as_float_array, non_negative, positive


def hill_limit(speed, F0, b0) -> float:
    """The largest force (N) a muscle with isometric force F0 (N) and slope b0 (N s/m) can give at
    ``speed`` (m/s): max(0, F0 - b0 |speed|)."""
    v = abs(float(as_float_array("speed", speed, ())))
    return max(0.0, positive("F0", F0) - non_negative("b0", b0) * v)


def min_jerk(t: float, t0: float, T: float, a, b):
    """Minimum-jerk move from ``a`` to ``b`` (tuples of 2, m) starting at t0 lasting T (s):
    returns (x, ẋ, ẍ) as tuples."""
    s = min(1.0, max(0.0, (t - t0) / T))
    inside = 0.0 < (t - t0) < T
    shape = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    dshape = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T if inside else 0.0
    ddshape = (60 * s - 180 * s ** 2 + 120 * s ** 3) / T ** 2 if inside else 0.0
    d = (b[0] - a[0], b[1] - a[1])
    return ((a[0] + d[0] * shape, a[1] + d[1] * shape), (d[0] * dshape, d[1] * dshape),
            (d[0] * ddshape, d[1] * ddshape))


def strokes(points, durations, holds):
    """A plan through ``points`` ((x, y) in m): move i lasts durations[i] s, then holds[i] s at rest.
    Returns ``intent(t) -> (x*, ẋ*, ẍ*)`` and the plan's total duration (s)."""
    pts = [tuple(float(c) for c in p) for p in points]
    if len(pts) < 2 or len(durations) != len(pts) - 1 or len(holds) != len(pts) - 1:
        raise ValueError("points must have n >= 2 entries and durations, holds n - 1 entries")
    starts, t = [], 0.0
    for d, h in zip(durations, holds):
        positive("durations", d)
        non_negative("holds", h)
        starts.append(t)
        t += d + h
    total = t

    def intent(tt):
        for i in range(len(starts) - 1, -1, -1):
            if tt >= starts[i]:
                return min_jerk(tt, starts[i], durations[i], pts[i], pts[i + 1])
        return (pts[0], (0.0, 0.0), (0.0, 0.0))

    return intent, total


@dataclass
class SimulatedUser:
    """A person at the handle (see the module docstring). ``force(t, p, dp)`` -> (Fx, Fy) in N."""

    intent: Callable
    F0: float
    b0: float
    Ku: float = 1500.0
    Du: float = 80.0
    feedforward: Callable | None = None
    k_limb: float = 0.0
    b_limb: float = 0.0
    x_rest: tuple = (0.0, 0.0)

    def __post_init__(self):
        positive("F0", self.F0)
        for name in ("b0", "Ku", "Du", "k_limb", "b_limb"):
            non_negative(name, getattr(self, name))
        self.x_rest = tuple(float(v) for v in as_float_array("x_rest", self.x_rest, (2,)))

    def force(self, t: float, p, dp) -> tuple:
        (x1, x2), (v1, v2), acc = self.intent(t)
        f1 = self.Ku * (x1 - p[0]) + self.Du * (v1 - dp[0])
        f2 = self.Ku * (x2 - p[1]) + self.Du * (v2 - dp[1])
        if self.feedforward is not None:
            g1, g2 = self.feedforward(t, (x1, x2), (v1, v2), acc)
            f1, f2 = f1 + g1, f2 + g2
        limit = max(0.0, self.F0 - self.b0 * math.hypot(dp[0], dp[1]))
        mag = math.hypot(f1, f2)
        if mag > limit:
            f1, f2 = f1 * limit / mag, f2 * limit / mag
        if self.k_limb or self.b_limb:
            f1 -= self.k_limb * (p[0] - self.x_rest[0]) + self.b_limb * dp[0]
            f2 -= self.k_limb * (p[1] - self.x_rest[1]) + self.b_limb * dp[1]
        if not (math.isfinite(f1) and math.isfinite(f2)):
            raise ValueError(f"the user's force is not finite at t = {t} s (p = {p}, dp = {dp})")
        return f1, f2


@dataclass
class AerobicUser:
    """A person pushing a damper back and forth along y between y_lo and y_hi (m) as hard as the
    Hill line allows: |Fy| = max(0, F0 - b0 |ẏ|), reversing at each end; x is held near x_hold by
    a gentle feedback (Ku, Du)."""

    F0: float
    b0: float
    y_lo: float
    y_hi: float
    x_hold: float
    Ku: float = 400.0
    Du: float = 40.0

    def __post_init__(self):
        positive("F0", self.F0)
        positive("b0", self.b0)
        if not self.y_hi > self.y_lo:
            raise ValueError(f"y_hi must exceed y_lo, got {self.y_lo}, {self.y_hi}")
        self.direction = 1.0

    def force(self, t: float, p, dp) -> tuple:
        if p[1] >= self.y_hi and self.direction > 0:
            self.direction = -1.0
        elif p[1] <= self.y_lo and self.direction < 0:
            self.direction = 1.0
        fy = self.direction * max(0.0, self.F0 - self.b0 * abs(dp[1]))
        fx = self.Ku * (self.x_hold - p[0]) - self.Du * dp[0]
        return fx, fy


def as_force(value, name: str = "force") -> np.ndarray:
    """A handle force as a checked float array of shape (2,) (N)."""
    return as_float_array(name, value, (2,))

"""§VI-A: sensing as on the real device: incremental encoders on the motors, behind gearboxes.

Shoulder: 10000 pulses/rev behind a 50:1 gearbox; elbow: 4096 pulses/rev behind 113:1. One count
(pulse) of the motor encoder is 2π / (pulses × ratio) of the joint (we count pulses, not the four
edges of quadrature decoding). Joint angles are known only to a multiple of that quantum, and
velocities and accelerations come from finite differences of the quantised angles: one count in
one sample of dt = 1 ms is a velocity step of q/dt ≈ 0.013 rad/s, and an acceleration step of
q/dt² ≈ 13 rad/s² — which is why the paper avoids accelerations (eq. 8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float_array, positive


@dataclass(frozen=True)
class Encoder:
    """A motor encoder of ``pulses_per_rev`` behind a ``gear_ratio``:1 gearbox."""

    joint: str
    pulses_per_rev: int
    gear_ratio: float

    @property
    def resolution(self) -> float:
        """One count at the joint (rad)."""
        return 2 * math.pi / (self.pulses_per_rev * self.gear_ratio)


#: The device's encoders (shoulder, elbow).
ENCODERS = (Encoder("shoulder", 10000, 50.0), Encoder("elbow", 4096, 113.0))
#: Joint-side resolution of each encoder (rad), shape (2,).
RESOLUTION = np.array([e.resolution for e in ENCODERS])


def quantize(theta, resolution=RESOLUTION) -> np.ndarray:
    """The encoder reading: ``theta`` (rad, shape (..., 2)) floored to a whole number of counts."""
    t = as_float_array("theta", theta)
    r = as_float_array("resolution", resolution, (2,))
    if np.any(r <= 0):
        raise ValueError(f"resolution must be positive, got {r}")
    if t.ndim == 0 or t.shape[-1] != 2:
        raise ValueError(f"theta must have a last dimension of 2 (shoulder, elbow), got shape {t.shape}")
    return np.floor(t / r) * r


def differentiate(samples, dt: float) -> np.ndarray:
    """Backward differences (x_k - x_{k-1}) / dt of ``samples`` (shape (N, ...)); row 0 is 0.

    This is what a real-time controller can compute from the encoder at step k.
    """
    x = as_float_array("samples", samples)
    h = positive("dt", dt)
    if x.ndim == 0 or x.shape[0] < 2:
        raise ValueError(f"samples must have at least 2 rows, got shape {x.shape}")
    out = np.zeros_like(x)
    out[1:] = np.diff(x, axis=0) / h
    return out


class EncoderDifferentiator:
    """Real-time velocity (and, for the direct observer, acceleration) from quantised angles.

    ``update(theta_true)`` quantises, then returns ``(theta_q, dtheta, ddtheta)`` by backward
    differences at the sample time ``dt`` (s). With ``resolution=None`` angles are exact (ideal sensor).
    """

    def __init__(self, dt: float, resolution=RESOLUTION):
        self.dt = positive("dt", dt)
        self.res = None if resolution is None else as_float_array("resolution", resolution, (2,))
        self.prev = None
        self.prev_v = None

    def update(self, theta):
        t1, t2 = float(theta[0]), float(theta[1])
        if self.res is not None:
            t1 = math.floor(t1 / self.res[0]) * self.res[0]
            t2 = math.floor(t2 / self.res[1]) * self.res[1]
        if self.prev is None:
            v1 = v2 = 0.0
        else:
            v1, v2 = (t1 - self.prev[0]) / self.dt, (t2 - self.prev[1]) / self.dt
        if self.prev_v is None:
            a1 = a2 = 0.0
        else:
            a1, a2 = (v1 - self.prev_v[0]) / self.dt, (v2 - self.prev_v[1]) / self.dt
        self.prev, self.prev_v = (t1, t2), (v1, v2)
        return (t1, t2), (v1, v2), (a1, a2)

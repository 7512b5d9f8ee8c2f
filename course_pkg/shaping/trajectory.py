"""9th-order polynomial rest-to-rest trajectories (sections IV-V): position and its first four
derivatives all vanish (relative to the end points) at both ends, which is what the feedforward of
eq. (6) needs (it uses q^(4)) and what makes the convolution of eq. (32) exact."""

from __future__ import annotations

import math

import numpy as np

from course_pkg.validation import as_float_array, positive

# s(x) = 126 x^5 - 420 x^6 + 540 x^7 - 315 x^8 + 70 x^9: s(0)=0, s(1)=1, s', s'', s''', s'''' = 0 at 0 and 1
_COEFFS = np.zeros(10)
_COEFFS[5:] = [126.0, -420.0, 540.0, -315.0, 70.0]


def blend(x, order: int = 0) -> np.ndarray:
    """The normalised 9th-order blend s(x) on x in [0, 1] (held at 0 before and 1 after), or its
    ``order``-th derivative with respect to x (order 0..4). ``x`` array-like, returns same shape."""
    x = np.asarray(x, dtype=float)
    if order not in range(5):
        raise ValueError(f"order must be 0..4, got {order!r}")
    poly = np.polynomial.Polynomial(_COEFFS).deriv(order) if order else np.polynomial.Polynomial(_COEFFS)
    inside = (x > 0) & (x < 1)
    out = np.where(inside, poly(np.clip(x, 0, 1)), 0.0)
    if order == 0:
        out = np.where(x >= 1, 1.0, out)
    return out


class RestToRest:
    """A rest-to-rest move of m joints from ``q0`` to ``q1`` (rad, shape (m,)) in ``duration`` s,
    starting at ``t0`` s: ``q(t) = q0 + (q1 - q0) s((t - t0) / duration)``."""

    def __init__(self, q0, q1, duration, t0: float = 0.0):
        self.q0 = as_float_array("q0", q0)
        self.q1 = as_float_array("q1", q1, self.q0.shape)
        if self.q0.ndim != 1:
            raise ValueError(f"q0 must be 1-D (one angle per joint), got shape {self.q0.shape}")
        self.duration = positive("duration", duration)
        self.t0 = float(t0)

    def derivatives(self, t, alpha: float = 1.0) -> np.ndarray:
        """q and its first four time derivatives at times ``t`` (s, shape (n,)): array (5, n, m).

        With ``alpha`` (eq. 25) the move is time-scaled, ``q(t / alpha)``, and derivative j carries
        the factor ``alpha^-j`` (eq. 32)."""
        a = positive("alpha", alpha)
        t = as_float_array("t", t)
        x = (t / a - self.t0) / self.duration
        dq = self.q1 - self.q0
        out = np.empty((5, t.size, self.q0.size))
        for j in range(5):
            s = blend(x, j).reshape(-1)[:, None]
            out[j] = (dq * s / (self.duration * a) ** j) + (self.q0 if j == 0 else 0.0)
        return out

    def end_time(self, alpha: float = 1.0) -> float:
        return alpha * (self.t0 + self.duration)


def time_grid(t_end, dt):
    """Sample times ``0, dt, ..., >= t_end`` (s)."""
    t_end = positive("t_end", t_end)
    dt = positive("dt", dt)
    return np.arange(int(math.ceil(t_end / dt - 1e-9)) + 1) * dt

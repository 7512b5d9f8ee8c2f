"""§V-D, eqs. (13)-(16): the impedance controller that turns the (estimated) contact force into the
handle's reference motion, and the inverse kinematics that turns it into joint references.

The target behaviour (13) is a mass-spring-damper driven by the user's force F::

    F = Mz (p̈r - g_z) + Bz (ṗr - ẋ0) + Kz (pr - x0)

so the controller integrates (14)-(16)::

    p̈r = Mz⁻¹ [F - Bz (ṗr - ẋ0) - Kz (pr - x0)] + g_z,   ṗr = ∫ p̈r dt,   pr = ∫ ṗr dt

(semi-implicit Euler at the control period). Mz, Bz, Kz are diagonal: given here by their
diagonals (shape (2,)). Mz must be positive (Mz⁻¹ exists) and, per axis, Bz and Kz not both zero.

Documented saturation: the reference is kept inside the reachable annulus
|l1 - l2| + margin <= |pr| <= l1 + l2 - margin. When (14)-(16) would leave it, pr is projected back
onto the boundary and the outward radial component of ṗr is removed; ``saturated`` counts those
samples. Thus the joint reference stays finite and away from the straight-arm singularity.
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.impedance.dynamics import L1, L2
from course_pkg.validation import as_float_array, positive

#: Margin (m) kept from the workspace boundary by the impedance reference.
WORKSPACE_MARGIN = 0.03


def _diag(name, value, positive_only=False):
    d = as_float_array(name, value, (2,))
    if positive_only and np.any(d <= 0):
        raise ValueError(f"{name} must be positive (the impedance mass must be invertible), got {d}")
    if np.any(d < 0):
        raise ValueError(f"{name} must be non-negative, got {d}")
    return d


def impedance_acceleration(F, p, dp, x0, dx0, Mz, Bz, Kz, gz=(0.0, 0.0)) -> np.ndarray:
    """p̈r of eq. (14), shape (2,) (m/s²). F (N), p (m), dp (m/s), x0 (m), dx0 (m/s), gz (m/s²):
    shape (2,); Mz (kg), Bz (N s/m), Kz (N/m): diagonals, shape (2,)."""
    f = as_float_array("F", F, (2,))
    pr, vr = as_float_array("p", p, (2,)), as_float_array("dp", dp, (2,))
    a0, v0 = as_float_array("x0", x0, (2,)), as_float_array("dx0", dx0, (2,))
    m = _diag("Mz", Mz, positive_only=True)
    b, k = _diag("Bz", Bz), _diag("Kz", Kz)
    g = as_float_array("gz", gz, (2,))
    return (f - b * (vr - v0) - k * (pr - a0)) / m + g


class ImpedanceController:
    """Eqs. (14)-(16) with state (pr, ṗr).

    x0 : constant rest point (m, shape (2,)) or a callable ``t -> (x0, dx0)``; p0 : the initial
    reference (m), normally the handle's position at start. l1, l2 : link lengths (m).
    """

    def __init__(self, Mz, Bz, Kz, gz=(0.0, 0.0), x0=(0.0, 0.0), p0=None, *, l1=L1, l2=L2,
                 dt: float = 1e-3, margin: float = WORKSPACE_MARGIN):
        self.Mz = _diag("Mz", Mz, positive_only=True)
        self.Bz, self.Kz = _diag("Bz", Bz), _diag("Kz", Kz)
        if np.any(self.Bz + self.Kz <= 0):
            raise ValueError(f"Bz and Kz must not both be zero on an axis (eq. 14 would not settle), got Bz={self.Bz}, Kz={self.Kz}")
        self.gz = as_float_array("gz", gz, (2,))
        if callable(x0):
            self.x0_fn = x0
        else:
            c = as_float_array("x0", x0, (2,))
            self.x0_fn = lambda t, c=(float(c[0]), float(c[1])): (c, (0.0, 0.0))
        self.l1, self.l2 = positive("l1", l1), positive("l2", l2)
        self.dt = positive("dt", dt)
        self.r_min = abs(self.l1 - self.l2) + positive("margin", margin)
        self.r_max = self.l1 + self.l2 - margin
        if p0 is None:
            raise ValueError("p0 must be given: the initial handle reference (m), shape (2,)")
        p = as_float_array("p0", p0, (2,))
        r = math.hypot(p[0], p[1])
        if not self.r_min <= r <= self.r_max:
            raise ValueError(f"p0 = {p} m is outside the usable workspace {self.r_min:.3f} <= |p| <= {self.r_max:.3f} m")
        self.p = [float(p[0]), float(p[1])]
        self.v = [0.0, 0.0]
        self.a = [0.0, 0.0]
        self.saturated = 0
        self._m = tuple(float(v) for v in self.Mz)
        self._b = tuple(float(v) for v in self.Bz)
        self._k = tuple(float(v) for v in self.Kz)
        self._g = tuple(float(v) for v in self.gz)

    def step(self, F, t: float):
        """Given the contact force F (N) at time t: returns the reference (pr, ṗr, p̈r) at t
        (tuples) and advances the state by dt. A non-finite F raises ``ValueError``."""
        f1, f2 = float(F[0]), float(F[1])
        if not (math.isfinite(f1) and math.isfinite(f2)):
            raise ValueError(f"F must be finite, got {F!r} at t = {t} s")
        (x01, x02), (v01, v02) = self.x0_fn(t)
        p, v, m, b, k, g = self.p, self.v, self._m, self._b, self._k, self._g
        a1 = (f1 - b[0] * (v[0] - v01) - k[0] * (p[0] - x01)) / m[0] + g[0]
        a2 = (f2 - b[1] * (v[1] - v02) - k[1] * (p[1] - x02)) / m[1] + g[1]
        out = ((p[0], p[1]), (v[0], v[1]), (a1, a2))
        dt = self.dt
        v[0] += dt * a1
        v[1] += dt * a2
        p[0] += dt * v[0]
        p[1] += dt * v[1]
        r = math.hypot(p[0], p[1])
        if r > self.r_max or r < self.r_min:
            self.saturated += 1
            target = self.r_max if r > self.r_max else self.r_min
            ux, uy = p[0] / r, p[1] / r
            p[0], p[1] = ux * target, uy * target
            vr = v[0] * ux + v[1] * uy
            if (vr > 0) == (target == self.r_max):
                v[0] -= vr * ux
                v[1] -= vr * uy
        return out


def joint_reference(p, dp, ddp, l1: float = L1, l2: float = L2, elbow: int = 1):
    """(θr, θ̇r, θ̈r) for a handle reference (p, ṗ, p̈) (m, m/s, m/s², each shape (2,)):
    θr = IK(p), θ̇r = J⁻¹ ṗ, θ̈r = J⁻¹ (p̈ - J̇ θ̇r). Raises ``ValueError`` if p is unreachable or
    the arm would be straight or folded there (J singular)."""
    from course_pkg.impedance.dynamics import inverse_kinematics

    th = inverse_kinematics(p, l1, l2, elbow)
    if abs(math.sin(th[1])) < 1e-6:
        raise ValueError(f"p = {p}: the arm is straight or folded there, J cannot be inverted")
    q = as_float_array("dp", dp, (2,)), as_float_array("ddp", ddp, (2,))
    out = joint_reference_fast(th, q[0], q[1], l1, l2)
    return th, np.array(out[0]), np.array(out[1])


def joint_reference_fast(th, dp, ddp, a, b):
    """θ̇r = J⁻¹ ṗ and θ̈r = J⁻¹(p̈ - J̇θ̇r) on floats, given θr = ``th``."""
    t1, t2 = th[0], th[1]
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    j11, j12, j21, j22 = -a * s1 - b * s12, -b * s12, a * c1 + b * c12, b * c12
    det = j11 * j22 - j12 * j21
    w1 = (j22 * dp[0] - j12 * dp[1]) / det
    w2 = (j11 * dp[1] - j21 * dp[0]) / det
    w12 = w1 + w2
    r1 = ddp[0] + a * c1 * w1 * w1 + b * c12 * w12 * w12
    r2 = ddp[1] + a * s1 * w1 * w1 + b * s12 * w12 * w12
    return (w1, w2), ((j22 * r1 - j12 * r2) / det, (j11 * r2 - j21 * r1) / det)


def ik_fast(x: float, y: float, a: float, b: float) -> tuple:
    """Inverse kinematics on floats, elbow branch θ2 >= 0 (no reachability check)."""
    c2 = (x * x + y * y - a * a - b * b) / (2 * a * b)
    c2 = 1.0 if c2 > 1.0 else (-1.0 if c2 < -1.0 else c2)
    t2 = math.acos(c2)
    return math.atan2(y, x) - math.atan2(b * math.sin(t2), a + b * c2), t2


def impedance_step(F, p, dp, x0, dx0, Mz, Bz, Kz, gz, dt: float):
    """One control period of the impedance law (14)-(16), without the workspace saturation of
    :class:`ImpedanceController`::

        p̈r = Mz⁻¹ [F - Bz (ṗr - ẋ0) - Kz (pr - x0)] + g_z          (14)
        ṗr ← ṗr + dt p̈r                                            (15)
        pr ← pr + dt ṗr   (with the new ṗr: semi-implicit Euler)     (16)

    F (N), p = pr (m), dp = ṗr (m/s), x0 (m), dx0 (m/s), gz (m/s²): shape (2,); Mz (kg), Bz (N s/m),
    Kz (N/m): the diagonals, shape (2,); dt (s). Returns ``(p̈r, ṗr_next, pr_next)``, arrays of
    shape (2,). Raises ``ValueError`` for Mz not positive, negative Bz or Kz, Bz and Kz both zero on
    an axis (eq. 14 would not settle), or dt not positive.
    """
    a = impedance_acceleration(F, p, dp, x0, dx0, Mz, Bz, Kz, gz)
    if np.any(np.asarray(Bz, dtype=float) + np.asarray(Kz, dtype=float) <= 0):
        raise ValueError(f"Bz and Kz must not both be zero on an axis (eq. 14 would not settle), got Bz={Bz}, Kz={Kz}")
    h = positive("dt", dt)
    v = np.asarray(dp, dtype=float) + h * a
    return a, v, np.asarray(p, dtype=float) + h * v

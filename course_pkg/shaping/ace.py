"""Section III.B, first and third parts of MMR-IS-ACE: the accelerator (eqs. 24-25) and the
contour-error compensation with the manipulability guard (eqs. 29-31), plus the 9th-order
polynomial fit of the compensation that gives its four derivatives (eq. 33)."""

from __future__ import annotations

import math

import numpy as np

from course_pkg.validation import as_float_array, non_negative, positive


def accelerator_alpha(T, t_n, f_alpha):
    """Time scale of eq. (24): ``alpha = T / (T + f_alpha t_n)``.

    ``T`` (s): duration of the command; ``t_n`` (s): the shaper's delay; ``f_alpha >= 0`` the
    adjustable gain (0: no acceleration). The accelerated command ``q_d(t / alpha)`` (eq. 25) lasts
    ``alpha T``; shaped, it ends ``alpha T + t_n``: see :func:`ace_delay`.
    """
    T = positive("T", T)
    t_n = non_negative("t_n", t_n)
    f = non_negative("f_alpha", f_alpha)
    return T / (T + f * t_n)


def ace_delay(T, t_n, f_alpha):
    """The delay left after accelerating (eq. 24-25) and shaping: ``alpha T + t_n - T`` (s)."""
    a = accelerator_alpha(T, t_n, f_alpha)
    return a * T + t_n - T


def manipulability(J):
    """Eq. (31): ``w* = sqrt(det(J J^T))`` of a Jacobian ``J`` (shape (m, n), m <= n). 0 at a
    singularity (a tiny negative determinant from rounding is clipped to 0)."""
    J = as_float_array("J", J)
    if J.ndim != 2 or J.shape[0] > J.shape[1]:
        raise ValueError(f"J must have shape (m, n) with m <= n, got {J.shape}")
    return math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))


def guarded_correction(dq, w_star, f_ce, m_s, mu=1.0):
    """Eq. (30): the joint correction actually applied.

    ``dq = q_sc - q_s`` (rad, shape (6,)); ``w_star`` the manipulability (eq. 31); ``f_ce >= 0`` the
    compensation gain; ``m_s > 0`` the threshold near a singularity; ``mu > 0``. Returns
    ``(w* mu / M_s) f_CE dq`` if ``w* < M_s``, else ``f_CE dq`` -- the correction fades to zero at a
    singular configuration instead of blowing up.
    """
    dq = as_float_array("dq", dq)
    w = non_negative("w_star", w_star)
    f = non_negative("f_ce", f_ce)
    ms = positive("m_s", m_s)
    mu = positive("mu", mu)
    return (w * mu / ms) * f * dq if w < ms else f * dq


def contour_compensation(arm, q_s, q_path, f_ce, m_s=1e-3, mu=1.0, damping=1e-3):
    """Eqs. (29)-(31) along a sampled shaped command.

    ``q_s`` (n, 6): the shaped (and accelerated) joint command; ``q_path`` (N, 6): the desired
    (unshaped) joint path. For each sample the contour error ``eps`` is the vector from the
    end-effector position ``X = FK(q_s)`` to the nearest point of the desired Cartesian path
    (eq. 29: ``X_c = X + eps``); one damped-least-squares inverse-kinematics step gives ``q_sc``, and
    eq. (30) scales ``q_sc - q_s`` by ``f_ce`` and by the manipulability guard (``m_s`` in m^3, the
    unit of ``sqrt(det(J J^T))`` for the 3x6 position Jacobian). Returns ``dq_c`` (n, 6) rad.
    """
    q_s = as_float_array("q_s", q_s)
    q_path = as_float_array("q_path", q_path)
    if q_s.ndim != 2 or q_s.shape[1] != arm.n or q_path.ndim != 2 or q_path.shape[1] != arm.n:
        raise ValueError(f"q_s and q_path must have shape (n, {arm.n})")
    non_negative("f_ce", f_ce)
    X_path = np.array([arm.end_effector(q)[:3, 3] for q in q_path])
    out = np.zeros_like(q_s)
    for k, q in enumerate(q_s):
        x = arm.end_effector(q)[:3, 3]
        j = int(np.argmin(np.sum((X_path - x) ** 2, axis=1)))
        eps = X_path[j] - x
        J = arm.position_jacobian(q)
        dq = J.T @ np.linalg.solve(J @ J.T + damping ** 2 * np.eye(3), eps)
        out[k] = guarded_correction(dq, manipulability(J), f_ce, m_s, mu)
    return out


def fit_compensation(t, dq_c, t_end):
    """Fit each joint's compensation ``dq_c`` (n, 6) on ``[0, t_end]`` with a 9th-order polynomial
    whose value, velocity and acceleration vanish at both ends (basis ``s^3 (1 - s)^3 s^j``,
    j = 0..3, s = t / t_end), so that adding it to the command starts and ends smoothly, and return it
    and its first four derivatives on ``t``: array (5, n, 6), zero outside ``[0, t_end]`` (eq. 33)."""
    t = as_float_array("t", t)
    dq = as_float_array("dq_c", dq_c)
    te = positive("t_end", t_end)
    inside = (t >= 0) & (t <= te)
    s = t[inside] / te
    bump = np.polynomial.Polynomial([0, 0, 0, 1]) * np.polynomial.Polynomial([1, -1]) ** 3
    basis = [bump * np.polynomial.Polynomial([0] * j + [1]) for j in range(4)]
    X = np.column_stack([b(s) for b in basis])
    coef, *_ = np.linalg.lstsq(X, dq[inside], rcond=None)  # (4, m)
    out = np.zeros((5,) + dq.shape)
    for order in range(5):
        Xd = np.column_stack([b.deriv(order)(s) if order else b(s) for b in basis]) / te ** order
        out[order][inside] = Xd @ coef
    return out

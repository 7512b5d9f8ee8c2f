"""§II-B and §VI-B: identification of the barycentric parameters φ (eqs. 3-5, 17).

Eq. (3) writes the model as linear in φ: Λ(θ, θ̇, θ̈) φ = τm (τd = 0 while identifying), with
the 2×9 regressor Λ = [Λ1 … Λ9]. Two entries are misprinted in the paper (errata, checked in
``tests/test_impedance_identification.py``: Λ φ must equal M θ̈ + H θ̇ + G + B):

* Λ2 = [θ̈1 + θ̈2, θ̈1 + θ̈2]ᵀ (printed ``θ̈1 + θ̈1`` in the second row);
* Λ6 = [sgn θ̇1, 0]ᵀ (printed ``sin(θ̇1)``).

Stacking n samples gives A φ = b (eq. 4) and φ̂ = (AᵀA)⁻¹Aᵀb (eq. 5). The excitation is the
paper's PD law (eq. 17) tracking two sinusoids of different frequencies.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array, positive

#: Gains of the identification PD law (eq. 17).
KP_ID = np.diag([100.0, 80.0])
KD_ID = np.diag([10.0, 8.0])


def regressor(theta, dtheta, ddtheta) -> np.ndarray:
    """Λ(θ, θ̇, θ̈) of eq. (3), errata fixed: shape (2, 9) for one state, (N, 2, 9) for N states.

    theta, dtheta, ddtheta : shape (2,) or (N, 2) (rad, rad/s, rad/s²).
    """
    t = as_float_array("theta", theta)
    w = as_float_array("dtheta", dtheta)
    a = as_float_array("ddtheta", ddtheta)
    single = t.ndim == 1
    for name, arr in (("theta", t), ("dtheta", w), ("ddtheta", a)):
        if arr.ndim not in (1, 2) or arr.shape[-1] != 2:
            raise ValueError(f"{name} must have shape (2,) or (N, 2), got {arr.shape}")
    if not (t.shape == w.shape == a.shape):
        raise ValueError(f"theta, dtheta, ddtheta must have the same shape, got {t.shape}, {w.shape}, {a.shape}")
    t, w, a = np.atleast_2d(t), np.atleast_2d(w), np.atleast_2d(a)
    n = t.shape[0]
    s2, c2 = np.sin(t[:, 1]), np.cos(t[:, 1])
    L = np.zeros((n, 2, 9))
    L[:, 0, 0] = a[:, 0]
    L[:, 0, 1] = L[:, 1, 1] = a[:, 0] + a[:, 1]
    L[:, 0, 2] = (2 * a[:, 0] + a[:, 1]) * c2 - (2 * w[:, 0] * w[:, 1] + w[:, 1] ** 2) * s2
    L[:, 1, 2] = a[:, 0] * c2 + w[:, 0] ** 2 * s2
    L[:, 0, 3] = np.sin(t[:, 0])
    L[:, 0, 4] = L[:, 1, 4] = np.sin(t[:, 0] + t[:, 1])
    L[:, 0, 5] = np.sign(w[:, 0])
    L[:, 1, 6] = np.sign(w[:, 1])
    L[:, 0, 7] = w[:, 0]
    L[:, 1, 8] = w[:, 1]
    return L[0] if single else L


def stack(theta, dtheta, ddtheta, tau) -> tuple[np.ndarray, np.ndarray]:
    """A (2N, 9) and b (2N,) of eq. (4) from N samples (theta … shape (N, 2), tau (N, 2) in N m)."""
    u = as_float_array("tau", tau, (None, 2))
    L = regressor(theta, dtheta, ddtheta)
    if L.ndim != 3 or L.shape[0] != u.shape[0]:
        raise ValueError(f"tau must have one row per state, got {u.shape[0]} rows for {L.shape[0] if L.ndim == 3 else 1} states")
    return L.reshape(-1, 9), u.reshape(-1)


def least_squares(A, b) -> np.ndarray:
    """φ̂ = (AᵀA)⁻¹ Aᵀ b (eq. 5), shape (9,). Raises ``ValueError`` if A is rank-deficient
    (the excitation does not excite every parameter)."""
    A_ = as_float_array("A", A, (None, 9))
    b_ = as_float_array("b", b, (A_.shape[0],))
    if np.linalg.matrix_rank(A_) < 9:
        raise ValueError("A must have full column rank 9: the data do not excite every parameter")
    return np.linalg.solve(A_.T @ A_, A_.T @ b_)


def excitation_reference(t, omega=(np.pi, 0.9 * np.pi)):
    """θr(t) of §VI-B and its first two derivatives: θri = π/4 [sin(ωi t - π/2) + 1].

    ``omega`` defaults to (π, 0.9π) rad/s (identification); §VI-C uses (0.5π, 0.45π).
    Returns (θr, θ̇r, θ̈r), each shape t.shape + (2,).
    """
    tt = as_float_array("t", t)
    w = as_float_array("omega", omega, (2,))
    ph = np.multiply.outer(tt, w) - np.pi / 2
    return (np.pi / 4 * (np.sin(ph) + 1), np.pi / 4 * w * np.cos(ph), -np.pi / 4 * w ** 2 * np.sin(ph))


def pd_torque(theta_r, dtheta_r, theta, dtheta, Kp=KP_ID, Kd=KD_ID) -> np.ndarray:
    """τm = Kp (θr - θ) + Kd (θ̇r - θ̇), eq. (17), shape (2,) (N m)."""
    e = as_float_array("theta_r", theta_r, (2,)) - as_float_array("theta", theta, (2,))
    de = as_float_array("dtheta_r", dtheta_r, (2,)) - as_float_array("dtheta", dtheta, (2,))
    return as_float_array("Kp", Kp, (2, 2)) @ e + as_float_array("Kd", Kd, (2, 2)) @ de


def smooth_derivatives(theta, dt: float, cutoff_hz: float = 8.0):
    """Offline θ, θ̇, θ̈ from sampled (quantised) angles: a zero-phase 4th-order Butterworth low-pass
    at ``cutoff_hz`` then central differences. Shapes (N, 2). Identification is offline, so a
    non-causal filter is allowed (the observers, which run in real time, cannot use one)."""
    from scipy.signal import butter, filtfilt

    x = as_float_array("theta", theta, (None, 2))
    h = positive("dt", dt)
    fc = positive("cutoff_hz", cutoff_hz)
    if fc >= 0.5 / h:
        raise ValueError(f"cutoff_hz must be below the Nyquist frequency {0.5 / h} Hz, got {fc}")
    b, a = butter(4, fc * 2 * h)
    xf = filtfilt(b, a, x, axis=0)
    v = np.gradient(xf, h, axis=0)
    return xf, v, np.gradient(v, h, axis=0)


def identify(theta_measured, tau_m, dt: float, cutoff_hz: float = 15.0, v_min: float = 0.1,
             trim: float = 0.5) -> np.ndarray:
    """φ̂ (shape (9,)) from a run: measured (quantised) angles (N, 2) rad and applied motor torques
    (N, 2) N m, sampled every ``dt`` s.

    θ̇, θ̈ come from :func:`smooth_derivatives` (zero-phase low-pass at ``cutoff_hz``); ``trim``
    seconds at each end (filter transients) are dropped, and so is each joint's equation while
    that joint is slower than ``v_min`` rad/s: there sgn(θ̇) is ambiguous (the joint sticks and
    chatters through zero velocity, which the Coulomb term cannot describe).
    """
    u = as_float_array("tau_m", tau_m, (None, 2))
    vmin = as_float_array("v_min", v_min, ())
    if vmin < 0:
        raise ValueError(f"v_min must be non-negative, got {float(vmin)}")
    t, w, a = smooth_derivatives(theta_measured, dt, cutoff_hz)
    if u.shape[0] != t.shape[0]:
        raise ValueError(f"tau_m must have one row per sample of theta_measured ({t.shape[0]}), got {u.shape[0]}")
    k = int(round(trim / dt))
    if t.shape[0] <= 2 * k + 20:
        raise ValueError(f"theta_measured is too short ({t.shape[0]} samples) for trim = {trim} s")
    sl = slice(k, t.shape[0] - k)
    A, b = stack(t[sl], w[sl], a[sl], u[sl])
    keep = (np.abs(w[sl]) > vmin).reshape(-1)
    return least_squares(A[keep], b[keep])

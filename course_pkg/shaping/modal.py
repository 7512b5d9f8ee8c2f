"""Section II.C: modal estimation by PolyMAX / the least-squares complex-frequency (LSCF) method,
eqs. (8)-(16), from frequency response functions (FRFs) of the link-side accelerations.

The model (8)-(9) is a common-denominator rational function in ``z = exp(j w dt)``:
``H_o(w) = B_o(z) / A(z)``, ``A(z) = sum_r alpha_r z^r`` with real coefficients (eq. 12) -- eq. (10)
prints ``Omega_r(w) = e^{j w dt}``; the basis is ``Omega_r(w) = e^{j w dt r}`` (the power r is lost).
The linearised least-squares error ``B_o - H_o A`` (eq. 13) is minimised for all outputs at once by
eliminating each numerator (the *reduced normal equations* of PolyMAX), with ``alpha_p = 1``. The
poles are the eigenvalues of the companion matrix of A (eq. 14; its first row is ``-alpha_{p-1} ...
-alpha_0`` for ``alpha_p = 1`` -- the printed matrix drops the minus signs), mapped to continuous
time by ``s = ln(z) / dt`` and to ``(w_n, zeta)`` by eq. (16).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from course_pkg.shaping.shapers import poles_to_modal
from course_pkg.validation import as_float_array, positive, positive_int


def companion_matrix(alpha) -> np.ndarray:
    """Companion matrix (eq. 14, signs restored) of ``A(z) = sum_r alpha_r z^r``: ``alpha`` has shape
    (p+1,) with ``alpha[p] != 0``; returns (p, p) whose eigenvalues are the roots of A."""
    a = as_float_array("alpha", alpha)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"alpha must have shape (p+1,) with p >= 1, got {a.shape}")
    if a[-1] == 0:
        raise ValueError("alpha[p] (the leading coefficient) must be non-zero")
    p = a.size - 1
    C = np.zeros((p, p))
    C[0, :] = -a[-2::-1] / a[-1]
    C[1:, :-1] = np.eye(p - 1)
    return C


def modes_from_denominator(alpha, dt):
    """Natural frequencies (Hz) and damping ratios of the denominator ``alpha`` (shape (p+1,), real,
    z-domain, sampling period ``dt`` s): companion-matrix eigenvalues ``z`` (eqs. 14-15),
    ``s = ln(z) / dt``, then eq. (16). Only poles with positive imaginary part (one per complex pair)
    are returned, sorted by frequency: ``(freq_hz, zeta)``, arrays of shape (m,)."""
    h = positive("dt", dt)
    z = np.linalg.eigvals(companion_matrix(alpha))
    z = z[np.abs(z) > 0]
    s = np.log(z.astype(complex)) / h
    s = s[s.imag > 1e-9]
    if s.size == 0:
        return np.zeros(0), np.zeros(0)
    f, zeta = poles_to_modal(s)
    order = np.argsort(f)
    return f[order], zeta[order]


def lscf(freq_hz, frf, order: int, f_max=None):
    """Common-denominator LSCF fit of order ``order`` (eqs. 8-13).

    ``freq_hz`` shape (Nf,); ``frf`` complex, shape (Nf,) or (Nf, No) (several outputs / references
    sharing the poles). ``f_max`` (Hz, default the highest frequency) sets ``dt = 1 / (2 f_max)``
    (eq. 11 with f0 = 0). Returns ``(alpha (p+1,), dt)``.
    """
    f = as_float_array("freq_hz", freq_hz)
    if f.ndim != 1 or f.size < 4 or np.any(f < 0):
        raise ValueError("freq_hz must be a 1-D array of at least 4 non-negative frequencies")
    H = np.asarray(frf, dtype=complex)
    if H.ndim == 1:
        H = H[:, None]
    if H.ndim != 2 or H.shape[0] != f.size or not np.all(np.isfinite(H)):
        raise ValueError(f"frf must be finite with shape ({f.size},) or ({f.size}, No), got {np.shape(frf)}")
    p = positive_int("order", order)
    fm = float(f.max()) if f_max is None else positive("f_max", f_max)
    dt = 1.0 / (2 * fm)
    Om = np.exp(1j * 2 * math.pi * f[:, None] * dt * np.arange(p + 1)[None, :])  # (Nf, p+1)
    R = np.real(Om.conj().T @ Om)
    Rinv = np.linalg.pinv(R)
    Mred = np.zeros((p + 1, p + 1))
    for o in range(H.shape[1]):
        Y = -H[:, o:o + 1] * Om
        S = np.real(Om.conj().T @ Y)
        T = np.real(Y.conj().T @ Y)
        Mred += T - S.T @ Rinv @ S
    alpha = np.empty(p + 1)
    alpha[p] = 1.0
    alpha[:p] = np.linalg.lstsq(Mred[:p, :p], -Mred[:p, p], rcond=None)[0]
    return alpha, dt


@dataclass
class StabilisationDiagram:
    """Poles for each model order: rows of ``(order, freq_hz, zeta, stable)``."""

    orders: np.ndarray
    freq_hz: np.ndarray
    zeta: np.ndarray
    stable: np.ndarray


def stabilisation_diagram(freq_hz, frf, max_order: int = 40, min_order: int = 2, f_tol: float = 0.01,
                          z_tol: float = 0.05, band=None) -> StabilisationDiagram:
    """Fit orders ``min_order..max_order`` and mark a pole *stable* when a pole of the previous order lies
    within ``f_tol`` (relative) in frequency and ``z_tol`` (relative) in damping. Only poles with
    0 < zeta < 1 inside ``band`` (Hz, default the FRF's range) are kept."""
    f = as_float_array("freq_hz", freq_hz)
    lo, hi = (f.min(), f.max()) if band is None else band
    rows, prev = [], None
    for p in range(positive_int("min_order", min_order), positive_int("max_order", max_order) + 1):
        alpha, dt = lscf(f, frf, p)
        fp, zp = modes_from_denominator(alpha, dt)
        keep = (fp >= lo) & (fp <= hi) & (zp > 0) & (zp < 1)
        fp, zp = fp[keep], zp[keep]
        for fi, zi in zip(fp, zp):
            ok = False
            if prev is not None and prev[0].size:
                j = np.argmin(np.abs(prev[0] - fi))
                ok = abs(prev[0][j] - fi) <= f_tol * fi and abs(prev[1][j] - zi) <= z_tol * zi
            rows.append((p, fi, zi, ok))
        prev = (fp, zp)
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    return StabilisationDiagram(arr[:, 0].astype(int), arr[:, 1], arr[:, 2], arr[:, 3].astype(bool))


def select_modes(diagram: StabilisationDiagram, min_count: int = 5, f_tol: float = 0.01, max_zeta: float = 0.5):
    """Physical modes from a stabilisation diagram: clusters of stable poles (within ``f_tol`` in
    frequency) that appear at ``min_count`` orders or more. Returns ``(freq_hz, zeta)``, the medians of
    each cluster, sorted by frequency."""
    sel = diagram.stable & (diagram.zeta < max_zeta)
    f, z = diagram.freq_hz[sel], diagram.zeta[sel]
    order = np.argsort(f)
    f, z = f[order], z[order]
    out_f, out_z, start = [], [], 0
    for i in range(1, f.size + 1):
        if i == f.size or f[i] - f[i - 1] > f_tol * f[i - 1]:
            if i - start >= min_count:
                out_f.append(float(np.median(f[start:i])))
                out_z.append(float(np.median(z[start:i])))
            start = i
    return np.array(out_f), np.array(out_z)


def estimate_frf(u, y, dt, nperseg: int = 2048):
    """H1 estimate of the FRF matrix from inputs ``u`` (n, Ni) to outputs ``y`` (n, No) sampled every
    ``dt`` s: ``H(f) = S_yu(f) S_uu(f)^-1`` (Welch averages, Hann window). Returns ``(freq_hz (Nf,),
    H (Nf, No, Ni))``."""
    u = as_float_array("u", u)
    y = as_float_array("y", y)
    if u.ndim == 1:
        u = u[:, None]
    if y.ndim == 1:
        y = y[:, None]
    if u.shape[0] != y.shape[0]:
        raise ValueError(f"u and y must have the same number of samples, got {u.shape[0]} and {y.shape[0]}")
    fs = 1.0 / positive("dt", dt)
    ni, no = u.shape[1], y.shape[1]
    f, _ = signal.csd(u[:, 0], u[:, 0], fs=fs, nperseg=nperseg)
    Suu = np.empty((f.size, ni, ni), dtype=complex)
    Syu = np.empty((f.size, no, ni), dtype=complex)
    for a in range(ni):
        for b in range(ni):
            Suu[:, a, b] = signal.csd(u[:, b], u[:, a], fs=fs, nperseg=nperseg)[1]
        for o in range(no):
            Syu[:, o, a] = signal.csd(u[:, a], y[:, o], fs=fs, nperseg=nperseg)[1]
    H = Syu @ np.linalg.inv(Suu)
    return f, H


def visible_modes(A, B, C, band, threshold: float = 0.05):
    """The modes of a linear model ``x' = A x + B u, y = C x`` inside ``band`` (Hz) whose contribution to
    some FRF peak is at least ``threshold`` of the largest: ``(freq_hz, zeta)``. Used to score an
    estimate only against the modes that the FRFs can show."""
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    up = lam.imag > 1e-6
    f, z = poles_to_modal(lam[up])
    inband = (f >= band[0]) & (f <= band[1])
    strength = []
    for i in np.flatnonzero(up):
        residue = (C @ V[:, i:i + 1]) @ (W[i:i + 1, :] @ B)
        strength.append(np.abs(residue).max() / max(abs(lam[i].real), 1e-12))
    strength = np.array(strength)
    keep = inband & (strength >= threshold * strength[inband].max())
    order = np.argsort(f[keep])
    return f[keep][order], z[keep][order]


def score(est_f, est_z, true_f, true_z):
    """For each true mode, the nearest estimate: relative errors ``(|df|/f, |dzeta|/zeta)`` arrays."""
    est_f, est_z = np.asarray(est_f), np.asarray(est_z)
    ef, ez = [], []
    for f, z in zip(true_f, true_z):
        if est_f.size == 0:
            ef.append(np.inf)
            ez.append(np.inf)
            continue
        j = int(np.argmin(np.abs(est_f - f)))
        ef.append(abs(est_f[j] - f) / f)
        ez.append(abs(est_z[j] - z) / z)
    return np.array(ef), np.array(ez)

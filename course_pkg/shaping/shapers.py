"""Section III: input shapers (conventional ZV/ZVD/EI, FMIS-ZV, robust and multi-mode shapers), the
residual vibration they leave (eqs. 20-23), and shaping a sampled command and its derivatives
(eq. 32).

A *shaper* is a pair ``(amplitudes, times)`` of 1-D float arrays (amplitudes dimensionless, times in
s, sorted, first time 0, amplitudes summing to 1). Shaping a command convolves it with the train of
impulses ``sum_i A_i delta(t - t_i)``: the shaped command is ``sum_i A_i u(t - t_i)``, which ends
``t_N`` (the shaper's *delay*) after the original one.

All designs assume the second-order mode of eq. (17) with natural frequency ``freq_hz`` (Hz) and
damping ratio ``zeta`` in (0, 1); the damped period is ``T_d = 1 / (freq_hz * sqrt(1 - zeta**2))``.
"""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np
from scipy import optimize, signal

from course_pkg.validation import as_float_array, in_open_interval, positive

#: Two impulse times closer than this (s) are merged into one impulse by :func:`convolve_shapers`.
TIME_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def _mode(freq_hz, zeta) -> tuple[float, float, float]:
    """(omega_n rad/s, zeta, damped period s) of a validated mode."""
    f = positive("freq_hz", freq_hz)
    z = in_open_interval("zeta", zeta, 0.0, 1.0)
    wn = 2 * math.pi * f
    td = 2 * math.pi / (wn * math.sqrt(1 - z * z))
    return wn, z, td


def as_shaper(shaper, name: str = "shaper") -> tuple[np.ndarray, np.ndarray]:
    """Validate a shaper ``(amplitudes, times)``: equal-length 1-D finite arrays, times >= 0 sorted."""
    try:
        amps, times = shaper
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (amplitudes, times), got {type(shaper).__name__}") from None
    a = as_float_array(f"{name} amplitudes", amps)
    t = as_float_array(f"{name} times", times)
    if a.ndim != 1 or t.ndim != 1 or a.size != t.size or a.size == 0:
        raise ValueError(f"{name} must hold two 1-D arrays of the same non-zero length, got shapes {a.shape}, {t.shape}")
    if np.any(t < -TIME_TOL):
        raise ValueError(f"{name} times must be non-negative, got min {t.min()}")
    if np.any(np.diff(t) < -TIME_TOL):
        raise ValueError(f"{name} times must be sorted ascending")
    return a, t


def _robustness(r_t, name: str = "r_t") -> int:
    if isinstance(r_t, (bool, np.bool_)) or not isinstance(r_t, Integral):
        raise ValueError(f"{name} must be a non-negative integer, got {r_t!r}")
    if r_t < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {r_t}")
    return int(r_t)


def shaper_delay(shaper) -> float:
    """The delay (s) a shaper adds to a command: its last impulse time minus its first."""
    a, t = as_shaper(shaper)
    return float(t[-1] - t[0])


# --------------------------------------------------------------------------------------------
# conventional shapers (section III.A)
# --------------------------------------------------------------------------------------------
def zv_shaper(freq_hz, zeta):
    """Zero-vibration shaper: the two-impulse solution of the constraints (23) with t_1 = 0, sum A = 1.

    ``K = exp(-zeta pi / sqrt(1 - zeta^2))``; amplitudes ``[1, K] / (1 + K)`` at times ``[0, T_d / 2]``.
    Returns ``(amplitudes, times)``, shapes (2,), times in s.
    """
    wn, z, td = _mode(freq_hz, zeta)
    k = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    return np.array([1.0, k]) / (1 + k), np.array([0.0, td / 2])


def zvd_shaper(freq_hz, zeta):
    """Zero-vibration-and-derivative shaper: the ZV constraints (23) plus their derivative (28)
    (robustness type 1): amplitudes ``[1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d/2, T_d]``. It equals the
    ZV shaper convolved with itself."""
    wn, z, td = _mode(freq_hz, zeta)
    k = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    return np.array([1.0, 2 * k, k * k]) / (1 + k) ** 2, np.array([0.0, td / 2, td])


def derivative_constraints(shaper, freq_hz, zeta):
    """The two sums of eq. (28) -- the derivatives of the constraints (23) with respect to the
    frequency, up to a common factor: ``sum_i A_i t_i exp(-zeta w (t_N - t_i)) (sin, cos)(w_d t_i)``.
    Both vanish for a shaper of robustness type >= 1 (e.g. ZVD). Returns ``(S1, C1)`` (s)."""
    amps, times = as_shaper(shaper)
    wn, z, _ = _mode(freq_hz, zeta)
    wd = wn * math.sqrt(1 - z * z)
    decay = np.exp(-z * wn * (times[-1] - times))
    return (float(np.sum(amps * times * decay * np.sin(wd * times))),
            float(np.sum(amps * times * decay * np.cos(wd * times))))


def _cs(amps, times, w, z):
    """The two sums of eq. (23) at frequency w (rad/s) for damping z, scaled by exp(-z w (t_N - t_i))."""
    wd = w * math.sqrt(1 - z * z)
    decay = np.exp(-z * w * (times[-1] - times))
    return np.sum(amps * decay * np.cos(wd * times)), np.sum(amps * decay * np.sin(wd * times))


def ei_shaper(freq_hz, zeta, v_tol=0.05):
    """Extra-insensitive shaper (three impulses): residual vibration ``v_tol`` at the design frequency,
    with zero slope there (the top of the hump), and zero vibration at two frequencies either side.

    For zeta -> 0 this is the closed form ``[(1+V)/4, (1-V)/2, (1+V)/4]`` at ``[0, T/2, T]``; for a
    damped mode the six conditions are solved numerically (scipy ``fsolve``) from that start.
    Returns ``(amplitudes, times)``, shapes (3,).
    """
    wn, z, td = _mode(freq_hz, zeta)
    v = in_open_interval("v_tol", v_tol, 0.0, 1.0)

    def unpack(x):
        a1, a2, t2, t3, wlo, whi = x
        return np.array([a1, a2, 1 - a1 - a2]), np.array([0.0, t2, t3]) * td, wlo * wn, whi * wn

    def equations(x):
        amps, times, wlo, whi = unpack(x)
        c_lo, s_lo = _cs(amps, times, wlo, z)
        c_hi, s_hi = _cs(amps, times, whi, z)
        c, s = _cs(amps, times, wn, z)
        # d/dw of C and S at wn (analytic), for the zero slope of V = hypot(C, S) at the hump
        sq = math.sqrt(1 - z * z)
        decay = np.exp(-z * wn * (times[-1] - times))
        ph = wn * sq * times
        dc = np.sum(amps * decay * (-z * (times[-1] - times) * np.cos(ph) - sq * times * np.sin(ph)))
        ds = np.sum(amps * decay * (-z * (times[-1] - times) * np.sin(ph) + sq * times * np.cos(ph)))
        return [math.hypot(c, s) - v, (c * dc + s * ds) / td, c_lo, s_lo, c_hi, s_hi]

    # start from the undamped closed form and follow the solution as zeta grows (continuation), so
    # that the branch stays the one whose hump sits at the design frequency
    r = math.acos(-(1 - v) / (1 + v)) / math.pi  # undamped zero-vibration frequencies, in units of wn
    x = np.array([(1 + v) / 4, (1 - v) / 2, 0.5, 1.0, r, 2 - r])
    target = z
    for z in np.linspace(0.0, target, max(2, int(math.ceil(target / 0.01)) + 1))[1:]:
        td = 2 * math.pi / (wn * math.sqrt(1 - z * z))
        x, info, ier, msg = optimize.fsolve(equations, x, full_output=True, xtol=1e-13)
        amps, times, _, _ = unpack(x)
        if ier != 1 or np.max(np.abs(equations(x))) > 1e-8 or np.any(amps <= 0) or np.any(np.diff(times) <= 0):
            raise ValueError(f"zeta={target}: no positive three-impulse EI shaper found (lost at zeta={z:.3f})")
    amps, times, _, _ = unpack(x)
    return amps, times


# --------------------------------------------------------------------------------------------
# FMIS-ZV, robust and multi-mode shapers (section III.B)
# --------------------------------------------------------------------------------------------
def fmis_zv_shaper(freq_hz, zeta, dt):
    """Full-order modified input shaper with zero vibration, eq. (26).

    ``N`` impulses (N the largest integer strictly less than ``2 dT / dt``) of amplitudes
    ``K^(i-1) / (1 + M)``, ``K = exp(-2 zeta pi / (N sqrt(1 - zeta^2)))``, ``M = K + ... + K^(N-1)``, at
    times ``(i - 1) 2 dT / N``. The residual vibration (23) vanishes exactly when ``2 dT = T_d``, the
    damped period: the shaper spans ``(N - 1) T_d / N``, about one damped period (for N = 2 it is ZV).

    ``dt`` (s) is the sampling period; it must be below ``T_d / 2`` so that N >= 2.
    Returns ``(amplitudes, times)``, shapes (N,).
    """
    wn, z, td = _mode(freq_hz, zeta)
    h = positive("dt", dt)
    ratio = td / h
    n = math.ceil(ratio - 1e-9) - 1  # the largest integer strictly below T_d / dt
    if n < 2:
        raise ValueError(f"dt={h} s is larger than the shaper's spacing: FMIS-ZV needs dt < T_d/2 = {td / 2:.4g} s")
    k = math.exp(-2 * z * math.pi / (n * math.sqrt(1 - z * z)))
    powers = k ** np.arange(n)
    return powers / powers.sum(), np.arange(n) * td / n


def convolve_shapers(a, b):
    """The convolution of two shapers: every pair of impulses gives one at the summed time with the
    product amplitude; impulses closer than ``TIME_TOL`` are merged. Returns ``(amplitudes, times)``."""
    a_amp, a_t = as_shaper(a, "a")
    b_amp, b_t = as_shaper(b, "b")
    amps = np.outer(a_amp, b_amp).ravel()
    times = np.add.outer(a_t, b_t).ravel()
    order = np.argsort(times, kind="stable")
    amps, times = amps[order], times[order]
    new_group = np.concatenate([[True], np.diff(times) > TIME_TOL])
    idx = np.cumsum(new_group) - 1
    out_amp = np.bincount(idx, weights=amps)
    out_t = times[new_group]
    return out_amp, out_t


def robust_shaper(base, r_t):
    """Robust shaper of robustness type ``r_t`` (eq. 28 and Table I): ``r_t + 1`` convolved copies of
    ``base``. Each extra copy adds one more derivative of the constraints (23) set to zero (ZV
    convolved with itself is ZVD), and one more ``shaper_delay(base)`` of delay."""
    amps, times = as_shaper(base, "base")
    n = _robustness(r_t)
    out = (amps, times)
    for _ in range(n):
        out = convolve_shapers(out, (amps, times))
    return out


def discretize(shaper, dt) -> np.ndarray:
    """The shaper as a sequence of sample weights on the grid ``k dt`` (shape (K,)): an impulse at a time
    between two samples is split between them in proportion (linear interpolation of the command)."""
    amps, times = as_shaper(shaper)
    h = positive("dt", dt)
    pos = times / h
    k = np.floor(pos + 1e-9).astype(int)
    frac = np.clip(pos - k, 0.0, 1.0)
    frac[frac < 1e-9] = 0.0
    seq = np.zeros(k.max() + 2)
    np.add.at(seq, k, amps * (1 - frac))
    np.add.at(seq, k + 1, amps * frac)
    while seq.size > 1 and seq[-1] == 0.0:
        seq = seq[:-1]
    return seq


def _from_sequence(seq, dt):
    nz = np.flatnonzero(seq)
    return seq[nz].copy(), nz * dt


def multimode_shaper(modes, r_t, dt):
    """Multi-mode robust input shaper, the algorithm of Table I.

    ``modes``: sequence of ``(freq_hz, zeta)``; ``r_t``: robustness type, one integer for all modes or
    one per mode. For each mode the FMIS-ZV shaper (26) on sampling period ``dt`` is convolved
    ``r_t + 1`` times (Table I cites (25); it is (26)), and the modes' shapers are convolved together.
    The result lives on the sample grid ``k dt`` (an impulse between samples is split between its two
    neighbours), so that its size stays that of a filter of length ``delay / dt``.
    Returns ``(amplitudes, times)``.
    """
    try:
        mode_list = [tuple(m) for m in modes]
    except TypeError:
        raise ValueError("modes must be a sequence of (freq_hz, zeta) pairs") from None
    if not mode_list or any(len(m) != 2 for m in mode_list):
        raise ValueError(f"modes must be a non-empty sequence of (freq_hz, zeta) pairs, got {modes!r}")
    h = positive("dt", dt)
    if isinstance(r_t, (list, tuple, np.ndarray)):
        r_list = [_robustness(r, "r_t") for r in r_t]
        if len(r_list) != len(mode_list):
            raise ValueError(f"r_t must be one integer or one per mode ({len(mode_list)}), got {len(r_list)}")
    else:
        r_list = [_robustness(r_t)] * len(mode_list)
    seq = np.array([1.0])
    for (f, z), r in zip(mode_list, r_list):
        base = discretize(fmis_zv_shaper(f, z, h), h)
        mode_seq = base
        for _ in range(r):
            mode_seq = np.convolve(mode_seq, base)
        seq = np.convolve(seq, mode_seq)  # direct (exact) convolution: FFT noise would swamp the tiny tail
    seq /= seq.sum()
    return _from_sequence(seq, h)


# --------------------------------------------------------------------------------------------
# residual vibration (eqs. 20-23)
# --------------------------------------------------------------------------------------------
def residual_vibration(shaper, freq_hz, zeta):
    """Residual vibration after the last impulse, as a fraction of that of a single unit impulse
    (eqs. 20-22): ``V = exp(-zeta w t_N) sqrt(C^2 + S^2)`` with
    ``C, S = sum_i A_i exp(zeta w t_i) (cos, sin)(w sqrt(1 - zeta^2) t_i)``.

    ``freq_hz`` (Hz) may be a scalar or an array (a sensitivity curve); ``zeta`` in [0, 1) (an
    undamped plant, zeta = 0, is allowed here). Returns a float or an array of the shape of freq_hz.
    """
    amps, times = as_shaper(shaper)
    f = as_float_array("freq_hz", freq_hz)
    if np.any(f <= 0):
        raise ValueError(f"freq_hz must be positive, got min {f.min()}")
    z = float(zeta) if isinstance(zeta, (int, float, np.floating, np.integer)) and not isinstance(zeta, bool) else None
    if z is None or not math.isfinite(z) or not 0.0 <= z < 1.0:
        raise ValueError(f"zeta must be a real number in [0, 1), got {zeta!r}")
    w = 2 * math.pi * np.atleast_1d(f)[:, None]
    wd = w * math.sqrt(1 - z * z)
    decay = np.exp(-z * w * (times[-1] - times)[None, :])
    c = np.sum(amps * decay * np.cos(wd * times), axis=1)
    s = np.sum(amps * decay * np.sin(wd * times), axis=1)
    v = np.hypot(c, s)
    return float(v[0]) if f.ndim == 0 else v.reshape(f.shape)


# --------------------------------------------------------------------------------------------
# shaping sampled commands (section IV, eq. 32)
# --------------------------------------------------------------------------------------------
def _check_dt_vs_spacing(times, h):
    if times.size > 1:
        spacing = float(np.min(np.diff(times)))
        if spacing < h * (1 - 1e-6):
            raise ValueError(f"dt={h} s is larger than the shaper's spacing ({spacing:.4g} s): "
                             "impulses would fall into the same sample")


def shape(command, shaper, dt):
    """Convolve a sampled command with a shaper: ``y(t) = sum_i A_i u(t - t_i)``.

    ``command``: shape (n,) or (n, m) (m joints), sampled every ``dt`` s from t = 0; before t = 0 it is
    held at its first value and after the end at its last, so the result (shape (n + d, ...), with d
    the shaper's delay in samples) ends at rest. An impulse time between two samples is split between
    its neighbours (linear interpolation). ``dt`` must not exceed the smallest impulse spacing.
    """
    u = as_float_array("command", command)
    if u.ndim not in (1, 2) or u.shape[0] < 1:
        raise ValueError(f"command must have shape (n,) or (n, m), got {u.shape}")
    amps, times = as_shaper(shaper)
    h = positive("dt", dt)
    _check_dt_vs_spacing(times, h)
    seq = discretize((amps, times), h)
    d = seq.size - 1
    first = u[0]
    padded = np.concatenate([u, np.repeat(u[-1:], d, axis=0)], axis=0) - first
    kernel = seq if u.ndim == 1 else seq[:, None]
    out = signal.oaconvolve(padded, kernel, axes=0)[: u.shape[0] + d] if seq.size > 1 else padded * seq[0]
    return out + first * float(np.sum(seq))


def shaped_derivatives(derivatives, shaper, dt):
    """The shaped command and its derivatives, each shaped by the same convolution (eq. 32): the
    derivative of ``u * shaper`` is ``u' * shaper``, so no numerical differentiation is needed.

    ``derivatives``: shape (k, n) or (k, n, m): ``derivatives[j]`` is the j-th time derivative of the
    command (for an accelerated command ``q_d(t / alpha)`` it already carries the ``alpha^-j`` factor
    of eq. 32, see :func:`course_pkg.shaping.ace.accelerate`). Returns an array (k, n + d, ...).
    """
    d = as_float_array("derivatives", derivatives)
    if d.ndim not in (2, 3):
        raise ValueError(f"derivatives must have shape (k, n) or (k, n, m), got {d.shape}")
    return np.stack([shape(d[j], shaper, dt) for j in range(d.shape[0])])


def poles_to_modal(poles):
    """Natural frequency (Hz) and damping ratio of continuous-time poles (eq. 16):
    ``lambda = -zeta w_n +/- i w_n sqrt(1 - zeta^2)`` gives ``w_n = |lambda|``, ``zeta = -Re(lambda) / |lambda|``.

    ``poles``: complex array-like, shape (n,). Returns ``(freq_hz, zeta)``, arrays of shape (n,).
    """
    try:
        p = np.atleast_1d(np.asarray(poles, dtype=complex))
    except (TypeError, ValueError):
        raise ValueError("poles must be complex numbers") from None
    if p.ndim != 1 or p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be a non-empty 1-D array of finite complex numbers, got {poles!r}")
    mag = np.abs(p)
    if np.any(mag == 0):
        raise ValueError("poles must be non-zero (a pole at 0 has no damping ratio)")
    return mag / (2 * math.pi), -p.real / mag

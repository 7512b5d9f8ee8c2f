"""Section 3.3: the five resampling schemes the paper compares (after Li, Bolić and Djurić, its [7]).

Each ``f(weights, rng) -> indices`` returns an int array of ``len(weights)`` parent indices. With
normalised weights w_i, N particles and cumulative sums C_i = w_1 + … + w_i, parent i is chosen
by every point u with C_{i−1} ≤ u < C_i; the schemes differ only in how the N points are drawn:

* multinomial: N independent uniforms (offspring counts multinomial, Var n_i = N w_i (1 − w_i));
* stratified: one uniform in each stratum [k/N, (k+1)/N);
* systematic: one uniform u, points (k + u)/N: n_i is ⌊N w_i⌋ or ⌈N w_i⌉;
* residual: ⌊N w_i⌋ copies of each, then the R = N − Σ⌊N w_i⌋ left over drawn multinomially from the
  residuals N w_i − ⌊N w_i⌋ (filterpy's ``residual_resample`` uses w_i − ⌊N w_i⌋: its issue 290);
* RSR, residual-systematic (Bolić et al. 2004): one pass over the particles,
  n_i = ⌊N (w_i − U_i)⌋ + 1, U_{i+1} = U_i + n_i / N − w_i, U_1 = u / N. No search, no sorting:
  it was designed for hardware (the paper's FPGA). Its counts equal systematic resampling's with
  the same u, which :func:`rsr_counts` (the loop) and the tests show.

All are vectorised. Stratified and systematic count the points that fall in each interval
[C_{i−1}, C_{i}) in closed form, O(N), instead of searching each point
(``*_counts_fast``; the searching forms ``*_indices`` are kept as references and give the same
counts), then ``np.repeat`` turns counts into (sorted) indices. Weights are validated by
:func:`check_weights`.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float, as_float_array

METHODS = ("multinomial", "stratified", "systematic", "residual", "rsr")


def check_weights(weights) -> np.ndarray:
    """``weights`` as a normalised float array (N,), or ``ValueError`` naming ``weights``.

    Rejected: not 1-D, empty, NaN or infinite entries, negative entries, all zero.
    """
    try:
        w = np.asarray(weights, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"weights must be numeric, got {type(weights).__name__}") from None
    if w.ndim != 1:
        raise ValueError(f"weights must be a 1-D array, got shape {w.shape}")
    if w.size == 0:
        raise ValueError("weights must not be empty")
    if not np.all(np.isfinite(w)):
        raise ValueError("weights must be finite (no NaN or inf)")
    if np.any(w < 0):
        raise ValueError(f"weights must be non-negative, got a minimum of {w.min():.6g}")
    total = w.sum()
    if not total > 0:
        raise ValueError("weights must not all be zero")
    return w / total


def _check_rng(rng):
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def _cumsum(w):
    c = np.cumsum(w)
    c[-1] = 1.0                 # round-off: every point u < 1 must find a parent
    return c


def _select(w, points) -> np.ndarray:
    """Parent of each point in [0, 1): the i with C_{i−1} ≤ u < C_i."""
    idx = np.searchsorted(_cumsum(w), points, side="right")
    return np.minimum(idx, len(w) - 1).astype(np.intp)


def counts_to_indices(counts) -> np.ndarray:
    """Parent indices (sorted) with ``counts[i]`` copies of i."""
    c = np.asarray(counts)
    return np.repeat(np.arange(len(c), dtype=np.intp), c)


def multinomial_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Multinomial resampling: N independent draws from the weights.

    Drawn as counts (``Generator.multinomial``, O(N)) rather than N uniforms searched in the
    cumulative sums (O(N log N), cache-unfriendly); the indices come out sorted, which changes
    nothing for a particle filter.
    """
    w = check_weights(weights)
    return counts_to_indices(_check_rng(rng).multinomial(len(w), w))


def _scaled_cumsum(w) -> np.ndarray:
    """N·C_i (i = 1..N), the last pinned to exactly N."""
    x = np.cumsum(w)
    x *= len(w)
    x[-1] = len(w)
    return x


def stratified_indices(weights, u) -> np.ndarray:
    """Stratified resampling for given ``u`` (N,) in [0, 1): points (k + u_k)/N, searched in C."""
    w = check_weights(weights)
    n = len(w)
    u = as_float_array("u", u, (n,))
    if np.any((u < 0) | (u >= 1)):
        raise ValueError("u must lie in [0, 1)")
    return _select(w, (np.arange(n) + u) / n)


def _diff0(a: np.ndarray) -> np.ndarray:
    """np.diff(a, prepend=0) with one allocation."""
    out = np.empty_like(a)
    out[0] = a[0]
    np.subtract(a[1:], a[:-1], out=out[1:])
    return out


def _stratified_counts(w: np.ndarray, uu: np.ndarray) -> np.ndarray:
    x = _scaled_cumsum(w)
    k0 = x.astype(np.int64)                       # ⌊N C_i⌋ (x ≥ 0)
    x -= k0                                       # the fraction of the stratum holding C_i below it
    k0 += uu[k0] < x
    return _diff0(k0)


def stratified_counts_fast(weights, u) -> np.ndarray:
    """The counts of :func:`stratified_indices` without a search, O(N).

    The number of points (k + u_k)/N below c is ⌊Nc⌋ (every stratum wholly below c) plus one if
    the stratum that contains c has its point below it: u_{⌊Nc⌋} < Nc − ⌊Nc⌋. So
    n_i = count(C_i) − count(C_{i−1}).
    """
    w = check_weights(weights)
    n = len(w)
    uu = np.empty(n + 1)
    uu[:n] = as_float_array("u", u, (n,))
    uu[n] = 1.0                                   # C_N = 1: no partial stratum above it
    return _stratified_counts(w, uu)


def stratified_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Stratified resampling: point k uniform in [k/N, (k+1)/N) (counted, O(N): see
    :func:`stratified_counts_fast`; indices sorted)."""
    w = check_weights(weights)
    n = len(w)
    uu = np.empty(n + 1)
    _check_rng(rng).random(out=uu[:n])
    uu[n] = 1.0
    return counts_to_indices(_stratified_counts(w, uu))


def systematic_indices(weights, u) -> np.ndarray:
    """Systematic resampling for a given offset ``u`` in [0, 1): points (k + u)/N."""
    w = check_weights(weights)
    u = as_float("u", u)
    if not 0 <= u < 1:
        raise ValueError(f"u must be in [0, 1), got {u}")
    n = len(w)
    return _select(w, (np.arange(n) + u) / n)


def systematic_counts_fast(weights, u) -> np.ndarray:
    """The counts of :func:`systematic_indices` without a search, O(N): the number of grid points
    (k + u)/N below c is ⌈Nc − u⌉, so n_i = ⌈N C_i − u⌉ − ⌈N C_{i−1} − u⌉."""
    w = check_weights(weights)
    x = _scaled_cumsum(w)
    x -= u
    np.ceil(x, out=x)
    np.clip(x, 0, len(w), out=x)
    return _diff0(x.astype(np.int64))


def systematic_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Systematic resampling: one uniform u, points (k + u)/N (counted, O(N): see
    :func:`systematic_counts_fast`; indices sorted)."""
    w = check_weights(weights)
    return counts_to_indices(systematic_counts_fast(w, _check_rng(rng).random()))


def systematic_counts(weights, u) -> np.ndarray:
    """Offspring counts (N,) of systematic resampling with offset ``u`` in [0, 1)."""
    idx = systematic_indices(weights, u)
    return np.bincount(idx, minlength=len(idx))


def residual_counts(weights, u) -> np.ndarray:
    """Offspring counts (N,) of residual resampling; ``u`` (N,) uniforms in [0, 1), of which the
    first R = N − Σ⌊N w_i⌋ pick the left-over particles multinomially from the residuals
    N w_i − ⌊N w_i⌋ (normalised)."""
    w = check_weights(weights)
    n = len(w)
    u = as_float_array("u", u, (n,))
    if np.any((u < 0) | (u >= 1)):
        raise ValueError("u must lie in [0, 1)")
    nw = n * w
    base = np.floor(nw).astype(np.int64)
    left = n - int(base.sum())
    if left > 0:
        resid = nw - base
        extra = np.bincount(_select(resid / resid.sum(), u[:left]), minlength=n)
        base = base + extra
    return base


def _sorted_uniforms(rng: np.random.Generator, m: int) -> np.ndarray:
    """m sorted iid uniforms on [0, 1) in O(m): normalised partial sums of m + 1 exponentials
    are distributed as the order statistics of m uniforms."""
    e = rng.standard_exponential(m + 1)
    np.cumsum(e, out=e)
    e /= e[-1]
    return e[:-1]


def residual_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Residual resampling: ⌊N w_i⌋ copies, the rest multinomial on the residuals N w_i − ⌊N w_i⌋.

    The R left-over draws are R sorted uniforms (:func:`_sorted_uniforms`) searched in the
    residuals' cumulative sums: a search with sorted keys is cache-friendly.
    """
    w = check_weights(weights)
    rng = _check_rng(rng)
    n = len(w)
    nw = w * n
    base = nw.astype(np.int64)
    nw -= base                                    # the residuals, in place
    left = n - int(base.sum())
    if left > 0:
        np.cumsum(nw, out=nw)
        nw /= nw[-1]
        nw[-1] = 1.0
        idx = np.searchsorted(nw, _sorted_uniforms(rng, left), side="right")
        base += np.bincount(np.minimum(idx, n - 1), minlength=n)
    return counts_to_indices(base)


def rsr_counts(weights, u) -> np.ndarray:
    """Offspring counts (N,) of residual-systematic resampling (Bolić's recursion, one loop).

    U_1 = u / N; n_i = ⌊N (w_i − U_i)⌋ + 1; U_{i+1} = U_i + n_i / N − w_i. This is the reference
    loop; :func:`rsr_resample` computes the same counts without a Python loop.
    """
    w = check_weights(weights)
    u = as_float("u", u)
    if not 0 <= u < 1:
        raise ValueError(f"u must be in [0, 1), got {u}")
    n = len(w)
    counts = np.zeros(n, dtype=np.int64)
    U = u / n
    for i in range(n):
        k = int(np.floor(n * (w[i] - U))) + 1
        counts[i] = max(k, 0)
        U += counts[i] / n - w[i]
    return counts


def rsr_counts_vectorised(weights, u) -> np.ndarray:
    """The counts of :func:`rsr_counts` in closed form.

    Unrolling the recursion, U_i = (⌈N (C_{i−1} − u/N)⌉ + u)/N − C_{i−1}, so
    n_i = ⌈N C_i − u⌉ − ⌈N C_{i−1} − u⌉: the number of points (k + u)/N in [C_{i−1}, C_i).
    """
    w = check_weights(weights)
    u = as_float("u", u)
    if not 0 <= u < 1:
        raise ValueError(f"u must be in [0, 1), got {u}")
    n = len(w)
    c = np.concatenate([[0.0], _cumsum(w)])
    edges = np.clip(np.ceil(n * c - u), 0, n).astype(np.int64)
    return np.diff(edges)


def rsr_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Residual-systematic resampling (Bolić et al. 2004), vectorised: see :func:`rsr_counts_vectorised`."""
    w = check_weights(weights)
    return counts_to_indices(rsr_counts_vectorised(w, _check_rng(rng).random()))


RESAMPLERS = {"multinomial": multinomial_resample, "stratified": stratified_resample,
              "systematic": systematic_resample, "residual": residual_resample, "rsr": rsr_resample}


def get_resampler(method):
    """The resampler called ``method`` (one of :data:`METHODS`), or ``method`` itself if callable."""
    if callable(method):
        return method
    if method not in RESAMPLERS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return RESAMPLERS[method]


def offspring_counts(indices, n: int) -> np.ndarray:
    """n_i: how many times each of ``n`` parents appears in ``indices``."""
    return np.bincount(np.asarray(indices, dtype=np.intp), minlength=n)


def offspring_variance_theory(weights, method: str) -> np.ndarray:
    """Var(n_i) (N,) of each scheme's offspring counts, exactly.

    multinomial: N w_i (1 − w_i). residual: R w̃_i (1 − w̃_i) with w̃ the normalised residuals.
    systematic and RSR: f_i (1 − f_i) with f_i the fractional part of N w_i... when the interval
    [N C_{i−1}, N C_i) is shifted by a uniform offset, n_i = ⌊N w_i⌋ + Bernoulli(f_i).
    stratified: n_i is a sum of independent Bernoulli(p_ik), p_ik the overlap of [N C_{i−1}, N C_i)
    with [k, k + 1): Var = Σ_k p_ik (1 − p_ik).
    """
    w = check_weights(weights)
    n = len(w)
    if method == "multinomial":
        return n * w * (1 - w)
    if method == "residual":
        nw = n * w
        resid = nw - np.floor(nw)
        R = resid.sum()
        if R < 1e-12:
            return np.zeros(n)
        wt = resid / R
        return np.round(R) * wt * (1 - wt)
    if method in ("systematic", "rsr"):
        f = n * w - np.floor(n * w)
        return f * (1 - f)
    if method == "stratified":
        c = np.concatenate([[0.0], np.cumsum(w)]) * n
        lo, hi = c[:-1], c[1:]
        k = np.arange(n)
        overlap = np.clip(np.minimum(hi[:, None], k[None, :] + 1) - np.maximum(lo[:, None], k[None, :]), 0, 1)
        return np.sum(overlap * (1 - overlap), axis=1)
    raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")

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

All are vectorised. Stratified, systematic and RSR count the points that fall in each interval
[C_{i−1}, C_{i}) in closed form, O(N), instead of searching each point (``*_counts_fast``; the
searching forms ``*_indices`` are kept as references and give the same counts); residual
resampling inverts its left-over draws with a guide table (:func:`guide_table_inversion`), O(N).
``np.repeat`` turns counts into (sorted) indices. Everything runs in blocks of :data:`BLOCK`
particles, so that temporaries stay in cache. Weights are validated by :func:`check_weights`.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float, as_float_array

METHODS = ("multinomial", "stratified", "systematic", "residual", "rsr")


def _valid_weights(weights) -> tuple[np.ndarray, float]:
    """``weights`` as a float array (N,) and its (positive, finite) sum, or ``ValueError``."""
    try:
        w = np.asarray(weights, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"weights must be numeric, got {type(weights).__name__}") from None
    if w.ndim != 1:
        raise ValueError(f"weights must be a 1-D array, got shape {w.shape}")
    if w.size == 0:
        raise ValueError("weights must not be empty")
    with np.errstate(over="ignore"):
        total = float(w.sum())
    # A finite sum means every entry is finite (NaN and ±inf propagate); then only the sign is left.
    if _SAFE_TOTAL[0] < total < _SAFE_TOTAL[1] and w.min() >= 0:
        return w, total
    if not np.all(np.isfinite(w)):
        raise ValueError("weights must be finite (no NaN or inf)")
    if np.any(w < 0):
        raise ValueError(f"weights must be non-negative, got a minimum of {w.min():.6g}")
    if not total > 0:
        raise ValueError("weights must not all be zero")
    w = w / w.max()                               # a sum that overflows, or so small that N / sum does
    return w, float(w.sum())


_SAFE_TOTAL = (1e-290, 1e290)


def check_weights(weights) -> np.ndarray:
    """``weights`` as a normalised float array (N,), or ``ValueError`` naming ``weights``.

    Rejected: not 1-D, empty, NaN or infinite entries, negative entries, all zero.
    """
    w, total = _valid_weights(weights)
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


BLOCK = 8192
"""Particles per block. The resamplers go through the weights a block at a time: each temporary
is one block long (64 KB), stays in cache and is reused from the heap, where whole-length
temporaries are fresh memory, paid in page faults, on every call (about half the time at N = 10⁵
on the course machines)."""


def _blocks(n: int):
    return range(0, n, BLOCK)


def _indices_from_blocks(n: int, blocks) -> np.ndarray:
    """Sorted parent indices (N,) from ``(start, counts)`` pairs covering 0..N−1 in order."""
    out = np.empty(n, dtype=np.intp)
    pos = 0
    for start, counts in blocks:
        part = np.repeat(np.arange(start, start + len(counts), dtype=np.intp), counts)
        out[pos:pos + len(part)] = part
        pos += len(part)
    if pos != n:                                  # an internal invariant: the counts sum to N
        raise RuntimeError(f"offspring counts sum to {pos}, not {n}")
    return out


def counts_to_indices(counts) -> np.ndarray:
    """Parent indices (sorted) with ``counts[i]`` copies of i."""
    c = np.asarray(counts)
    return _indices_from_blocks(int(c.sum()), ((s, c[s:s + BLOCK]) for s in _blocks(len(c))))


def multinomial_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Multinomial resampling: N independent draws from the weights.

    Drawn as counts (``Generator.multinomial``, O(N)) rather than N uniforms searched in the
    cumulative sums (O(N log N), cache-unfriendly); the indices come out sorted, which changes
    nothing for a particle filter.
    """
    w = check_weights(weights)
    return counts_to_indices(_check_rng(rng).multinomial(len(w), w))


def _counts_below(w: np.ndarray, scale: float, edges):
    """``(start, counts)`` per block for a scheme that counts its points in closed form.

    ``edges(x)`` is the number E(x) of the scheme's N points below x, in units where the points
    are spaced about 1 apart (x = N C_i = ``scale`` × the cumulative sums of ``w``, the last pinned
    to N); then n_i = E(N C_i) − E(N C_{i−1}). ``edges`` may overwrite x.
    """
    n = len(w)
    carry, below = 0.0, 0
    for start in _blocks(n):
        x = np.cumsum(w[start:start + BLOCK])
        x *= scale
        x += carry
        carry = x[-1]
        if start + BLOCK >= n:
            x[-1] = n
        e = edges(x)
        counts = np.empty_like(e)
        counts[0] = e[0] - below
        np.subtract(e[1:], e[:-1], out=counts[1:])
        below = e[-1]
        yield start, counts


def _concat_counts(blocks) -> np.ndarray:
    return np.concatenate([counts for _, counts in blocks])


def stratified_indices(weights, u) -> np.ndarray:
    """Stratified resampling for given ``u`` (N,) in [0, 1): points (k + u_k)/N, searched in C."""
    w = check_weights(weights)
    n = len(w)
    u = as_float_array("u", u, (n,))
    if np.any((u < 0) | (u >= 1)):
        raise ValueError("u must lie in [0, 1)")
    return _select(w, (np.arange(n) + u) / n)


def _stratified_edges(uu: np.ndarray):
    """E(x) = ⌊x⌋ + [u_⌊x⌋ < x − ⌊x⌋] for stratified points k + u_k (``uu`` has u_N = 1 appended)."""
    def edges(x):
        k0 = x.astype(np.int64)                   # ⌊N C_i⌋ (x ≥ 0)
        x -= k0                                   # the fraction of the stratum holding C_i below it
        k0 += uu[k0] < x
        return k0
    return edges


def stratified_counts_fast(weights, u) -> np.ndarray:
    """The counts of :func:`stratified_indices` without a search, O(N).

    The number of points (k + u_k)/N below c is ⌊Nc⌋ (every stratum wholly below c) plus one if
    the stratum that contains c has its point below it: u_{⌊Nc⌋} < Nc − ⌊Nc⌋. So
    n_i = count(C_i) − count(C_{i−1}).
    """
    w, total = _valid_weights(weights)
    n = len(w)
    uu = np.empty(n + 1)
    uu[:n] = as_float_array("u", u, (n,))
    uu[n] = 1.0                                   # C_N = 1: no partial stratum above it
    return _concat_counts(_counts_below(w, n / total, _stratified_edges(uu)))


def stratified_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Stratified resampling: point k uniform in [k/N, (k+1)/N) (counted, O(N): see
    :func:`stratified_counts_fast`; indices sorted)."""
    w, total = _valid_weights(weights)
    n = len(w)
    uu = np.empty(n + 1)
    _check_rng(rng).random(out=uu[:n])
    uu[n] = 1.0
    return _indices_from_blocks(n, _counts_below(w, n / total, _stratified_edges(uu)))


def systematic_indices(weights, u) -> np.ndarray:
    """Systematic resampling for a given offset ``u`` in [0, 1): points (k + u)/N."""
    w = check_weights(weights)
    u = as_float("u", u)
    if not 0 <= u < 1:
        raise ValueError(f"u must be in [0, 1), got {u}")
    n = len(w)
    return _select(w, (np.arange(n) + u) / n)


def _systematic_edges(u: float, n: int):
    """E(x) = ⌈x − u⌉ clipped to [0, N]: the grid points k + u below x."""
    def edges(x):
        x -= u
        np.ceil(x, out=x)
        np.clip(x, 0, n, out=x)
        return x.astype(np.int64)
    return edges


def systematic_counts_fast(weights, u) -> np.ndarray:
    """The counts of :func:`systematic_indices` without a search, O(N): the number of grid points
    (k + u)/N below c is ⌈Nc − u⌉, so n_i = ⌈N C_i − u⌉ − ⌈N C_{i−1} − u⌉."""
    w, total = _valid_weights(weights)
    n = len(w)
    return _concat_counts(_counts_below(w, n / total, _systematic_edges(u, n)))


def systematic_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Systematic resampling: one uniform u, points (k + u)/N (counted, O(N): see
    :func:`systematic_counts_fast`; indices sorted)."""
    w, total = _valid_weights(weights)
    n = len(w)
    u = _check_rng(rng).random()
    return _indices_from_blocks(n, _counts_below(w, n / total, _systematic_edges(u, n)))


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


def guide_table_inversion(c, v) -> np.ndarray:
    """Index i with c_{i−1} ≤ v < c_i (c_{−1} = 0) for each point ``v`` in [0, c_{N−1}).

    Inversion of a discrete distribution with a guide table (Chen and Asau 1974; Devroye 1986,
    §III.2.4): split [0, c_{N−1}) into N equal buckets and store, for bucket m, the first index
    g_m whose c_i reaches into it. A point in bucket m starts at g_m and steps up while c_i ≤ v:
    about one step on average, whatever the weights. O(N + M) for M points, against
    O(M log N) for a binary search per point (``np.searchsorted``), and no sorting.

    ``c`` (N,) non-decreasing cumulative sums with c_{N−1} > 0; ``v`` (M,). Returns (M,) intp.
    """
    c = np.array(c, dtype=float)                  # a copy: it is rescaled in place
    v = np.asarray(v, dtype=float)
    if c.ndim != 1 or c.size == 0 or not c[-1] > 0 or np.any(np.diff(c) < 0):
        raise ValueError("c must be a non-empty, non-decreasing 1-D array ending above 0")
    if v.ndim != 1 or np.any((v < 0) | (v >= c[-1])):
        raise ValueError("v must be a 1-D array of points in [0, c[-1])")
    n = len(c)
    scaled = np.minimum(v * (n / c[-1]), np.nextafter(n, 0))   # v < c_{N−1} must stay below N
    return _guide_table_inversion(c, scaled)


def _guide_table_inversion(c: np.ndarray, v: np.ndarray, max_steps: int = 6) -> np.ndarray:
    """:func:`guide_table_inversion` on scratch arrays: ``c`` is rescaled in place to end at
    N = len(c), so that bucket m is [m, m + 1); ``v`` is already in those units (0 ≤ v < N)."""
    n = len(c)
    c *= n / c[-1]
    c[-1] = n
    # g_m = #{i : c_i < m} = #{i : ⌊c_i⌋ + 1 ≤ m}: a histogram of ⌊c_i⌋ + 1, accumulated
    lift = c.astype(np.intp)
    lift += 1
    guide = np.bincount(lift, minlength=n + 2)
    np.cumsum(guide, out=guide)
    idx = guide[v.astype(np.intp)]
    todo = np.flatnonzero(c[idx] <= v)
    for _ in range(max_steps):
        if todo.size == 0:
            return idx
        idx[todo] += 1
        todo = todo[c[idx[todo]] <= v[todo]]
    if todo.size:                                 # a crowded bucket: finish by binary search
        idx[todo] = np.searchsorted(c, v[todo], side="right")
    return idx


def _residual_counts_in_blocks(w: np.ndarray, scale: float, rng: np.random.Generator):
    """``(start, counts)`` per block of residual resampling, N w_i = ``scale`` · w_i."""
    n = len(w)
    starts = _blocks(n)
    floors = np.empty(len(starts), dtype=np.int64)
    resid = np.empty(len(starts))
    for b, s in enumerate(starts):
        nw = w[s:s + BLOCK] * scale
        base = nw.astype(np.intp)
        floors[b] = base.sum()
        nw -= base
        resid[b] = nw.sum()
    left = n - int(floors.sum())
    draws = np.zeros(len(starts), dtype=np.int64)
    if left > 0:
        # the numbers of multinomial draws that land in disjoint groups of categories are multinomial
        draws = rng.multinomial(left, resid / resid.sum())
    for s, k in zip(starts, draws):
        nw = w[s:s + BLOCK] * scale
        base = nw.astype(np.intp)
        if k:
            nw -= base                            # the block's residuals, then their cumulative sums
            np.cumsum(nw, out=nw)
            v = rng.random(k)
            v *= len(nw)                          # in the units of the guide table's buckets
            base += np.bincount(_guide_table_inversion(nw, v), minlength=len(base))
        yield s, base


def residual_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Residual resampling: ⌊N w_i⌋ copies, the rest multinomial on the residuals N w_i − ⌊N w_i⌋.

    The R = N − Σ⌊N w_i⌋ left-over draws are made in two exact stages: first split among the
    blocks of :data:`BLOCK` particles, Multinomial(R, block residual sums / R); then each block's
    draws are uniforms inverted through that block's residual cumulative sums with a guide table
    (:func:`guide_table_inversion`). Expected O(N), no search per draw. Indices sorted.
    """
    w, total = _valid_weights(weights)
    rng = _check_rng(rng)
    n = len(w)
    return _indices_from_blocks(n, _residual_counts_in_blocks(w, n / total, rng))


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
    """Residual-systematic resampling (Bolić et al. 2004), vectorised: its counts are
    ⌈N C_i − u⌉ − ⌈N C_{i−1} − u⌉ (:func:`rsr_counts_vectorised`), counted block by block as for
    :func:`systematic_resample`, which they equal."""
    w, total = _valid_weights(weights)
    n = len(w)
    u = _check_rng(rng).random()
    return _indices_from_blocks(n, _counts_below(w, n / total, _systematic_edges(u, n)))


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

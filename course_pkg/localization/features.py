"""Section 3.2, weight assignment: scan → clusters (ABD) → segments (IEPF) → lines (ρ, α) → weights.

* ABD, the Adaptive Breakpoint Detector (eqs. 3-4, Fig. 3): neighbouring points R_n, R_{n+1} stay in
  one cluster while their distance D(R_n, R_{n+1}) is below a threshold that grows with the range
  r_n (far points are further apart) plus three standard deviations of the range noise.
* IEPF, Iterative End-Point Fit (Figs. 4-5): a cluster is split at the point farthest from the chord
  through its end points until every point is within a tolerance of its chord.
* Least squares (eqs. 5-8): the line ``x cos α + y sin α = ρ`` minimising the squared normal
  distances; erratum: the half angle needs ``atan2`` (see :func:`fit_line` and
  :func:`fit_line_as_printed`).
* Matching to the built-in map and Gaussian weights (eq. 9); erratum: the printed eq. 9 uses only
  ρ (see :func:`match_log_likelihood`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.geometry import circular_mean_pose, normalise_log_weights
from course_pkg.localization.robot import wrap_angle
from course_pkg.validation import as_float_array, as_float, non_negative, positive, positive_int


# ----------------------------------------------------------------------------- ABD, eqs. (3)-(4)

def abd_distance(r_n, r_next, delta_alpha):
    """Eq. (3): D(R_n, R_{n+1}) = sqrt(r_n² + r_{n+1}² − 2 r_n r_{n+1} cos Δα) (m)."""
    a = as_float_array("r_n", r_n)
    b = as_float_array("r_next", r_next)
    d = as_float_array("delta_alpha", delta_alpha)
    return np.sqrt(np.maximum(a * a + b * b - 2 * a * b * np.cos(d), 0.0))


def abd_threshold(r_n, delta_alpha, lam, sigma_r):
    """Eq. (4): D_thd = r_n · sin Δα / sin(λ − Δα) + 3 δr (m).

    ``r_n`` range(s) (m, ≥ 0), ``delta_alpha`` beam spacing Δα (rad, > 0), ``lam`` λ (rad) with
    Δα < λ < π (the smallest angle a wall may make with the beam and still count as one surface),
    ``sigma_r`` δr (m, ≥ 0). Geometry: r_n sin Δα / sin(λ − Δα) is how far the next point may be
    along a wall seen at incidence λ.
    """
    r = as_float_array("r_n", r_n)
    if np.any(r < 0):
        raise ValueError(f"r_n must be non-negative, got {r}")
    da = positive("delta_alpha", delta_alpha)
    la = as_float("lam", lam)
    if not da < la < np.pi:
        raise ValueError(f"lam must be in (delta_alpha, π) = ({da:.4g}, π), got {la}")
    s = non_negative("sigma_r", sigma_r)
    out = r * np.sin(da) / np.sin(la - da) + 3 * s
    return float(out) if out.ndim == 0 else out


def abd_breaks(ranges, angles, lam, sigma_r, max_range=np.inf) -> np.ndarray:
    """Boolean (N − 1,): True where a cluster ends between beam n and n + 1.

    A break happens when D(R_n, R_{n+1}) ≥ D_thd (eqs. 3-4, Δα from the beam ``angles``), or when
    either beam is invalid (a reading at or beyond ``max_range``: nothing was hit).
    """
    r = as_float_array("ranges", ranges, (None,))
    a = as_float_array("angles", angles, (None,))
    if a.shape != r.shape:
        raise ValueError(f"angles must have the shape of ranges {r.shape}, got {a.shape}")
    if len(r) < 2:
        return np.zeros(0, dtype=bool)
    da = np.diff(a)
    if np.any(da <= 0):
        raise ValueError("angles must be strictly increasing")
    la = as_float("lam", lam)
    if not np.max(da) < la < np.pi:
        raise ValueError(f"lam must be in (max Δα, π) = ({np.max(da):.4g}, π), got {la}")
    s = non_negative("sigma_r", sigma_r)
    d = abd_distance(r[:-1], r[1:], da)
    thd = r[:-1] * np.sin(da) / np.sin(la - da) + 3 * s
    valid = r < max_range
    return (d >= thd) | ~valid[:-1] | ~valid[1:]


def abd_labels(ranges, delta_alpha, lam, sigma_r) -> np.ndarray:
    """Cluster label of each beam (int, shape (N,)), 0 for the first, +1 at each ABD break.

    Every beam is taken as valid and evenly spaced by ``delta_alpha`` (the exercise version of
    :func:`abd_breaks`). An empty scan gives an empty array.
    """
    r = as_float_array("ranges", ranges, (None,))
    if np.any(r < 0):
        raise ValueError(f"ranges must be non-negative, got {r}")
    abd_threshold(0.0, delta_alpha, lam, sigma_r)       # validates the parameters
    if len(r) == 0:
        return np.zeros(0, dtype=int)
    angles = np.arange(len(r)) * float(delta_alpha)
    brk = abd_breaks(r, angles, lam, sigma_r)
    return np.concatenate([[0], np.cumsum(brk)]).astype(int)


def abd_clusters(ranges, angles, lam, sigma_r, max_range=np.inf, min_points: int = 1) -> list:
    """Index arrays of the ABD clusters of valid beams, each with at least ``min_points`` beams."""
    r = as_float_array("ranges", ranges, (None,))
    brk = abd_breaks(r, angles, lam, sigma_r, max_range)
    if len(r) == 0:
        return []
    labels = np.concatenate([[0], np.cumsum(brk)])
    valid = r < max_range
    cuts = np.flatnonzero(np.diff(labels)) + 1
    groups = np.split(np.arange(len(r)), cuts)
    return [g for g in groups if valid[g[0]] and len(g) >= min_points]


# ----------------------------------------------------------------------------- IEPF

def iepf_split(points, threshold) -> list:
    """Iterative End-Point Fit: [(i, j), ...] inclusive index ranges of the segments of ``points``.

    ``points`` (N, 2), in scan order. The chord through points i and j is split at the point k
    farthest from it whenever that distance exceeds ``threshold`` (m); k ends one segment and starts
    the next. Segments are listed in scan order; one point gives [(0, 0)], no point gives [].
    """
    p = as_float_array("points", points, (None, 2))
    tol = positive("threshold", threshold)
    n = len(p)
    if n == 0:
        return []
    out, stack = [], [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            out.append((i, j))
            continue
        chord = p[j] - p[i]
        length = np.hypot(*chord)
        rel = p[i + 1:j] - p[i]
        if length > 0:
            dist = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length
        else:
            dist = np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tol:
            k += i + 1
            stack.append((k, j))        # pushed first, popped second: scan order is kept
            stack.append((i, k))
        else:
            out.append((i, j))
    return out


# ----------------------------------------------------------------------------- least squares, eqs. (5)-(8)

def _centred_sums(points):
    p = as_float_array("points", points, (None, 2))
    if len(p) < 2:
        raise ValueError(f"points must hold at least 2 points to define a line, got {len(p)}")
    xm, ym = p.mean(axis=0)                                      # eqs. (7), (8)
    dx, dy = xm - p[:, 0], ym - p[:, 1]
    sxx, syy, sxy = float(dx @ dx), float(dy @ dy), float(dx @ dy)
    if sxx + syy <= 1e-18 * max(1.0, xm * xm + ym * ym):
        raise ValueError("points must not all coincide")
    return xm, ym, sxx, syy, sxy


def fit_line(points) -> np.ndarray:
    """Least-squares line [ρ, α] of ``points`` (N, 2): eqs. (5)-(8), corrected.

    Minimising Σ (x_i cos α + y_i sin α − ρ)² gives ρ = x_m cos α + y_m sin α (eq. 6) and

        α = ½ · atan2( −2 Σ (y_m − y_i)(x_m − x_i),  Σ [(y_m − y_i)² − (x_m − x_i)²] ),  i = 1..N

    (eq. 5 with the sums over all N points and atan2, not atan: atan's half angle lies in
    (−π/4, π/4) and picks the *worst* direction whenever Σ(y_m − y_i)² < Σ(x_m − x_i)²).
    Returned with ρ ≥ 0 (α turned by π if needed) and α wrapped to (−π, π].
    """
    xm, ym, sxx, syy, sxy = _centred_sums(points)
    alpha = 0.5 * np.arctan2(-2.0 * sxy, syy - sxx)
    rho = xm * np.cos(alpha) + ym * np.sin(alpha)
    if rho < 0:
        rho, alpha = -rho, alpha + np.pi
    return np.array([rho, float(wrap_angle(alpha))])


def fit_line_as_printed(points) -> np.ndarray:
    """Eqs. (5)-(8) exactly as printed: α = ½ atan(num / den), ρ = x_m cos α + y_m sin α, no sign fix.

    Kept to show the erratum (tests/test_localization_errata.py); do not use it to localize.
    """
    xm, ym, sxx, syy, sxy = _centred_sums(points)
    num, den = -2.0 * sxy, syy - sxx
    alpha = 0.5 * (np.arctan(num / den) if den != 0 else np.copysign(np.pi / 2, num))
    return np.array([xm * np.cos(alpha) + ym * np.sin(alpha), alpha])


def line_residual_rms(points, line) -> float:
    """RMS normal distance (m) of ``points`` (N, 2) from the line [ρ, α]."""
    p = as_float_array("points", points, (None, 2))
    rho, alpha = as_float_array("line", line, (2,))
    return float(np.sqrt(np.mean((p[:, 0] * np.cos(alpha) + p[:, 1] * np.sin(alpha) - rho) ** 2)))


# ----------------------------------------------------------------------------- the whole extraction

@dataclass(frozen=True)
class FeatureParams:
    """ABD λ (rad), IEPF tolerance (m), and the smallest segment kept (points, length in m)."""

    abd_lambda: float = np.radians(10.0)
    iepf_threshold: float = 0.05
    min_points: int = 6
    min_length: float = 0.3

    def __post_init__(self):
        positive("abd_lambda", self.abd_lambda)
        positive("iepf_threshold", self.iepf_threshold)
        positive_int("min_points", self.min_points)
        non_negative("min_length", self.min_length)

    @classmethod
    def from_model(cls, name: str = "localization_robot.json") -> "FeatureParams":
        from course_pkg.localization.world import load_params
        d = load_params(name)["features"]
        return cls(abd_lambda=np.radians(d["abd_lambda_deg"]), iepf_threshold=d["iepf_threshold"],
                   min_points=d["min_points"], min_length=d["min_length"])


@dataclass(frozen=True)
class LineFeatures:
    """Lines extracted from one scan, in the robot frame: ``polar`` (K, 2) rows [ρ, α];
    ``endpoints`` (K, 2, 2) the first and last points projected on each line; ``n_points`` (K,);
    ``clusters`` the ABD clusters (beam index arrays) and ``segments`` the beam index ranges used."""

    polar: np.ndarray
    endpoints: np.ndarray
    n_points: np.ndarray
    clusters: list
    segments: list

    def __len__(self) -> int:
        return len(self.polar)

    @property
    def midpoints(self) -> np.ndarray:
        return self.endpoints.mean(axis=1)


def scan_to_points(ranges, angles) -> np.ndarray:
    """Cartesian points (N, 2) in the robot frame of the beams (``ranges`` m, ``angles`` rad)."""
    r = as_float_array("ranges", ranges, (None,))
    a = as_float_array("angles", angles, (None,))
    if a.shape != r.shape:
        raise ValueError(f"angles must have the shape of ranges {r.shape}, got {a.shape}")
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _project(point, line):
    rho, alpha = line
    n = np.array([np.cos(alpha), np.sin(alpha)])
    return point - (point @ n - rho) * n


def extract_lines(ranges, angles, sigma_r: float, max_range: float,
                  params: FeatureParams = FeatureParams()) -> LineFeatures:
    """ABD clustering, IEPF splitting and a least-squares fit of every long-enough segment.

    ``ranges``, ``angles`` (N,) as from :meth:`LaserScanner.scan`; beams at ``max_range`` are
    invalid. An empty scan or one with every beam at max range gives zero lines (the filter then
    skips its correction step); mismatched shapes or NaNs raise ``ValueError``.
    """
    r = as_float_array("ranges", ranges, (None,))
    a = as_float_array("angles", angles, (None,))
    if a.shape != r.shape:
        raise ValueError(f"angles must have the shape of ranges {r.shape}, got {a.shape}")
    if np.any(r < 0):
        raise ValueError("ranges must be non-negative")
    polar, ends, counts, segs = [], [], [], []
    clusters = abd_clusters(r, a, params.abd_lambda, sigma_r, max_range, params.min_points)
    pts_all = scan_to_points(r, a)
    for c in clusters:
        pts = pts_all[c]
        for i, j in iepf_split(pts, params.iepf_threshold):
            if j - i + 1 < params.min_points:
                continue
            seg = pts[i:j + 1]
            if np.hypot(*(seg[-1] - seg[0])) < params.min_length:
                continue
            line = fit_line(seg)
            polar.append(line)
            ends.append([_project(seg[0], line), _project(seg[-1], line)])
            counts.append(j - i + 1)
            segs.append((int(c[i]), int(c[j])))
    return LineFeatures(polar=np.array(polar, dtype=float).reshape(-1, 2),
                        endpoints=np.array(ends, dtype=float).reshape(-1, 2, 2),
                        n_points=np.array(counts, dtype=int), clusters=clusters, segments=segs)


# ----------------------------------------------------------------------------- matching and weights, eq. (9)

def gaussian_weight(innovation, R):
    """Eq. (9) for one line: ω = 1 / (√R √(2π)) · exp(−|innovation|² / (2R)); ``R`` variance (m²)."""
    e = as_float_array("innovation", innovation)
    R = positive("R", R)
    return np.exp(-0.5 * e * e / R) / np.sqrt(2 * np.pi * R)


def particle_weights(rho_obs, rho_pred, R) -> np.ndarray:
    """Normalised weights (M,) of M particles from K matched lines: eq. (9), lines independent.

    ``rho_obs`` (K,) measured ρ_R^k (m); ``rho_pred`` (M, K) ρ_p^m of the matched map line seen from
    each particle; ``R`` the measurement variance (m²). ω_m ∝ Π_k N(ρ_R^k − ρ_p^{m,k}; 0, R),
    computed in logs so that many lines do not underflow. With K = 0 every particle weighs 1/M.
    """
    obs = as_float_array("rho_obs", rho_obs, (None,))
    pred = as_float_array("rho_pred", rho_pred, (None, len(obs)))
    R = positive("R", R)
    if len(pred) == 0:
        raise ValueError("rho_pred must hold at least one particle (shape (M, K) with M >= 1)")
    logw = -0.5 * np.sum((obs[None, :] - pred) ** 2, axis=1) / R
    return normalise_log_weights(logw)


def particle_weights_rho_alpha(lines_obs, lines_pred, range_var, angle_var) -> np.ndarray:
    """Normalised weights (M,) of M particles from K matched lines: eq. (9) corrected, with α.

    ``lines_obs`` (K, 2) the measured lines [ρ_R^k (m), α_R^k (rad)]; ``lines_pred`` (M, K, 2) the
    matched map line seen from each particle, [ρ_p^{m,k}, α_p^{m,k}]; ``range_var`` R_ρ (m²) and
    ``angle_var`` R_α (rad²) the measurement variances. ω_m ∝ Π_k N(Δρ; 0, R_ρ) N(Δα; 0, R_α), with
    Δα wrapped to (−π, π], computed in logs so that many lines do not underflow (the weighting of
    :func:`match_log_likelihood`). With K = 0 every particle weighs 1/M. The printed eq. (9) keeps
    only the ρ factor (:func:`particle_weights`), which a particle's heading does not change.
    """
    obs = as_float_array("lines_obs", lines_obs, (None, 2))
    pred = as_float_array("lines_pred", lines_pred, (None, len(obs), 2))
    Rr = positive("range_var", range_var)
    Ra = positive("angle_var", angle_var)
    if len(pred) == 0:
        raise ValueError("lines_pred must hold at least one particle (shape (M, K, 2) with M >= 1)")
    d_rho = obs[None, :, 0] - pred[:, :, 0]
    d_alpha = wrap_angle(obs[None, :, 1] - pred[:, :, 1])
    logw = -0.5 * (np.sum(d_rho ** 2, axis=1) / Rr + np.sum(d_alpha ** 2, axis=1) / Ra)
    w = np.exp(logw - logw.max())
    return w / w.sum()


def map_seen_from(particles, map_polar) -> tuple[np.ndarray, np.ndarray]:
    """The map lines [ρ_j, α_j] (L, 2, world frame) as particle m would see them: (ρ_p, α_p), (M, L).

    α_p = α_j − θ_m, ρ_p = ρ_j − x_m cos α_j − y_m sin α_j, turned to ρ_p ≥ 0.
    """
    P = as_float_array("particles", particles, (None, 3))
    mp = as_float_array("map_polar", map_polar, (None, 2))
    c, s = np.cos(mp[:, 1]), np.sin(mp[:, 1])
    rp = mp[None, :, 0] - (P[:, 0:1] * c + P[:, 1:2] * s)
    ap = mp[None, :, 1] - P[:, 2:3]
    ap = np.where(rp < 0, ap + np.pi, ap)
    return np.abs(rp), wrap_angle(ap)


@dataclass(frozen=True)
class MatchParams:
    """Measurement variances of ρ (m²) and α (rad²), the gates of a match (m, rad), and how far
    (m) an observed segment's midpoint may lie beyond the ends of the map segment it matches."""

    range_var: float = 0.0025
    angle_var: float = 0.0025
    gate_range: float = 0.4
    gate_angle: float = 0.25
    overlap_margin: float = 0.5

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            positive(name, getattr(self, name))


def match_log_likelihood(lines: LineFeatures, particles, map_segments, map_polar,
                         params: MatchParams = MatchParams(), use_alpha: bool = True) -> np.ndarray:
    """Log-likelihood (M,) of each particle: every observed line matched to its nearest map line.

    For particle m and observed line k (ρ_R^k, α_R^k), the candidates are the map lines seen from m
    (:func:`map_seen_from`) within the gates |Δρ| < gate_range, |Δα| < gate_angle whose segment the
    observed midpoint overlaps. The best candidate costs Δρ²/R_ρ + Δα²/R_α; no candidate costs as
    much as a match at the gates (an unexplained line, e.g. furniture, weighs every particle alike).

    ``use_alpha=False`` is eq. (9) as printed, ρ only. Erratum: ρ of a line seen from a particle does
    not depend on the particle's heading, so eq. (9) cannot tell headings apart (only the gate
    does); the corrected weight multiplies in the Gaussian of Δα.
    """
    P = as_float_array("particles", particles, (None, 3))
    seg = as_float_array("map_segments", map_segments, (None, 2, 2))
    M = len(P)
    K = len(lines)
    if K == 0 or M == 0:
        return np.zeros(M)
    mp = as_float_array("map_polar", map_polar, (len(seg), 2))
    obs = lines.polar
    gate_cost = params.gate_range ** 2 / params.range_var
    if use_alpha:
        gate_cost += params.gate_angle ** 2 / params.angle_var
    # Candidate pairs (k, j) from the cloud's mean pose, widened by the cloud's spread so that no
    # particle's match is lost: |ρ_p(m) − ρ_p(mean)| ≤ max distance to the mean, and likewise α.
    centre = pose_mean_simple(P)
    spread = float(np.max(np.hypot(P[:, 0] - centre[0], P[:, 1] - centre[1])))
    tspread = float(np.max(np.abs(wrap_angle(P[:, 2] - centre[2]))))
    rc, ac = map_seen_from(centre[None, :], mp)                          # (1, L)
    dr0 = np.abs(obs[:, None, 0] - rc)                                  # (K, L)
    da0 = np.abs(wrap_angle(obs[:, None, 1] - ac))
    cand = (dr0 < params.gate_range + spread) & ((da0 < params.gate_angle + tspread) | (rc < spread + 1e-9))
    n_cand = cand.sum(axis=1)
    if n_cand.max(initial=0) == 0:
        return np.full(M, -0.5 * K * gate_cost)
    jmax = int(n_cand.max())
    order = np.argsort(~cand, axis=1, kind="stable")[:, :jmax]          # candidate j first, (K, J)
    valid = np.take_along_axis(cand, order, axis=1)                      # (K, J)
    rp, ap = map_seen_from(P, mp[order.ravel()])                         # (M, K*J)
    rp = rp.reshape(M, K, jmax)
    ap = ap.reshape(M, K, jmax)
    drho = obs[None, :, None, 0] - rp                                    # (M, K, J)
    dalp = wrap_angle(obs[None, :, None, 1] - ap)
    # the observed midpoint in the world, as particle m places it, projected on map segment j
    mid = lines.midpoints                                                # (K, 2)
    c, s = np.cos(P[:, 2:3]), np.sin(P[:, 2:3])
    mx = P[:, 0:1] + c * mid[None, :, 0] - s * mid[None, :, 1]          # (M, K)
    my = P[:, 1:2] + s * mid[None, :, 0] + c * mid[None, :, 1]
    sg = seg[order]                                                      # (K, J, 2, 2)
    d = sg[:, :, 1] - sg[:, :, 0]
    length = np.hypot(d[..., 0], d[..., 1])                              # (K, J)
    ux, uy = d[..., 0] / length, d[..., 1] / length
    t = (mx[:, :, None] - sg[None, :, :, 0, 0]) * ux + (my[:, :, None] - sg[None, :, :, 0, 1]) * uy
    ok = (valid[None] & (np.abs(drho) < params.gate_range) & (np.abs(dalp) < params.gate_angle)
          & (t > -params.overlap_margin) & (t < length + params.overlap_margin))
    cost = drho * drho / params.range_var
    if use_alpha:
        cost = cost + dalp * dalp / params.angle_var
    best = np.where(ok, cost, np.inf).min(axis=2)                       # (M, K)
    best = np.minimum(best, gate_cost)
    return -0.5 * best.sum(axis=1)


def pose_mean_simple(particles) -> np.ndarray:
    """Unweighted mean pose of ``particles`` (M, 3), heading as a circular mean."""
    return circular_mean_pose(particles)

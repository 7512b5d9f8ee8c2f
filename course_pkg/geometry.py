"""Small geometry and particle helpers shared by the planar chapters (``localization``, ``fuzzy``,
``restaurant``): point-to-segment distance, the weighted circular-mean pose, and weights from
log-weights.

Units: m, rad. No chapter keeps its own copy of these (one definition, tested once in
``tests/test_geometry.py``).
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array


def point_segment_distance(p, a, b) -> np.ndarray:
    """|p − q*| with q* = a + t*(b − a), t* = clip((p − a)·(b − a)/|b − a|², 0, 1): the distance (m)
    of point ``p`` to the segment from ``a`` to ``b``, all broadcastable (…, 2) arrays; shape of
    the broadcast without its last axis. A zero-length segment is its end point. No checks (inner
    loops call it)."""
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def squared_distance_to_segments(p: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """min_s |p − q*_s|² (see :func:`point_segment_distance`): the squared distance (m², shape (N,))
    of each point of ``p`` (N, 2) to the nearest segment of ``seg`` (S, 2, 2), S ≥ 1; no checks.
    Laid out (S, N) with in-place updates (≈ 1 ms for 6300 points and 15 segments): the local
    planner calls it for every rollout point."""
    ax, ay = seg[:, 0, 0, None], seg[:, 0, 1, None]
    abx, aby = seg[:, 1, 0, None] - ax, seg[:, 1, 1, None] - ay
    len2 = abx * abx + aby * aby
    inv = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0)
    apx = np.ascontiguousarray(p[:, 0]) - ax          # (S, N)
    apy = np.ascontiguousarray(p[:, 1]) - ay
    t = apx * abx
    tmp = apy * aby
    t += tmp
    t *= inv
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)                          # t* = clip((p − a)·(b − a)/|b − a|², 0, 1)
    np.multiply(t, abx, out=tmp)
    apx -= tmp
    np.multiply(t, aby, out=tmp)
    apy -= tmp
    apx *= apx
    apy *= apy
    apx += apy
    return apx.min(axis=0)


def distance_to_segments(points, segments) -> np.ndarray:
    """Distance (m) of each point of ``points`` (..., 2) to the nearest segment of ``segments``
    (S, 2, 2), S ≥ 1 (:func:`squared_distance_to_segments`, validated); shape (...)."""
    p = as_float_array("points", points)
    if p.ndim < 1 or p.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), got shape {p.shape}")
    seg = as_float_array("segments", segments, (None, 2, 2))
    if len(seg) == 0:
        raise ValueError("segments must hold at least one segment")
    return np.sqrt(squared_distance_to_segments(p.reshape(-1, 2), seg)).reshape(p.shape[:-1])


def circular_mean_pose(poses, weights=None) -> np.ndarray:
    """Mean pose [x̄, ȳ, θ̄] (3,) of ``poses`` (M, 3): x̄ = Σ w_i x_i, ȳ = Σ w_i y_i and the circular
    mean θ̄ = atan2(Σ w_i sin θ_i, Σ w_i cos θ_i) (an arithmetic mean of headings is wrong across ±π).
    ``weights`` (M,), normalised to sum 1 by the caller; None: the plain mean (each 1/M)."""
    P = as_float_array("poses", poses, (None, 3))
    if len(P) == 0:
        raise ValueError("poses must not be empty")
    if weights is None:
        return np.array([P[:, 0].mean(), P[:, 1].mean(),
                         np.arctan2(np.sin(P[:, 2]).mean(), np.cos(P[:, 2]).mean())])
    w = as_float_array("weights", weights, (len(P),))
    xy = w @ P[:, :2]
    return np.array([xy[0], xy[1], np.arctan2(w @ np.sin(P[:, 2]), w @ np.cos(P[:, 2]))])


def normalise_log_weights(logw) -> np.ndarray:
    """Weights w_i = exp(l_i − max l) / Σ_j exp(l_j − max l) of log-weights ``logw`` (M,) (nats):
    ∝ exp(l_i), summing to 1, without underflow for very negative logs. A −∞ entry gets weight 0;
    at least one entry must be finite."""
    lw = as_float_array("logw", logw, (None,), finite=False)
    if len(lw) == 0:
        raise ValueError("logw must not be empty")
    top = lw.max()
    if np.isnan(lw).any() or not np.isfinite(top):
        raise ValueError("logw must hold no NaN and at least one finite entry (not all -inf, no +inf)")
    w = np.exp(lw - top)
    return w / w.sum()



def compose_pose(a, b) -> np.ndarray:
    """a ⊕ b: the pose ``b`` (…, 3) [x, y, θ], given in the frame of pose ``a`` (…, 3), in a's parent
    frame: [x_a + x_b cos θ_a − y_b sin θ_a, y_a + x_b sin θ_a + y_b cos θ_a, θ_a + θ_b] (θ wrapped
    to (−π, π]). Broadcasts; no checks."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    th = a[..., 2] + b[..., 2]
    return np.stack([a[..., 0] + c * b[..., 0] - s * b[..., 1], a[..., 1] + s * b[..., 0] + c * b[..., 1],
                     np.pi - np.mod(np.pi - th, 2 * np.pi)], axis=-1)


def invert_pose(a) -> np.ndarray:
    """⊖a, the pose with a ⊕ (⊖a) = 0: [−x cos θ − y sin θ, x sin θ − y cos θ, −θ]. (…, 3); no checks."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([-c * a[..., 0] - s * a[..., 1], s * a[..., 0] - c * a[..., 1], -a[..., 2]], axis=-1)

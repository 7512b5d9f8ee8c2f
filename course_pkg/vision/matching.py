"""Matching descriptors and the homography (paper §3.3–3.4, eqs. 14–15, Figs. 7–9).

Brute force over Hamming distances, the two nearest neighbours of each reference descriptor
(k = 2), Lowe's ratio test d1/d2 < 0.8 (eq. 14), then RANSAC over 4-point homographies (eq. 15).
OpenCV does the matching and RANSAC (:func:`match_knn`, :func:`find_homography`); the NumPy
functions show the ratio test and eq. (15) themselves.
"""

from __future__ import annotations

import cv2
import numpy as np

from course_pkg.validation import as_float, as_float_array

#: Eq. (14)'s threshold: "the threshold value of the distance ratio is usually set by 0.8".
RATIO = 0.8
#: RANSAC: a match is an inlier when H sends its reference point within this distance (px).
RANSAC_REPROJ_PX = 4.0


def ratio_test(distances, ratio: float = RATIO) -> np.ndarray:
    """Eq. (14): keep a match when d1 / d2 < ``ratio``. ``distances``: (N, 2) nearest, second
    nearest (d1 <= d2). Returns (N,) bool. d2 = 0 (two identical neighbours) is never kept."""
    d = as_float_array("distances", distances, (None, 2))
    if np.any(d < 0):
        raise ValueError("distances must be non-negative")
    if np.any(d[:, 0] > d[:, 1]):
        raise ValueError("distances must be sorted: nearest first (d1 <= d2)")
    r = as_float("ratio", ratio)
    if not 0 < r <= 1:
        raise ValueError(f"ratio must be in (0, 1], got {r}")
    return d[:, 0] < r * d[:, 1]  # d1/d2 < r without dividing by a zero d2


def hamming_matrix(des_a: np.ndarray, des_b: np.ndarray) -> np.ndarray:
    """All Hamming distances between packed descriptors (Na, 32) and (Nb, 32) uint8: (Na, Nb)."""
    x = np.bitwise_xor(des_a[:, None, :], des_b[None, :, :])
    return np.unpackbits(x, axis=2).sum(axis=2)


def match_knn(des_ref: np.ndarray, des_img: np.ndarray, ratio: float = RATIO):
    """Brute-force Hamming kNN (k = 2) of each reference descriptor in the image, then eq. (14).

    Returns (good, all_pairs): ``good`` the list of cv2.DMatch kept by the ratio test,
    ``all_pairs`` every (nearest, second) pair OpenCV returned (Fig. 7 draws one).
    """
    if des_ref is None or des_img is None or len(des_ref) < 1 or len(des_img) < 2:
        return [], []
    matcher = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=False)
    pairs = [p for p in matcher.knnMatch(des_ref, des_img, k=2) if len(p) == 2]
    if not pairs:
        return [], []
    keep = ratio_test([[m.distance, n.distance] for m, n in pairs], ratio)
    return [m for (m, _), k in zip(pairs, keep) if k], pairs


def apply_homography(H, points) -> np.ndarray:
    """Eq. (15): [x' y' 1]ᵀ ∝ H [x y 1]ᵀ for (N, 2) points; returns (N, 2)."""
    H = as_float_array("H", H, (3, 3))
    p = as_float_array("points", points, (None, 2))
    q = np.column_stack([p, np.ones(len(p))]) @ H.T
    return q[:, :2] / q[:, 2:3]


def dlt_homography(src, dst) -> np.ndarray:
    """The homography of eq. (15) from ≥ 4 point pairs by the direct linear transform (NumPy SVD),
    normalised so h33 = 1. The paper: "at least 4 point pairs should be given"."""
    s = as_float_array("src", src, (None, 2))
    d = as_float_array("dst", dst, (len(s), 2))
    if len(s) < 4:
        raise ValueError(f"src must hold at least 4 points, got {len(s)}")
    rows = []
    for (x, y), (u, v) in zip(s, d):
        rows.append([-x, -y, -1, 0, 0, 0, u * x, u * y, u])
        rows.append([0, 0, 0, -x, -y, -1, v * x, v * y, v])
    _, _, Vt = np.linalg.svd(np.array(rows))
    H = Vt[-1].reshape(3, 3)
    return H / H[2, 2]


def find_homography(src, dst, reproj_px: float = RANSAC_REPROJ_PX, seed: int = 0):
    """RANSAC homography (§3.4) by OpenCV: (H (3, 3) or None, inlier mask (N,) bool).

    OpenCV's RANSAC draws 4 matches, solves H, counts the points it sends within ``reproj_px`` of
    their match, keeps the best, and refines H on all its inliers (Levenberg–Marquardt).
    """
    s = np.asarray(src, np.float32).reshape(-1, 1, 2)
    d = np.asarray(dst, np.float32).reshape(-1, 1, 2)
    if len(s) < 4:
        return None, np.zeros(len(s), bool)
    cv2.setRNGSeed(seed)  # RANSAC's draws: the same frame gives the same H
    H, mask = cv2.findHomography(s, d, cv2.RANSAC, reproj_px, maxIters=2000, confidence=0.995)
    if H is None:
        return None, np.zeros(len(s), bool)
    return H, mask.ravel().astype(bool)

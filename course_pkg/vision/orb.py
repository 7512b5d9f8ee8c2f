"""ORB: oriented FAST keypoints and rotated BRIEF descriptors (paper §3.1–3.2, eqs. 1–13).

OpenCV does the work (:func:`detect_and_describe`); the small NumPy functions beside it show what
each equation computes on one patch, and the tests compare them with OpenCV's results:

* :func:`fast_segment_test` — FAST's test on the 16-pixel Bresenham circle (Fig. 4);
* :func:`patch_moment`, :func:`intensity_centroid`, :func:`orientation` — eqs. (1)–(3), with the
  erratum of eq. (1): the moment is Σ x^p y^q I(x, y) (the paper prints x^p y^p);
* :func:`brief_descriptor` — the binary tests τ (eq. 4) packed into a bit string f_n (eq. 5) at
  pairs steered by the keypoint's angle, S_θ = R_θ S (eqs. 6–7);
* :func:`greedy_select_tests` — rBRIEF's learning steps 1–4 (eqs. 8–13): order the candidate
  tests by how far their mean is from 0.5, keep a test only if it is little correlated with those
  kept already.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from course_pkg.validation import as_float, as_float_array, positive_int

#: ORB's patch: 31 x 31, the orientation moments over the disc of radius 15 (OpenCV's HALF_PATCH_SIZE).
PATCH_SIZE = 31
HALF_PATCH = 15
#: Features per frame: 2000 (the issue measured 77 % detections at 1000 and 93 % at 2000).
N_FEATURES = 2000

#: FAST's circle of 16 pixels at radius 3, clockwise from 12 o'clock: (dx, dy).
FAST_CIRCLE = np.array([(0, -3), (1, -3), (2, -2), (3, -1), (3, 0), (3, 1), (2, 2), (1, 3),
                        (0, 3), (-1, 3), (-2, 2), (-3, 1), (-3, 0), (-3, -1), (-2, -2), (-1, -3)])


def make_orb(n_features: int = N_FEATURES) -> "cv2.ORB":
    """OpenCV's ORB with the chapter's settings (8 levels, scale 1.2, FAST threshold 20, 31 px patch)."""
    return cv2.ORB_create(nfeatures=positive_int("n_features", n_features), scaleFactor=1.2, nlevels=8,
                          edgeThreshold=31, patchSize=PATCH_SIZE, fastThreshold=20)


def detect_and_describe(gray: np.ndarray, n_features: int = N_FEATURES, orb=None):
    """Keypoints and their 256-bit descriptors ((N, 32) uint8) of a grey uint8 image, by OpenCV."""
    orb = orb or make_orb(n_features)
    kps, des = orb.detectAndCompute(gray, None)
    return kps, des


def fast_segment_test(gray, x: int, y: int, threshold: float = 20.0, n: int = 9) -> bool:
    """FAST: is (x, y) a corner? True when ``n`` contiguous pixels of the 16-pixel circle are all
    brighter than I(p) + threshold or all darker than I(p) − threshold (FAST-9 for n = 9, as ORB)."""
    img = np.asarray(gray, dtype=float)
    ring = img[y + FAST_CIRCLE[:, 1], x + FAST_CIRCLE[:, 0]]
    centre = img[y, x]
    for sign in (1, -1):
        hit = sign * (ring - centre) > threshold
        run, best = 0, 0
        for v in np.r_[hit, hit]:  # the circle wraps round
            run = run + 1 if v else 0
            best = max(best, run)
        if min(best, 16) >= n:
            return True
    return False


def _disc_offsets(radius: int = HALF_PATCH):
    """Offsets (dx, dy) of the patch and the disc the moments sum over.

    The disc is OpenCV's (``umax`` in orb.cpp): row v spans |dx| <= umax[v], umax[v] =
    round(√(r² − v²)) for the rows near the centre and made symmetric in x and y beyond 45°. The
    plain test dx² + dy² <= r² differs from it in 40 pixels, enough to move θ by ~1.4° (median).
    """
    hp = int(radius)
    vmax = int(math.floor(hp * math.sqrt(2) / 2 + 1))
    vmin = int(math.ceil(hp * math.sqrt(2) / 2))
    umax = [0] * (hp + 2)
    for v in range(vmax + 1):
        umax[v] = int(round(math.sqrt(hp * hp - v * v)))
    v0 = 0
    for v in range(hp, vmin - 1, -1):
        while umax[v0] == umax[v0 + 1]:
            v0 += 1
        umax[v] = v0
        v0 += 1
    r = np.arange(-hp, hp + 1)
    dx, dy = np.meshgrid(r, r)
    inside = np.abs(dx) <= np.array([umax[abs(v)] for v in r])[:, None]
    return dx, dy, inside


def patch_moment(patch, p: int, q: int) -> float:
    """Eq. (1), corrected: m_pq = Σ_{x,y} x^p y^q I(x, y) over the disc of the patch.

    ``patch``: (31, 31) intensities, x and y measured from the patch centre (x right, y down).
    The printed x^p y^p would make m10 = m01 = Σ x y I, so the centroid would lie on the diagonal.
    """
    P = np.asarray(patch, dtype=float)
    dx, dy, inside = _disc_offsets((P.shape[0] - 1) // 2)
    return float(np.sum((dx**p) * (dy**q) * P * inside))


def intensity_centroid(patch) -> np.ndarray:
    """Eq. (2): C = (m10/m00, m01/m00), the patch's intensity centroid relative to its centre (px)."""
    m00 = patch_moment(patch, 0, 0)
    return np.array([patch_moment(patch, 1, 0) / m00, patch_moment(patch, 0, 1) / m00])


def orientation(patch) -> float:
    """Eq. (3): θ = atan2(m01, m10), the angle (rad, image axes: y down) from the centre to C."""
    return math.atan2(patch_moment(patch, 0, 1), patch_moment(patch, 1, 0))


def patch_at(gray, x: float, y: float, size: int = PATCH_SIZE) -> np.ndarray:
    """The (size, size) patch of ``gray`` centred on the pixel nearest (x, y)."""
    h = size // 2
    xi, yi = int(round(x)), int(round(y))
    return np.asarray(gray)[yi - h:yi + h + 1, xi - h:xi + h + 1]


def random_test_pairs(rng: np.random.Generator, n: int = 256, radius: float = 14.0) -> np.ndarray:
    """``n`` BRIEF test pairs (x_i, y_i) as (n, 2, 2) offsets in the patch, Gaussian σ = 31/5
    (BRIEF's sampling G II), each point pulled inside the disc of ``radius`` px so that the pair
    stays inside the 31 x 31 patch at any steering angle."""
    P = rng.normal(0, PATCH_SIZE / 5, (n, 2, 2))
    norm = np.linalg.norm(P, axis=2, keepdims=True)
    return np.where(norm > radius, P * radius / np.maximum(norm, 1e-12), P)


def steer(pairs, theta: float) -> np.ndarray:
    """Eqs. (6)–(7): S_θ = R_θ S — every test point rotated by the keypoint angle θ (rad)."""
    P = as_float_array("pairs", pairs, (None, 2, 2))
    t = as_float("theta", theta)
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    return P @ R.T


def brief_descriptor(patch, pairs, theta: float = 0.0) -> np.ndarray:
    """Eqs. (4)–(7): the bits τ(p; x_i, y_i) = [p(x_i) < p(y_i)] at the pairs steered by θ.

    ``patch``: (31, 31) smoothed intensities; ``pairs``: (n, 2, 2) offsets from the centre.
    Returns the n bits (uint8 0/1) in test order; f_n(p) = Σ 2^(i−1) τ_i (eq. 5) is
    ``np.packbits(bits, bitorder="little")`` read as one number.
    """
    P = np.asarray(patch, dtype=float)
    c = (P.shape[0] - 1) // 2
    S = np.round(steer(pairs, theta)).astype(int)
    a = P[c + S[:, 0, 1], c + S[:, 0, 0]]
    b = P[c + S[:, 1, 1], c + S[:, 1, 0]]
    return (a < b).astype(np.uint8)


def hamming(bits_a, bits_b) -> int:
    """Number of differing bits between two bit strings (0/1 arrays or packed uint8 bytes)."""
    a, b = np.asarray(bits_a, np.uint8), np.asarray(bits_b, np.uint8)
    return int(np.unpackbits(np.bitwise_xor(a, b)).sum()) if a.max(initial=0) > 1 or b.max(initial=0) > 1 \
        else int(np.sum(a != b))


def greedy_select_tests(bits, n_select: int = 256, threshold: float = 0.2) -> list[int]:
    """rBRIEF's greedy search (steps 1–4, eqs. 8–13) over a training matrix of test results.

    ``bits``: (K, M) 0/1, row k = the M candidate tests on training patch k (eq. 8). Step 2 takes
    each test's mean over the K patches (the paper writes the mean per patch, m_1..m_k, but the
    quantity that must be near 0.5 is each *test's* mean over the patches: a test that is always
    0 or always 1 carries no information — Rublee et al. 2011, §4.3). Step 3 orders the tests by
    |mean − 0.5|; step 4 moves the first into R and each next one only when its |correlation| with
    every test in R is below ``threshold``. Returns the chosen column indices (≤ n_select).
    """
    B = np.asarray(bits, dtype=float)
    if B.ndim != 2:
        raise ValueError(f"bits must be a (K, M) matrix, got shape {B.shape}")
    order = np.argsort(np.abs(B.mean(axis=0) - 0.5), kind="stable")
    Z = B - B.mean(axis=0)
    norms = np.sqrt((Z**2).sum(axis=0))
    chosen: list[int] = []
    for j in order:
        if norms[j] == 0:
            continue
        if chosen:
            corr = (Z[:, chosen].T @ Z[:, j]) / (norms[chosen] * norms[j])
            if np.max(np.abs(corr)) >= threshold:
                continue
        chosen.append(int(j))
        if len(chosen) == n_select:
            break
    return chosen

"""The whole recognition of Fig. 1: ORB → kNN + ratio test → RANSAC homography → mark centroids,
then depth → camera frame → robot frame → holding points (paper §III–IV).

:func:`detect_bracket` is the chapter's fixed API: an RGB uint8 frame in, a
:class:`Detection` out (found, reason, the four mark centroids in image pixels TL, TR, BR, BL,
the reference → image homography). It never raises on a frame without the bracket: it says why.
:func:`locate_bracket` carries a detection into the robot frame with the depth frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import cv2
import numpy as np

from course_pkg.vision import bracket as br
from course_pkg.vision import camera as cam
from course_pkg.vision import marks as mk
from course_pkg.vision import matching, orb

#: A homography RANSAC supports with fewer inliers than this is taken for chance (a frame without
#: the bracket gives 4–9 chance inliers among its ratio-test survivors).
MIN_INLIERS = 15
#: The homography of the four found marks must send 90 % of RANSAC's inliers within this (px) of
#: their matches: four blue blobs in the right places, not four blue things near them (found
#: brackets: 1.6–3.2 px; a blue disc 32 px from a covered mark: 20 px).
MARKS_AGREE_PX = 6.0
MARK_NAMES = ("top_left", "top_right", "bottom_right", "bottom_left")
#: ORB features of the reference image: its 600 strongest. The reference is small (480 x 320) and
#: seen square-on; its weaker corners mostly match wrongly (on 30 scenes: 2000 reference features
#: found 87 %, 1000 and 600 found 93 %, and the brute-force matching cost falls with their number).
REFERENCE_FEATURES = 600


@dataclass
class Detection:
    """What :func:`detect_bracket` found. ``corners_px``: (4, 2) mark centroids (x, y) px, TL, TR,
    BR, BL (None unless found). ``homography``: (3, 3) reference → image (None if none was found).
    ``reason``: why not found ("" when found). The rest is for the figures of the pages."""

    found: bool
    reason: str
    corners_px: np.ndarray | None = None
    homography: np.ndarray | None = None
    n_keypoints: int = 0
    n_good: int = 0
    n_inliers: int = 0
    details: dict = field(default_factory=dict, repr=False)


@functools.lru_cache(maxsize=4)
def reference_features(n_features: int = REFERENCE_FEATURES):
    """ORB keypoints, descriptors and points ((N, 2) px) of the reference image (computed once)."""
    gray = cv2.cvtColor(br.reference_image(), cv2.COLOR_RGB2GRAY)
    kps, des = orb.detect_and_describe(gray, n_features)
    return kps, des, np.array([k.pt for k in kps], float).reshape(-1, 2)


def reference_outline() -> np.ndarray:
    """The reference image's border (4, 2) px: the printed area's outline."""
    W, H = br.REFERENCE_SIZE
    return np.array([[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]])


def check_rgb_image(image, name: str = "image") -> np.ndarray:
    """``image`` if it is an RGB uint8 array (H, W, 3) of at least 32 x 32, else ValueError naming it."""
    if not isinstance(image, np.ndarray):
        raise ValueError(f"{name} must be a numpy array (RGB uint8, H x W x 3), got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ValueError(f"{name} must be uint8 (RGB, H x W x 3), got dtype {image.dtype}")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"{name} must be RGB with shape (H, W, 3), got shape {image.shape}")
    if image.shape[0] < 32 or image.shape[1] < 32:
        raise ValueError(f"{name} must be at least 32 x 32 pixels, got shape {image.shape}")
    return np.ascontiguousarray(image)


def _homography_problem(H: np.ndarray, shape) -> str:
    """Why H cannot be the bracket seen by a camera ("" if it can)."""
    outline = matching.apply_homography(H, reference_outline())
    if not np.all(np.isfinite(outline)):
        return "degenerate homography: the outline goes to infinity"
    q = outline.astype(np.float32).reshape(-1, 1, 2)
    if not cv2.isContourConvex(q):
        return "degenerate homography: the projected outline is not convex"
    area = cv2.contourArea(q, oriented=True)
    if area <= 0:
        return "degenerate homography: the outline is mirrored"
    h, w = shape[:2]
    if area < 0.002 * w * h:
        return f"degenerate homography: the outline covers only {area:.0f} px²"
    sides = np.linalg.norm(np.roll(outline, -1, axis=0) - outline, axis=1)
    if sides.min() < 0.15 * sides.max():
        return "degenerate homography: the outline is squashed"
    return ""


def detect_bracket(image, *, n_features: int = orb.N_FEATURES, ratio: float = matching.RATIO,
                   keep_stages: bool = False) -> Detection:
    """Find the bracket and its four blue marks in an RGB uint8 frame (Fig. 1's pipeline).

    1. ORB keypoints and descriptors of the frame (§3.1–3.2; 2000 features);
    2. brute-force Hamming kNN (k = 2) from the reference, ratio test d1/d2 < 0.8 (eq. 14);
    3. RANSAC homography reference → frame (eq. 15), checked for degeneracy and support;
    4. pixels outside the projected outline cleared (Fig. 10), the HSV range (Fig. 11), 3 x 3
       erosion and dilation (Figs. 12–13), Canny (Fig. 14), centroids from moments (eqs. 20–21),
       each assigned to the mark the homography predicts nearest.

    Returns a :class:`Detection`; ``found`` is False with a ``reason`` for a frame without
    features, without the bracket, with fewer than 4 good matches, with a degenerate homography,
    or with a mark hidden. Raises ``ValueError`` naming ``image`` when it is not RGB uint8 (H, W, 3).
    """
    img = check_rgb_image(image)
    gray = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    kps, des = orb.detect_and_describe(gray, n_features)
    stages = {} if keep_stages else None
    if des is None or len(kps) < 4:
        return Detection(False, f"no features: ORB found {len(kps)} keypoints", n_keypoints=len(kps))
    kr, dr, pr = reference_features()
    good, pairs = matching.match_knn(dr, des, ratio)
    if len(good) < 4:
        return Detection(False, f"fewer than 4 good matches ({len(good)})", n_keypoints=len(kps), n_good=len(good))
    src = pr[[m.queryIdx for m in good]]
    dst = np.array([kps[m.trainIdx].pt for m in good], float)
    H, inliers = matching.find_homography(src, dst)
    base = dict(n_keypoints=len(kps), n_good=len(good), n_inliers=int(inliers.sum()))
    details = dict(keypoints=kps, good=good, pairs=pairs, src=src, dst=dst, inliers=inliers)
    if H is None:
        return Detection(False, "no homography: RANSAC found no consistent set", details=details, **base)
    if inliers.sum() < MIN_INLIERS:
        return Detection(False, f"no bracket: only {int(inliers.sum())} matches agree on a homography "
                         f"(< {MIN_INLIERS})", homography=H, details=details, **base)
    problem = _homography_problem(H, img.shape)
    if problem:
        return Detection(False, problem, homography=H, details=details, **base)

    # the outline grown by 10 % about its centre: a homography from few, clustered inliers can be
    # off by several pixels at a far corner, and clearing a mark away would lose it
    outline = matching.apply_homography(H, reference_outline())
    outline = outline.mean(axis=0) + 1.10 * (outline - outline.mean(axis=0))
    masked = mk.mask_outside(img, outline)
    hsv = mk.hsv_mask(masked)
    opened = mk.open_3x3(hsv)
    cents, areas = mk.blob_centroids(opened)
    predicted = matching.apply_homography(H, br.REFERENCE_MARKS_PX)
    # the mark's radius in the frame, from H: how far the rim of the reference disc lands
    r_ref = br.MARK_RADIUS * br.PIXELS_PER_M
    rim = np.vstack([matching.apply_homography(H, br.REFERENCE_MARKS_PX + d)
                     for d in ([r_ref, 0], [0, r_ref], [-r_ref, 0], [0, -r_ref])]).reshape(4, 4, 2)
    r_img = np.linalg.norm(rim - predicted[None], axis=2).mean(axis=0)
    # each mark takes a blob of at least a third of its expected area, by the least total distance
    # to where H predicts the marks (Hungarian), within 60 % of the marks' spacing: an H from a few
    # clustered inliers can be tens of pixels off at a far corner, the marks themselves are not
    spacing = np.linalg.norm(predicted - np.roll(predicted, 1, axis=0), axis=1).min()
    corners = np.full((4, 2), np.nan)
    big = areas > 0.35 * np.pi * r_img.min() ** 2
    cand = cents[big]
    if len(cand):
        from scipy.optimize import linear_sum_assignment

        cost = np.linalg.norm(predicted[:, None] - cand[None], axis=2)
        for i, j in zip(*linear_sum_assignment(cost)):
            if cost[i, j] < 0.6 * spacing:
                corners[i] = cand[j]
    if keep_stages:
        details.update(masked=masked, hsv=hsv, opened=opened, edges=mk.canny(opened), predicted=predicted,
                       blob_centroids=cents)
    missing = [MARK_NAMES[i] for i in range(4) if np.isnan(corners[i, 0])]
    if missing:
        return Detection(False, "mark hidden: " + ", ".join(missing), homography=H, details=details, **base)
    # the four marks fix a homography of their own; RANSAC's inliers must agree with it
    H_marks = cv2.getPerspectiveTransform(br.REFERENCE_MARKS_PX.astype(np.float32), corners.astype(np.float32))
    if _homography_problem(H_marks, img.shape):
        return Detection(False, "marks out of place: " + _homography_problem(H_marks, img.shape),
                         homography=H, details=details, **base)
    gap = np.percentile(np.linalg.norm(matching.apply_homography(H_marks, src[inliers]) - dst[inliers], axis=1), 90)
    if gap > MARKS_AGREE_PX:
        return Detection(False, "marks out of place: the matches disagree with them "
                         f"(90th percentile {gap:.1f} px)",
                         homography=H, details=details, **base)
    return Detection(True, "", corners_px=corners, homography=H, details=details, **base)


@dataclass
class Location:
    """The bracket in the robot frame: marks (4, 3) m, holding points (2, 3) m; or why not."""

    found: bool
    reason: str
    marks_robot: np.ndarray | None = None
    holding_robot: np.ndarray | None = None
    depths: np.ndarray | None = None


#: How :func:`locate_bracket` reads depth: the three per-mark ways of
#: :func:`course_pkg.vision.camera.depth_at`, or ``"face"`` — one plane through the whole face.
LOCATE_METHODS = cam.DEPTH_METHODS + ("face",)


def locate_bracket(detection: Detection, depth_image, waist_angle: float, method: str = "face") -> Location:
    """§4.4: each mark's centroid and its depth → camera frame (deprojection) → robot frame
    (eq. 23 with the Table I chain) → the holding points (the bracket fitted to the four marks).

    ``depth_image``: (H, W) m, 0 where missing; ``method``: how depth is read — ``"face"`` (the
    default): one plane fitted to every reading on the face between the marks
    (:func:`course_pkg.vision.camera.face_plane_depths`), read at the four centroids, provided each
    mark has a reading in its 7 x 7 window; or per mark, ``"pixel"``, ``"median"``, ``"plane"``
    (:func:`course_pkg.vision.camera.depth_at`). Not found when the detection was not, when a
    mark has no depth, or when the four points do not fit the bracket's mark layout.
    """
    if method not in LOCATE_METHODS:
        raise ValueError(f"method must be one of {LOCATE_METHODS}, got {method!r}")
    if not detection.found:
        return Location(False, detection.reason)
    if method == "face":
        seen = np.array([cam.depth_at(depth_image, c, "median") for c in detection.corners_px])
        z = np.where(np.isfinite(seen), cam.face_plane_depths(depth_image, detection.corners_px), np.nan)
    else:
        z = np.array([cam.depth_at(depth_image, c, method) for c in detection.corners_px])
    if np.any(~np.isfinite(z)):
        names = [MARK_NAMES[i] for i in np.nonzero(~np.isfinite(z))[0]]
        return Location(False, "missing depth at mark: " + ", ".join(names), depths=z)
    marks_robot = cam.camera_to_robot(cam.deproject(detection.corners_px, z), waist_angle)
    try:
        holding = br.holding_points_from_marks(marks_robot)
    except ValueError as exc:
        return Location(False, str(exc), marks_robot=marks_robot, depths=z)
    return Location(True, "", marks_robot=marks_robot, holding_robot=holding, depths=z)

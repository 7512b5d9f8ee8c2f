"""The bracket the robot picks up: geometry, reference image and holding points (paper §III, §4.4).

The geometry is ``models/vision_bracket.json`` (every number there is our assumption: the paper
gives none). Bracket frame: origin at the centre of the plate's underside, x along the long edge
(right in the reference image), y along the short edge (up in the reference image), z up.

The reference image (``models/vision_bracket_reference.png``, made by :func:`make_reference_image`
and shipped so that every run reads the same pixels) is the plate's printed area seen square-on at
2 px/mm: a printed texture ORB finds corners in, and the four blue corner marks.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np

from course_pkg.paths import model_path
from course_pkg.validation import as_float, as_float_array

REFERENCE_FILE = "vision_bracket_reference.png"


@functools.lru_cache(maxsize=1)
def geometry() -> dict:
    """The parsed ``models/vision_bracket.json`` (read once)."""
    with open(model_path("vision_bracket.json")) as f:
        return json.load(f)


_G = geometry()
#: Plate size (x, y, z) in m.
PLATE_SIZE = np.array(_G["plate"]["size"], dtype=float)
#: Height of the printed top surface above the bracket origin (m).
TOP_Z = float(PLATE_SIZE[2])
#: Printed-area size (x, y) in m and its resolution in the reference image (px per m).
PRINTED_SIZE = np.array(_G["printed_area"]["size"], dtype=float)
PIXELS_PER_M = float(_G["printed_area"]["pixels_per_m"])
#: Reference image size (width, height) in px.
REFERENCE_SIZE = (int(round(PRINTED_SIZE[0] * PIXELS_PER_M)), int(round(PRINTED_SIZE[1] * PIXELS_PER_M)))
#: The four marks' centres in the bracket frame, (4, 3) m, order TL, TR, BR, BL (on the top surface).
MARKS_BRACKET = np.column_stack([np.array(_G["marks"]["centres"], dtype=float), np.full(4, TOP_Z)])
MARK_RADIUS = float(_G["marks"]["radius"])
MARK_RGB = tuple(int(c) for c in _G["marks"]["rgb"])
#: Tab boxes: size (x, y, z) in m, centres (2, 3) in the bracket frame; the holding points are the
#: tab centres, tab 0 beside the bottom-left mark, tab 1 beside the bottom-right mark.
TAB_SIZE = np.array(_G["tabs"]["size"], dtype=float)
HOLDING_POINTS_BRACKET = np.array(_G["tabs"]["centres"], dtype=float)
MASS = float(_G["mass"])
TABLE_TOP_Z = float(_G["table"]["top_z"])
NOMINAL_POSITION = np.array(_G["table"]["nominal_position"], dtype=float)
NOMINAL_YAW = float(_G["table"]["nominal_yaw"])


def bracket_to_reference_px(points_xy) -> np.ndarray:
    """Bracket-frame (x, y) on the top surface (N, 2), m → reference-image pixels (u, v), (N, 2).

    Pixel centres at integers (OpenCV's convention): ``u = (x + W/2)·s − ½``, ``v = (H/2 − y)·s − ½``.
    """
    xy = as_float_array("points_xy", points_xy, (None, 2))
    half = PRINTED_SIZE / 2
    return np.column_stack([(xy[:, 0] + half[0]) * PIXELS_PER_M - 0.5,
                            (half[1] - xy[:, 1]) * PIXELS_PER_M - 0.5])


def reference_px_to_bracket(pixels) -> np.ndarray:
    """Inverse of :func:`bracket_to_reference_px`: reference pixels (N, 2) → bracket (x, y, z) on top, (N, 3) m."""
    uv = as_float_array("pixels", pixels, (None, 2))
    half = PRINTED_SIZE / 2
    x = (uv[:, 0] + 0.5) / PIXELS_PER_M - half[0]
    y = half[1] - (uv[:, 1] + 0.5) / PIXELS_PER_M
    return np.column_stack([x, y, np.full(len(uv), TOP_Z)])


#: (4, 2) centres of the four marks in the reference image (x, y) px, order TL, TR, BR, BL.
REFERENCE_MARKS_PX = bracket_to_reference_px(MARKS_BRACKET[:, :2])
REFERENCE_MARKS_PX.setflags(write=False)


def _texture_colours(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` print colours (RGB uint8) none of which falls in the paper's blue HSV range.

    Hues are drawn from OpenCV's 0–179 scale outside 85–135 (the blue band and a margin), so the
    only blue on the bracket is its four marks.
    """
    import cv2

    hue = rng.choice(np.r_[0:85, 136:180], size=n)
    sat = rng.integers(60, 230, size=n)
    val = rng.integers(40, 230, size=n)
    hsv = np.stack([hue, sat, val], axis=1).astype(np.uint8)[None]
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0]


def make_reference_image(seed: int = 4) -> np.ndarray:
    """Draw the reference image: a printed, corner-rich texture and the four blue marks.

    Drawn at 4× and averaged down (``cv2.INTER_AREA``), so that each mark's anti-aliased disc has
    its centroid at :data:`REFERENCE_MARKS_PX` to a small fraction of a pixel. Returns RGB uint8
    (H, W, 3) = (320, 480, 3). This is how ``models/vision_bracket_reference.png`` was made.
    """
    import cv2

    up = 4
    W, H = REFERENCE_SIZE
    rng = np.random.default_rng(seed)
    img = np.full((H * up, W * up, 3), (226, 218, 200), np.uint8)  # cream card
    colours = _texture_colours(rng, 120)
    k = 0
    for _ in range(45):  # filled shapes: corners for FAST at every scale
        c = tuple(int(v) for v in colours[k % len(colours)]); k += 1
        x, y = rng.integers(0, W * up), rng.integers(0, H * up)
        s = int(rng.integers(20, 160))
        kind = rng.integers(0, 3)
        if kind == 0:
            cv2.rectangle(img, (int(x), int(y)), (int(x + s), int(y + s * rng.uniform(0.4, 1.5))), c, -1)
        elif kind == 1:
            cv2.circle(img, (int(x), int(y)), s // 2, c, -1, cv2.LINE_AA)
        else:
            pts = (rng.uniform(-s, s, (int(rng.integers(3, 6)), 2)) + (x, y)).astype(np.int32)
            cv2.fillPoly(img, [pts], c, cv2.LINE_AA)
    for _ in range(30):  # stitching-line-like strokes
        c = tuple(int(v) for v in colours[k % len(colours)]); k += 1
        p0 = rng.integers(0, (W * up, H * up))
        p1 = p0 + rng.integers(-400, 400, 2)
        cv2.line(img, tuple(int(v) for v in p0), tuple(int(v) for v in p1), c, int(rng.integers(4, 14)), cv2.LINE_AA)
    words = ["SHOE-UPPER", "BRACKET 4B", "L/R", "SEW LINE", "NCHU", "7-DOF", "ORB", "size 42"]
    for i in range(14):
        c = tuple(int(v) for v in colours[k % len(colours)]); k += 1
        org = (int(rng.integers(0, W * up - 300)), int(rng.integers(60, H * up)))
        cv2.putText(img, words[i % len(words)], org, cv2.FONT_HERSHEY_SIMPLEX, float(rng.uniform(1.5, 3.5)),
                    c, int(rng.integers(4, 10)), cv2.LINE_AA)
    # the marks: a white square backing and a blue disc, centred exactly (sub-pixel, shift = 4 bits)
    shift = 4
    half_back = _G["marks"]["backing_half_size"] * PIXELS_PER_M * up
    for u, v in REFERENCE_MARKS_PX:
        cu, cv_ = up * u + (up - 1) / 2, up * v + (up - 1) / 2  # hi-res pixel centre of (u, v)
        cv2.rectangle(img, (int(round(cu - half_back)), int(round(cv_ - half_back))),
                      (int(round(cu + half_back)), int(round(cv_ + half_back))), (250, 250, 250), -1)
        cv2.circle(img, (int(round(cu * 2**shift)), int(round(cv_ * 2**shift))),
                   int(round(MARK_RADIUS * PIXELS_PER_M * up * 2**shift)), MARK_RGB, -1, cv2.LINE_AA, shift)
    return cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)


@functools.lru_cache(maxsize=1)
def _reference_cached() -> np.ndarray:
    import cv2

    bgr = cv2.imread(str(model_path(REFERENCE_FILE)), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"could not read the reference image {REFERENCE_FILE}")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    rgb.setflags(write=False)
    return rgb


def reference_image() -> np.ndarray:
    """The bracket's reference image, RGB ``uint8`` (H, W, 3) = (320, 480, 3); a fresh copy."""
    return _reference_cached().copy()


def bracket_pose(x: float, y: float, yaw: float, table_z: float = TABLE_TOP_Z) -> np.ndarray:
    """``robot T bracket`` for a bracket lying flat on the table at (x, y) m with heading ``yaw`` (rad).

    ``yaw`` is the angle of the bracket's x axis from the robot's x axis; the nominal −π/2 has the
    bracket facing the robot (its bottom marks nearer). Returns (4, 4).
    """
    x, y, yaw = as_float("x", x), as_float("y", y), as_float("yaw", yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [x, y, as_float("table_z", table_z)]
    return T


def transform_points(T, points) -> np.ndarray:
    """Apply the homogeneous transform ``T`` (4, 4) to ``points`` (N, 3): returns (N, 3)."""
    T = as_float_array("T", T, (4, 4))
    pts = as_float_array("points", points, (None, 3))
    return pts @ T[:3, :3].T + T[:3, 3]


def fit_bracket_pose(marks_robot) -> tuple[np.ndarray, float]:
    """The rigid ``robot T bracket`` that best maps :data:`MARKS_BRACKET` onto ``marks_robot``.

    Least squares over rotations and translations (Kabsch / Umeyama without scale, via the SVD).
    ``marks_robot``: (4, 3) m, order TL, TR, BR, BL. Returns (T (4, 4), rms residual in m).
    """
    P = as_float_array("marks_robot", marks_robot, (4, 3))
    Q = MARKS_BRACKET
    pc, qc = P.mean(axis=0), Q.mean(axis=0)
    U, _, Vt = np.linalg.svd((Q - qc).T @ (P - pc))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = pc - R @ qc
    rms = float(np.sqrt(np.mean(np.sum((transform_points(T, Q) - P) ** 2, axis=1))))
    return T, rms


#: A fit worse than this (rms, m) means the four points are not the bracket's marks.
MARK_FIT_TOLERANCE_M = 0.010


def holding_points_from_marks(marks_robot) -> np.ndarray:
    """The two holding points (tab centres) in the robot frame from the four marks, (2, 3) m.

    ``marks_robot``: (4, 3) mark centres on the top surface in the robot frame (m), order TL, TR,
    BR, BL. The bracket frame is fitted to all four marks (:func:`fit_bracket_pose`) and the tab
    centres are carried through it: row 0 is the tab beside the bottom-left mark, row 1 the tab
    beside the bottom-right one. This is the paper's "top surface minus z_offset" (eq. 23) made
    general: it holds for a tilted bracket and uses all four marks, not one. Raises ``ValueError``
    (naming ``marks_robot``) when the four points do not match the marks' layout within
    :data:`MARK_FIT_TOLERANCE_M`.
    """
    T, rms = fit_bracket_pose(marks_robot)
    if rms > MARK_FIT_TOLERANCE_M:
        raise ValueError(f"marks_robot do not match the bracket's mark layout: rms residual "
                         f"{rms * 1000:.1f} mm > {MARK_FIT_TOLERANCE_M * 1000:.0f} mm")
    return transform_points(T, HOLDING_POINTS_BRACKET)

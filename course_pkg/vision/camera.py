"""The head's RGB-D camera: intrinsics, deprojection and the Table I DH chain (paper §4.4).

Frames
------
* **robot frame** (``robot``): fixed to the robot's base. Origin in the middle of the first axis of
  the two arms (the paper: "the origin of the robot frame is in the middle of the first axis of the
  dual arms") when the waist is at 0; z up along the waist axis, x forward, y to the robot's left.
  The waist turns everything above it (head and arms) about this z axis.
* **waist frame**: the robot frame turned by the waist angle, ``T_robot_waist = Rz(waist_angle)``.
  The paper's chain of Table I starts here (the head turns with the waist).
* **camera frame** (``camera``): OpenCV / RealSense optical frame: origin at the optical centre,
  x right in the image, y down in the image, z forward along the optical axis (depth is z).

Where each number comes from
----------------------------
``TABLE_I`` holds the DH rows of the paper's Table I (θ_home, d, a, α) with the lengths LH1..LH3
it names but never gives; ``LH1``, ``LH2``, ``LH3`` are our assumptions (a head 0.35 m above the
shoulder axis, a short bracket forward, a D435 body in front of its tilt axis). θh = −50° is the
paper's ("We fixed the rotational angle θh of the RGB-D camera as −50°").

Erratum (Table I vs eq. 22): Table I prints α = 90° for the rows P4 and Image, but the matrices
printed in eq. (22) are those of α = −90° (the P4 matrix's first row reads cos θh, 0, −sin θh,
LH3 cos θh; the last matrix is [[0, 0, 1], [−1, 0, 0], [0, −1, 0]]). Only α = −90° gives a camera
whose z axis looks out of the lens (forward and 50° down) with x to the right: with the printed
α = +90° the optical axis points backwards into the head. ``TABLE_I`` uses −90°;
``TABLE_I_AS_PRINTED`` keeps the printed values for the erratum test
(tests/test_vision_camera.py::test_table_i_printed_alpha_looks_backwards).

Eq. (23) is printed with the camera vector [x_cam x_cam 1]ᵀ; it is [x_cam y_cam z_cam 1]ᵀ, see
:func:`camera_to_robot`.
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.validation import as_float, as_float_array

# --- intrinsics -------------------------------------------------------------------------------
#: Image size of the colour stream (width, height) in pixels.
IMAGE_SIZE = (640, 480)

#: Pinhole intrinsics (pixels) typical of a RealSense D435 colour stream at 640x480 (each unit's
#: factory calibration differs by a few pixels; these are representative, not one unit's).
#: Horizontal field of view 2 atan(320/615) = 55°, vertical 42°. No lens distortion (the D435's
#: colour stream reports Brown-Conrady coefficients of ~0 after rectification).
K = np.array([[615.0, 0.0, 320.5],
              [0.0, 615.0, 240.5],
              [0.0, 0.0, 1.0]])

#: Depth range (m) over which the D435 returns depth; outside it a pixel reads 0 (missing).
DEPTH_RANGE_M = (0.28, 3.0)

# --- Table I ----------------------------------------------------------------------------------
#: Paper: "LH1 means the length from origin to the back of the camera" (vertical, d of P1).
#: Not given in the paper; assumed: the head 0.35 m above the shoulder axis.
LH1 = 0.35
#: Paper: "LH2 is the length from back of camera to the axis of camera" (a of P2). Assumed 0.05 m.
LH2 = 0.05
#: Paper: "LH3 is defined from the axis of camera to the front of the camera" (a of P4): the tilt
#: axis to the optical centre. Assumed 0.03 m (a D435 is 25 mm deep, mounted on a bracket).
LH3 = 0.03
#: Paper: "We fixed the rotational angle θh of the RGB-D camera as −50°" (rad here).
THETA_H = math.radians(-50.0)

#: Table I, corrected (α of P4 and Image = −90°, as eq. (22)'s matrices have it): one row per joint
#: (name, θ_home [rad], d [m], a [m], α [rad], variable). P4's variable θ is θh, added to θ_home.
TABLE_I = (
    ("P1", 0.0, LH1, 0.0, 0.0, None),
    ("P2", 0.0, 0.0, LH2, 0.0, None),
    ("P3", 0.0, 0.0, 0.0, math.radians(90.0), None),
    ("P4", 0.0, 0.0, LH3, math.radians(-90.0), "theta_h"),
    ("Image", math.radians(-90.0), 0.0, 0.0, math.radians(-90.0), None),
)

#: Table I exactly as printed (α = 90° for P3, P4 and Image): kept for the erratum test only.
TABLE_I_AS_PRINTED = tuple(
    (name, th, d, a, math.radians(90.0) if name in ("P3", "P4", "Image") else al, var)
    for name, th, d, a, al, var in TABLE_I
)


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard (distal) DH link transform ``Rz(θ) Tz(d) Tx(a) Rx(α)``, shape (4, 4).

    Angles in rad, lengths in m. This is the form of every matrix in eq. (22).
    """
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def rot_z(angle: float) -> np.ndarray:
    """Homogeneous rotation about z by ``angle`` (rad), shape (4, 4)."""
    c, s = math.cos(angle), math.sin(angle)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def head_chain(theta_h: float = THETA_H, table=TABLE_I) -> np.ndarray:
    """``waist T camera = A_P1 A_P2 A_P3 A_P4(θh) A_Image`` (eq. 22 rebuilt from Table I), (4, 4)."""
    theta_h = as_float("theta_h", theta_h)
    T = np.eye(4)
    for _name, theta_home, d, a, alpha, variable in table:
        theta = theta_home + (theta_h if variable == "theta_h" else 0.0)
        T = T @ dh_transform(theta, d, a, alpha)
    return T


def camera_pose(waist_angle: float, theta_h: float = THETA_H) -> np.ndarray:
    """``robot T camera`` at the waist angle ``waist_angle`` (rad): (4, 4) homogeneous.

    ``Rz(waist_angle) · A_P1 A_P2 A_P3 A_P4(θh) A_Image`` (eq. 22 with Table I, α corrected; see
    the module docstring). Columns 0..2 are the camera's x (image right), y (image down) and
    z (optical axis) in the robot frame; column 3 is the optical centre (m).
    """
    waist_angle = as_float("waist_angle", waist_angle)
    return rot_z(waist_angle) @ head_chain(theta_h)


def camera_to_robot(points_cam, waist_angle: float, theta_h: float = THETA_H) -> np.ndarray:
    """Points in the camera frame → the robot frame (eq. 23 with [x_cam y_cam z_cam 1]ᵀ).

    ``points_cam``: (N, 3) in m, camera frame. Returns (N, 3) in m, robot frame. The paper's
    subtraction of z_offset (top surface → holding point) is done by
    :func:`course_pkg.vision.bracket.holding_points_from_marks` from the bracket's geometry.
    """
    pts = as_float_array("points_cam", points_cam, (None, 3))
    T = camera_pose(waist_angle, theta_h)
    return pts @ T[:3, :3].T + T[:3, 3]


def robot_to_camera(points_robot, waist_angle: float, theta_h: float = THETA_H) -> np.ndarray:
    """The inverse of :func:`camera_to_robot`: (N, 3) robot-frame points (m) → camera frame (m)."""
    pts = as_float_array("points_robot", points_robot, (None, 3))
    T = camera_pose(waist_angle, theta_h)
    return (pts - T[:3, 3]) @ T[:3, :3]


def _check_K(K) -> np.ndarray:
    K = as_float_array("K", K, (3, 3))
    if abs(np.linalg.det(K)) < 1e-12 or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"K must be an invertible intrinsic matrix with fx, fy > 0, got {K.tolist()}")
    if not np.allclose(K[2], [0.0, 0.0, 1.0]):
        raise ValueError(f"K must have last row [0, 0, 1], got {K[2].tolist()}")
    return K


def deproject(pixels, depth_m, K=K) -> np.ndarray:
    """Pixels with depth → points in the camera frame: ``X = z · K⁻¹ [u v 1]ᵀ`` (pinhole model).

    ``pixels``: (N, 2) image coordinates (u = column, v = row; pixel centres at integers, as
    OpenCV's). ``depth_m``: (N,) depth along the optical axis (z, m, > 0; a RealSense reads 0 for
    a missing pixel, which is refused here: handle it before). ``K``: (3, 3) intrinsics.
    Returns (N, 3) points (m) in the camera frame (x right, y down, z forward).
    """
    uv = as_float_array("pixels", pixels, (None, 2))
    z = as_float_array("depth_m", depth_m, (uv.shape[0],))
    if np.any(z <= 0):
        raise ValueError(f"depth_m must be positive (0 means missing depth), got {z.tolist()}")
    K = _check_K(K)
    rays = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(K).T
    return rays * z[:, None]


def project(points_cam, K=K) -> np.ndarray:
    """Camera-frame points (N, 3), m, z > 0 → pixels (N, 2): ``[u v 1]ᵀ ∝ K X`` (pinhole model)."""
    pts = as_float_array("points_cam", points_cam, (None, 3))
    if np.any(pts[:, 2] <= 0):
        raise ValueError("points_cam must all lie in front of the camera (z > 0)")
    K = _check_K(K)
    uvw = pts @ K.T
    return uvw[:, :2] / uvw[:, 2:3]


# --- reading depth at a pixel (§4.4: "the depth is detected from the RGB-D sensor depth frame") --
DEPTH_METHODS = ("pixel", "median", "plane")


def depth_at(depth_image, pixel, method: str = "plane", radius: int | None = None, K=K) -> float:
    """Depth (m) at an image point, read three ways; NaN when the sensor gives nothing there.

    * ``"pixel"``: the one pixel nearest ``pixel`` (0 = missing → NaN);
    * ``"median"``: the median of the valid (non-zero) pixels in a (2r+1)² window, r = 3;
    * ``"plane"``: a plane fitted to the valid pixels of a (2r+1)² window (r = 7) by
      :func:`fit_inverse_depth_plane`, read at the sub-pixel ``pixel`` — ~200 readings.

    ``depth_image``: (H, W) m, 0 where missing. ``pixel``: (u, v) px.
    """
    if method not in DEPTH_METHODS:
        raise ValueError(f"method must be one of {DEPTH_METHODS}, got {method!r}")
    D = np.asarray(depth_image)
    if D.ndim != 2:
        raise ValueError(f"depth_image must be (H, W), got shape {D.shape}")
    u, v = as_float_array("pixel", pixel, (2,))
    ui, vi = int(round(u)), int(round(v))
    h, w = D.shape
    if not (0 <= ui < w and 0 <= vi < h):
        return float("nan")
    if method == "pixel":
        z = float(D[vi, ui])
        return z if z > 0 else float("nan")
    r = radius if radius is not None else (3 if method == "median" else 7)
    v0, v1, u0, u1 = max(vi - r, 0), min(vi + r + 1, h), max(ui - r, 0), min(ui + r + 1, w)
    win = D[v0:v1, u0:u1].astype(float)
    valid = win > 0
    if method == "median":
        return float(np.median(win[valid])) if valid.any() else float("nan")
    if valid.sum() < 12:
        return float("nan")
    vv, uu = np.nonzero(valid)
    coef = fit_inverse_depth_plane(np.column_stack([uu + u0, vv + v0]), win[valid])
    inv = float(coef @ [u, v, 1.0])
    return 1.0 / inv if inv > 0 else float("nan")


def fit_inverse_depth_plane(pixels, depth_m) -> np.ndarray:
    """A plane seen by the camera, fitted to depth readings: coefficients (a, b, c) with
    1/z = a u + b v + c, (3,).

    For a plane n·X = d and X = z K⁻¹[u v 1]ᵀ, 1/z = n·K⁻¹[u v 1]ᵀ / d is linear in (u, v): an
    ordinary least-squares fit whose only noisy variable is the measured one. (An orthogonal,
    SVD fit of the deprojected points is biased here: the D435's noise runs along the viewing
    rays, 50° off the table's normal, and tilts the fitted plane by ~2 mm over the bracket.)
    One pass drops readings more than 3σ off. ``pixels`` (N, 2), ``depth_m`` (N,) > 0.
    """
    uv = as_float_array("pixels", pixels, (None, 2))
    z = as_float_array("depth_m", depth_m, (len(uv),))
    if len(uv) < 3 or np.any(z <= 0):
        raise ValueError("depth_m must hold at least 3 positive readings")
    A = np.column_stack([uv, np.ones(len(uv))])
    y = 1.0 / z
    keep = np.ones(len(y), bool)
    for _ in range(2):
        coef = np.linalg.lstsq(A[keep], y[keep], rcond=None)[0]
        res = y - A @ coef
        new = np.abs(res) <= 3 * max(res[keep].std(), 1e-12)
        if new.sum() < 3 or np.array_equal(new, keep):
            break
        keep = new
    return coef


def face_plane_depths(depth_image, corners_px, shrink: float = 0.85, min_points: int = 50) -> np.ndarray:
    """Depth (m) at each corner from ONE plane (:func:`fit_inverse_depth_plane`) fitted to every
    valid depth pixel inside the quadrilateral of the corners, shrunk by ``shrink`` about its
    centre (off the edges): the bracket's face between its marks is flat, so thousands of readings
    fix it. ``corners_px`` (N, 2). All NaN when fewer than ``min_points`` pixels there have depth."""
    import cv2

    D = np.asarray(depth_image)
    quad = as_float_array("corners_px", corners_px, (None, 2))
    poly = quad.mean(axis=0) + shrink * (quad - quad.mean(axis=0))
    inside = np.zeros(D.shape, np.uint8)
    cv2.fillConvexPoly(inside, np.round(poly * 16).astype(np.int32), 1, cv2.LINE_8, 4)
    vv, uu = np.nonzero((inside > 0) & (D > 0))
    if len(vv) < min_points:
        return np.full(len(quad), np.nan)
    coef = fit_inverse_depth_plane(np.column_stack([uu, vv]), D[vv, uu])
    inv = np.column_stack([quad, np.ones(len(quad))]) @ coef
    return np.where(inv > 0, 1.0 / np.where(inv > 0, inv, 1.0), np.nan)

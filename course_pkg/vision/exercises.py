"""Exercises of the vision chapter (notebook ``vision``; each id is ``vision.<the function's name>``).

The ratio test (eq. 14), the blue-mark mask with its 3 x 3 opening (§4.1–4.2), a centroid from
image moments (eqs. 20–21), pixel + depth deprojection, the camera pose from the DH table (eq. 22,
Table I), one damped-least-squares IK step, and (the simulator exercise) the servo step that
drives a DART arm onto a mark the head camera located. Each is checked against the package's reference on
edge cases first, then bad inputs (which must raise ValueError), then seeded random inputs.
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.validation import as_float
from course_pkg.vision import camera, marks, matching, reach
from course_pkg.vision.detect import check_rgb_image


def ratio_test(distances, ratio=0.8):
    """Reference: eq. (14), keep match i when d1/d2 < ratio; ``distances`` (N, 2) sorted per row."""
    return matching.ratio_test(distances, ratio)


def blue_mark_mask(rgb):
    """Reference: §4.1–4.2, the paper's HSV range (OpenCV scale) then a 3 x 3 erosion and dilation;
    ``rgb`` uint8 (H, W, 3) → uint8 (H, W) of 0 / 255."""
    return marks.open_3x3(marks.hsv_mask(check_rgb_image(rgb, "rgb")))


def centroid(image):
    """Reference: eqs. (20)–(21) corrected, (m10/m00, m01/m00) of a non-negative (H, W) image."""
    return marks.centroid(image)


def deproject(pixels, depth_m, K):
    """Reference: (N, 2) pixels with (N,) depths (m) → (N, 3) camera-frame points."""
    return camera.deproject(pixels, depth_m, K)


def camera_pose(waist_angle, theta_h):
    """Reference: robot T camera = Rz(waist) A_P1 A_P2 A_P3 A_P4(θh) A_Image (Table I corrected)."""
    return camera.camera_pose(waist_angle, theta_h)


def dls_step(J, error, damping):
    """Reference: Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, the damped-least-squares step (the arms' ik module)."""
    from course_pkg.vision import ik

    return ik.dls_step(J, error, damping)


# --------------------------------------------------------------------------- cases

def _ratio_cases(rng):
    cases = [
        Case((np.array([[10.0, 20.0], [17.0, 20.0], [15.0, 16.0]]), 0.8),
             "edge: ratios 0.5, 0.85, 0.94: only the first is kept"),
        Case((np.array([[16.0, 20.0]]), 0.8), "edge: d1/d2 = 0.8 exactly is not kept (the test is strict)"),
        Case((np.array([[0.0, 0.0], [0.0, 5.0]]), 0.8),
             "edge: d1 = d2 = 0 (two identical neighbours) is ambiguous: not kept; d1 = 0 < d2 is kept"),
        Case((np.zeros((0, 2)), 0.8), "edge: no match at all: an empty result"),
        Case((np.array([[30.0, 40.0], [30.0, 36.0]]), 0.7), "edge: another threshold, 0.7"),
        Case((np.array([[20.0, 10.0]]), 0.8), "bad input: d1 > d2 (not sorted) must raise ValueError"),
        Case((np.array([[1.0, 2.0, 3.0]]), 0.8), "bad input: three distances per row must raise ValueError"),
        Case((np.array([[np.nan, 2.0]]), 0.8), "bad input: a NaN distance must raise ValueError"),
        Case((np.array([[1.0, 2.0]]), 0.0), "bad input: ratio 0 must raise ValueError"),
        Case((np.array([[1.0, 2.0]]), 1.5), "bad input: ratio 1.5 must raise ValueError"),
        Case((np.array([[-1.0, 2.0]]), 0.8), "bad input: a negative distance must raise ValueError"),
    ]
    for _ in range(4):
        d = np.sort(rng.integers(0, 120, (int(rng.integers(5, 60)), 2)), axis=1).astype(float)
        cases.append(Case((d, 0.8), "random Hamming distances (0-119 bits), ratio 0.8"))
    cases.append(Case((np.sort(rng.uniform(0, 50, (20, 2)), axis=1), float(rng.uniform(0.5, 1.0))),
                      "random real distances and ratio"))
    return cases


def _mask_image(rng, h=48, w=64, n_marks=3, gain=1.0):
    img = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
    import cv2

    for _ in range(n_marks):
        c = (int(rng.integers(6, w - 6)), int(rng.integers(6, h - 6)))
        cv2.circle(img, c, int(rng.integers(3, 7)), tuple(int(v) for v in np.clip(np.array([25, 60, 160]) * gain, 0, 255)), -1)
    return img


def _mask_cases(rng):
    from course_pkg.vision.bracket import reference_image

    ref = reference_image()
    bright = np.clip(ref.astype(float) * 1.4, 0, 255).astype(np.uint8)
    speck = np.zeros((40, 40, 3), np.uint8)
    speck[10, 10] = (25, 60, 160)        # one blue pixel: the opening removes it
    speck[20:30, 20:30] = (25, 60, 160)  # a 10 x 10 blue square survives
    cases = [
        Case((ref,), "edge: the reference image: the four marks, nothing else"),
        Case((bright,), "edge: the reference 40 % brighter: the marks' V (160 → 224) passes the cap 208, they vanish"),
        Case((speck,), "edge: a single blue pixel is removed by the opening, a 10 x 10 square kept"),
        Case((np.zeros((40, 40, 3), np.uint8),), "edge: a black frame: V = 0 < 43, nothing"),
        Case((np.full((40, 40, 3), (160, 60, 25), np.uint8),), "edge: the mark colour with R and B swapped (orange): nothing"),
        Case((ref.astype(float),), "bad input: a float image must raise ValueError"),
        Case((ref[..., 0],), "bad input: a grey (H, W) image must raise ValueError"),
        Case((np.zeros((40, 40, 4), np.uint8),), "bad input: RGBA (4 channels) must raise ValueError"),
    ]
    for _ in range(3):
        cases.append(Case((_mask_image(rng, gain=float(rng.uniform(0.6, 1.3))),), "random noise image with blue discs"))
    return cases


def _centroid_cases(rng):
    disc = np.zeros((21, 31))
    yy, xx = np.mgrid[0:21, 0:31]
    disc[(xx - 20) ** 2 + (yy - 7) ** 2 <= 16] = 255
    cases = [
        Case((disc,), "edge: a disc of radius 4 at (x, y) = (20, 7): x is the column, y the row"),
        Case((np.eye(5),), "edge: the diagonal of a 5 x 5: (2, 2)"),
        Case((np.array([[0.0, 0.0, 1.0, 3.0]]),), "edge: weights 1 and 3 at x = 2, 3: x = 2.75 (grey levels weigh)"),
        Case((np.pad(np.ones((1, 1)), ((3, 0), (0, 6))),), "edge: one pixel at row 3, column 0: (0, 3)"),
        Case((np.zeros((4, 4)),), "bad input: an all-zero image (m00 = 0) must raise ValueError"),
        Case((np.ones((2, 2, 3)),), "bad input: a colour (H, W, 3) image must raise ValueError"),
        Case((np.array([[1.0, -1.0]]),), "bad input: a negative pixel must raise ValueError"),
        Case((np.array([[1.0, np.nan]]),), "bad input: a NaN pixel must raise ValueError"),
    ]
    for _ in range(3):
        cases.append(Case((rng.integers(0, 256, (int(rng.integers(5, 40)), int(rng.integers(5, 40)))).astype(float),),
                          "random grey-level image"))
    m = (rng.random((30, 50)) < 0.2).astype(float) * 255
    cases.append(Case((m,), "random binary mask (0 / 255)"))
    return cases


def _deproject_cases(rng):
    K = camera.K.copy()
    cases = [
        Case((np.array([[K[0, 2], K[1, 2]]]), np.array([0.7]), K), "edge: the principal point: straight ahead, (0, 0, 0.7)"),
        Case((np.array([[K[0, 2] + K[0, 0], K[1, 2]]]), np.array([0.5]), K),
             "edge: one focal length right of the principal point at 0.5 m: x = 0.5 (45°)"),
        Case((np.array([[0.0, 0.0], [639.0, 479.0]]), np.array([1.0, 2.0]), K), "edge: the frame's two far corners"),
        Case((np.array([[100.0, 50.0]]), np.array([1.0]),
              np.array([[600.0, 2.0, 300.0], [0.0, 590.0, 250.0], [0.0, 0.0, 1.0]])),
             "edge: a K with skew 2 and fx ≠ fy: solve with the whole K, not (u − cx)/fx alone"),
        Case((np.zeros((0, 2)), np.zeros(0), K), "edge: no pixel: (0, 3)"),
        Case((np.array([[1.0, 2.0]]), np.array([np.nan]), K), "bad input: a NaN depth must raise ValueError"),
        Case((np.array([[1.0, 2.0]]), np.array([0.0]), K), "bad input: depth 0 (missing) must raise ValueError"),
        Case((np.array([[1.0, 2.0]]), np.array([1.0]), np.zeros((3, 3))), "bad input: a singular K must raise ValueError"),
        Case((np.array([[1.0, 2.0]]), np.array([1.0, 2.0]), K), "bad input: 2 depths for 1 pixel must raise ValueError"),
        Case((np.array([1.0, 2.0, 3.0]), np.array([1.0]), K), "bad input: pixels of shape (3,) must raise ValueError"),
    ]
    for _ in range(3):
        n = int(rng.integers(1, 30))
        cases.append(Case((rng.uniform([0, 0], [640, 480], (n, 2)), rng.uniform(0.3, 3.0, n), K),
                          "random pixels and depths, the chapter's K"))
    f = float(rng.uniform(300, 900))
    K2 = np.array([[f, 0, rng.uniform(200, 400)], [0, f * rng.uniform(0.95, 1.05), rng.uniform(150, 300)], [0, 0, 1]])
    cases.append(Case((rng.uniform(0, 640, (10, 2)), rng.uniform(0.3, 3.0, 10), K2), "random pixels, a random K"))
    return cases


def _pose_cases(rng):
    th = camera.THETA_H
    cases = [
        Case((0.0, th), "edge: waist 0, θh = −50°: the camera 50° down, image x to the robot's right"),
        Case((0.0, 0.0), "edge: θh = 0: the optical axis horizontal, along the robot's x"),
        Case((math.pi / 2, th), "edge: the waist turned 90° to the left"),
        Case((-0.7, math.radians(-80)), "edge: waist −0.7 rad, camera nearly straight down"),
        Case((np.nan, th), "bad input: a NaN waist angle must raise ValueError"),
        Case((0.0, np.inf), "bad input: an infinite θh must raise ValueError"),
    ]
    for _ in range(4):
        cases.append(Case((float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-1.5, 0.5))),
                          "random waist angle and θh (rad)"))
    return cases


def _dls_cases(rng):
    J_sing = np.array([[1.0, 1.0], [1.0, 1.0]])
    cases = [
        Case((np.eye(3), np.array([0.1, -0.2, 0.3]), 0.0), "edge: J = I, λ = 0: the step is the error itself"),
        Case((np.eye(3), np.array([0.1, -0.2, 0.3]), 1.0), "edge: J = I, λ = 1: half the error"),
        Case((J_sing, np.array([1.0, -1.0]), 0.1),
             "edge: a singular J and an error it cannot reach: the damping keeps the step finite (0 here)"),
        Case((np.ones((3, 7)), np.zeros(3), 0.05), "edge: zero error: zero step (7 joints)"),
        Case((rng.normal(size=(6, 7)), np.array([0.01, 0, 0, 0, 0, 0]), 0.05),
             "edge: a 6 x 7 Jacobian (position and rotation, a 7-DOF arm), a 1 cm error"),
        Case((np.eye(3), np.array([0.1, 0.2]), 0.1), "bad input: a 2-vector error for a 3-row J must raise ValueError"),
        Case((np.eye(3), np.array([0.1, 0.2, 0.3]), -0.1), "bad input: a negative damping must raise ValueError"),
        Case((np.eye(3), np.array([0.1, np.nan, 0.3]), 0.1), "bad input: a NaN error must raise ValueError"),
    ]
    for _ in range(4):
        m, n = int(rng.choice([3, 6])), int(rng.integers(3, 8))
        cases.append(Case((rng.normal(size=(m, n)), rng.normal(0, 0.05, m), float(rng.uniform(0.0, 0.2))),
                          "random Jacobian, error and damping"))
    return cases


EXERCISES = [
    Exercise(id="vision.ratio_test", function="ratio_test", reference=ratio_test, make_cases=_ratio_cases,
             points=1.0, summary="eq. (14): the kNN ratio test d1/d2 < 0.8"),
    Exercise(id="vision.blue_mark_mask", function="blue_mark_mask", reference=blue_mark_mask,
             make_cases=_mask_cases, points=1.0, summary="§4.1–4.2: HSV range, 3 x 3 erosion and dilation"),
    Exercise(id="vision.centroid", function="centroid", reference=centroid, make_cases=_centroid_cases,
             points=1.0, summary="eqs. (20)–(21): a centroid from image moments"),
    Exercise(id="vision.deproject", function="deproject", reference=deproject, make_cases=_deproject_cases,
             points=1.0, summary="§4.4: pixel + depth → camera frame"),
    Exercise(id="vision.camera_pose", function="camera_pose", reference=camera_pose, make_cases=_pose_cases,
             points=2.0, summary="eq. (22), Table I: the camera pose from the DH chain"),
    Exercise(id="vision.dls_step", function="dls_step", reference=dls_step, make_cases=_dls_cases,
             points=1.0, summary="one damped-least-squares IK step"),
    Exercise(id="vision.reach_step", function="reach_step", reference=reach.reach_step, make_cases=reach.scenarios,
             points=3.0, summary="simulator: servo a DART arm onto the blue mark the camera found",
             simulation=Simulation(run=reach.run_reach, bounds=(
                 Bound("final_distance_m", "<=", reach.FINAL_DISTANCE_MAX_M, "m", "final distance to the mark"),
                 Bound("steps", "<=", reach.STEPS_MAX, "", "steps"),
                 Bound("max_joint_step_rad", "<=", reach.JOINT_STEP_MAX_RAD, "rad", "largest joint step")))),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"vision": [e.id for e in EXERCISES]}


# Grading (issue 12): the package functions behind each reference (calling them is
# ``used_reference``) and the key-idea cases.
from course_pkg.checker import with_grading  # noqa: E402
from course_pkg.vision import ik as _ik  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    "vision.ratio_test": dict(same_step=(matching.ratio_test,),
                              key_cases=("exactly", "another threshold", "random")),
    "vision.blue_mark_mask": dict(same_step=(marks.hsv_mask, marks.open_3x3),
                                  key_cases=("brighter", "opening", "swapped", "random")),
    "vision.centroid": dict(same_step=(marks.centroid,), key_cases=("column", "grey levels", "random")),
    "vision.deproject": dict(same_step=(camera.deproject,), key_cases=("principal point", "far corners", "random")),
    "vision.camera_pose": dict(same_step=(camera.camera_pose, camera.head_chain, camera.dh_transform),
                               key_cases=("θh = 0", "waist turned", "nearly straight down", "random")),
    "vision.dls_step": dict(same_step=(_ik.dls_step,), key_cases=("λ = 1", "singular", "6 x 7", "random")),
    "vision.reach_step": dict(same_step=(_ik.dls_step, _ik.dls_step_lstsq, _ik.solve, dls_step)),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "vision.ratio_test": (
        "Eq. (14) keeps a match when its nearest neighbour is clearly better than the second: the "
        "ratio d1/d2 must be strictly below the threshold (0.8 by default).",
        "A ratio exactly at the threshold is rejected; two identical neighbours (d1 = d2 = 0) are "
        "ambiguous, but d1 = 0 < d2 is a sure match. Rows not sorted (d1 > d2) are bad input.",
    ),
    "vision.blue_mark_mask": (
        "Convert RGB to HSV on OpenCV's scale (H in 0-179) and keep the pixels inside the paper's "
        "range for the blue marks: 255 inside, 0 outside.",
        "Then open the mask: a 3 x 3 erosion removes isolated pixels, the dilation after it grows "
        "the surviving marks back. Mind the channel order (RGB, not BGR).",
    ),
    "vision.centroid": (
        "The centroid is the first moments over the zeroth: x̄ = m10/m00 (columns), ȳ = m01/m00 "
        "(rows), each pixel weighted by its grey level (eqs. 20-21, corrected).",
        "x goes with the column index and y with the row (the reverse of numpy's [row, column] "
        "order); a uniform weight on a diagonal must give its middle.",
    ),
    "vision.deproject": (
        "The pinhole model backwards: a pixel (u, v) at depth Z sits at X = (u − c_x) Z / f_x, "
        "Y = (v − c_y) Z / f_y in the camera frame.",
        "A pixel at the principal point lies on the optical axis (X = Y = 0); work on all N pixels "
        "at once and return (N, 3).",
    ),
    "vision.camera_pose": (
        "Chain the homogeneous transforms of eq. (22) in order, base first: the waist rotation, "
        "the four DH links of Table I (the last one with the head angle θh), then the image frame.",
        "Each DH link is a rotation about z, a shift along z, a shift along x, then a rotation "
        "about x; Table I is printed with an erratum the chapter corrects.",
    ),
    "vision.dls_step": (
        "Damped least squares: Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, the step that trades a small error "
        "against a small joint motion.",
        "Near a singularity the damping keeps the step finite; the identity has the size of the "
        "task (rows of J), and e must have that size too.",
    ),
    "vision.reach_step": (
        "The error is the target minus the hand (m); move the joints along the damped-least-squares "
        "step of that error (your dls_step with λ = 0.05 m), and the loop repeats it until the hand arrives.",
        "Cap the error fed to one step at 5 cm (the Jacobian is a linearisation): near the stretched, "
        "singular arm an undamped or uncapped step turns a joint by radians in one servo period.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

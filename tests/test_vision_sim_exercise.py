"""The vision chapter's simulator exercise (``vision.reach_step``: the student's servo step drives a
DART arm onto the blue mark the head camera located), and independent checks of the vision
exercises' references where the other test files have none: OpenCV's kNN matcher and
undistortPoints, scipy.ndimage's morphology, colorsys' HSV."""

import colorsys
import time

import cv2
import numpy as np
import pytest
from scipy import ndimage

from course_pkg.checker import get_exercise, run_checks, simulate
from course_pkg.vision import exercises, ik, reach, robot

EX = get_exercise("vision.reach_step")
BOUNDS = {b.metric: b.limit for b in EX.simulation.bounds}


def _step(sign=1.0, damping=0.05, cap=0.05):
    """The servo step written out (no package function), with a slip."""
    def step(J, hand, target):
        e = sign * (np.asarray(target) - np.asarray(hand))
        n = np.linalg.norm(e)
        if n > cap:
            e = e * (cap / n)
        return J.T @ np.linalg.solve(J @ J.T + damping ** 2 * np.eye(3), e)
    return step


def _metrics(func, seed=20261213):
    return [reach.run_reach(func, *c.args) for c in EX.cases(seed)]


# --- the simulator exercise -----------------------------------------------------------------------

@pytest.mark.parametrize("seed", [20261213, 3])
def test_the_reference_meets_the_bounds_with_margin(seed):
    for m in _metrics(reach.reach_step, seed):
        assert m["final_distance_m"] <= 0.6 * BOUNDS["final_distance_m"], m
        assert m["steps"] <= 0.6 * BOUNDS["steps"], m
        assert m["max_joint_step_rad"] <= 0.7 * BOUNDS["max_joint_step_rad"], m
    assert run_checks(EX, reach.reach_step).status == "passed"


def test_a_written_out_solution_passes_and_the_check_is_quick():
    start = time.perf_counter()
    result = run_checks(EX, _step(), watch=True)
    assert result.status == "passed", result.message
    assert time.perf_counter() - start < 20.0              # aim 8 s (about 2 s here); the cap 20 s


def test_the_wrong_sign_walks_away_and_fails_every_scenario():
    result = run_checks(EX, _step(sign=-1.0))
    assert result.status == "failed" and result.points == 0.0, result.message
    assert all(m["final_distance_m"] > 0.5 for m in _metrics(_step(sign=-1.0)))


def test_without_damping_the_singular_start_turns_a_joint_by_radians():
    undamped = _metrics(_step(damping=0.0))
    assert undamped[2]["max_joint_step_rad"] > 3.0                      # next to the elbow singularity
    assert all(m["max_joint_step_rad"] < BOUNDS["max_joint_step_rad"] for m in undamped[:2])   # fine from home
    result = run_checks(EX, _step(damping=0.0))
    assert result.status == "failed" and result.points < EX.points
    pinv = run_checks(EX, lambda J, h, t: np.linalg.pinv(J) @ np.clip(np.asarray(t) - h, -0.05, 0.05))
    assert pinv.status == "failed"


def test_the_jacobian_transpose_is_too_slow_and_the_trivial_steps_fail():
    assert run_checks(EX, lambda J, h, t: J.T @ (np.asarray(t) - h)).status == "failed"
    for trivial in (lambda J, h, t: np.zeros(7), lambda J, h, t: np.ones(7), lambda J, h, t: J):
        result = run_checks(EX, trivial)
        assert result.points == 0.0, result.message


def test_the_loop_rejects_unusable_steps_and_is_deterministic():
    args = EX.cases(1)[0].args
    for bad, match in ((lambda J, h, t: np.zeros(6), "shape"), (lambda J, h, t: np.full(7, np.nan), "non-finite"),
                       (lambda J, h, t: "x", "expected")):
        with pytest.raises(ValueError, match=match):
            reach.run_reach(bad, *args)
    a, b = reach.run_reach(reach.reach_step, *args), reach.run_reach(reach.reach_step, *args)
    assert a["final_distance_m"] == b["final_distance_m"] and a["steps"] == b["steps"]


def test_the_target_is_the_located_mark_and_the_jacobian_is_dart_s():
    """The target comes from the pipeline within a few mm of the true mark; the Jacobian the loop
    hands over is the derivative of the TCP position (central differences over DART's kinematics)."""
    for seed, side in ((77, "left"), (78, "right")):
        located, truth, _ = reach.scenario(seed, side)
        assert np.linalg.norm(located - truth) < 3e-3
        assert (truth[1] > 0) == (side == "left")                  # the mark on the arm's side
    seen = []
    reach.run_reach(lambda J, h, t: seen.append((J, h)) or np.zeros(7), 77, "left", "home")
    J, hand = seen[0]
    skel = robot.load_robot()
    dofs = robot.arm_dofs(skel, "left")
    q = robot.home_positions(skel)
    np.testing.assert_allclose(robot.tcp_positions(skel, q)["left"], hand, atol=1e-12)
    fd = np.zeros((3, 7))
    for j, d in enumerate(dofs):
        for s in (1, -1):
            qq = q.copy()
            qq[d] += s * 1e-6
            fd[:, j] += s * robot.tcp_positions(skel, qq)["left"] / 2e-6
    np.testing.assert_allclose(J, fd, atol=1e-6)


def test_simulate_returns_the_trace():
    run = simulate("vision.reach_step", reach.reach_step, 3)
    tr = run["trace"]
    assert tr["hand"].shape == (run["steps"] + 1, 3) and tr["q"].shape == (run["steps"] + 1, 7)
    assert tr["distance"][-1] <= reach.ARRIVED_M < tr["distance"][0]


def test_the_exercise_table():
    ids = [e.id for e in exercises.EXERCISES]
    assert ids[-1] == "vision.reach_step" and exercises.NOTEBOOKS == {"vision": ids}
    labels = [c.label for c in EX.cases(7)]
    assert labels[0].startswith("edge") and labels[-1].startswith("random")
    assert repr([c.args for c in EX.cases(7)]) != repr([c.args for c in EX.cases(8)])
    assert len(EX.hints) == 2
    assert ik.dls_step in EX.same_step


# --- independent checks of the other exercises' references ------------------------------------

def test_ratio_test_is_lowes_test_on_opencvs_knn_matches():
    rng = np.random.default_rng(0)
    query = rng.integers(0, 256, (60, 32), dtype=np.uint8)
    train = np.vstack([query[:30] ^ (rng.random((30, 32)) < 0.05).astype(np.uint8),
                       rng.integers(0, 256, (80, 32), dtype=np.uint8)])
    knn = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(query, train, k=2)
    d = np.array([[m.distance, n.distance] for m, n in knn])
    expected = [m.distance < 0.8 * n.distance for m, n in knn]            # Lowe's test, one by one
    np.testing.assert_array_equal(exercises.ratio_test(d, 0.8), expected)
    assert 20 <= sum(expected) <= 40                                        # the near-copies, and few others


def test_blue_mark_mask_equals_colorsys_and_scipy_morphology():
    """The mask from colorsys' HSV (OpenCV's scales: H in degrees / 2, S and V x 255) and
    scipy.ndimage's 3 x 3 opening, on an image whose colours sit far from the range's edges."""
    rng = np.random.default_rng(1)
    palette = np.array([(25, 60, 160), (40, 80, 190), (200, 60, 40), (90, 160, 70), (128, 128, 128),
                        (10, 10, 12), (30, 40, 90)], dtype=np.uint8)
    img = palette[rng.integers(0, len(palette), (12, 16))].repeat(3, 0).repeat(3, 1)
    img[5, 5] = (25, 60, 160)                                                # a lone pixel: opened away
    lo, hi = (99, 52, 43), (122, 244, 208)

    def inside(rgb):
        h, s, v = colorsys.rgb_to_hsv(*(c / 255 for c in rgb))
        hsv = (h * 180, s * 255, v * 255)
        return all(a <= x <= b for a, x, b in zip(lo, hsv, hi))
    raw = np.array([[inside(p) for p in row] for row in img])
    opened = ndimage.binary_dilation(ndimage.binary_erosion(raw, np.ones((3, 3)), border_value=1), np.ones((3, 3)))
    np.testing.assert_array_equal(exercises.blue_mark_mask(img) > 0, opened)
    assert raw[5, 5] and opened.sum() > 0


def test_deproject_equals_opencv_undistort_points():
    rng = np.random.default_rng(2)
    K = np.array([[600.0, 0.0, 310.0], [0.0, 590.0, 250.0], [0.0, 0.0, 1.0]])   # OpenCV ignores a skew
    px = rng.uniform(0, 640, (20, 2))
    z = rng.uniform(0.3, 3.0, 20)
    norm = cv2.undistortPoints(px.reshape(-1, 1, 2), K, None).reshape(-1, 2)  # K^-1 [u v 1], by OpenCV
    expected = np.column_stack([norm * z[:, None], z])
    np.testing.assert_allclose(exercises.deproject(px, z, K), expected, rtol=1e-9, atol=1e-9)


def test_centroid_equals_opencv_moments():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (23, 37)).astype(float)
    m = cv2.moments(img.astype(np.float32))
    np.testing.assert_allclose(exercises.centroid(img), [m["m10"] / m["m00"], m["m01"] / m["m00"]], rtol=1e-6)

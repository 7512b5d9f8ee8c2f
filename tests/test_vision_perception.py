"""Perception of the vision chapter: ORB pieces against OpenCV, matching, marks, the errata,
generated scenes, detect_bracket's verdicts, depth reading, the sweep, the reproduce rows."""

import colorsys
import math

import cv2
import numpy as np
import pytest
from skimage import data

from course_pkg.vision import bracket as br
from course_pkg.vision import camera, detect, marks, matching, orb, reproduce, scenes, sweep


@pytest.fixture(scope="module")
def gray():
    return data.camera()


# --- ORB: eqs. (1)-(3), with the erratum of eq. (1), against OpenCV's keypoint angles ---------

def _level0_keypoints(gray):
    o = cv2.ORB_create(nfeatures=300, nlevels=1, edgeThreshold=31, patchSize=31)
    return [k for k in o.detect(gray) if k.octave == 0]


def test_orientation_matches_opencv_orb_angle(gray):
    kps = _level0_keypoints(gray)[:60]
    diffs = []
    for k in kps:
        ours = math.degrees(orb.orientation(orb.patch_at(gray, *k.pt))) % 360
        diffs.append(abs((ours - k.angle + 180) % 360 - 180))
    assert np.max(diffs) < 0.05  # OpenCV's fastAtan2 is good to ~0.01°


def test_eq1_as_printed_fails_against_opencv(gray):
    """Eq. (1) printed as x^p y^p: m10 = m01, so θ is always 45° or 225° — not OpenCV's angle."""
    kps = _level0_keypoints(gray)[:60]
    wrong = 0
    for k in kps:
        P = orb.patch_at(gray, *k.pt).astype(float)
        dx, dy, inside = orb._disc_offsets()
        m_printed = float(np.sum(dx * dy * P * inside))  # x^1 y^1 for both m10 and m01
        theta = math.degrees(math.atan2(m_printed, m_printed)) % 360
        wrong += abs((theta - k.angle + 180) % 360 - 180) > 10
    assert wrong > 0.8 * len(kps)


def test_intensity_centroid_of_a_ramp_points_up_the_ramp():
    x = np.arange(31) - 15.0
    patch = np.tile(100 + 2 * x, (31, 1))  # brighter to the right
    c = orb.intensity_centroid(patch)
    assert c[0] > 0.5 and abs(c[1]) < 1e-9
    assert abs(orb.orientation(patch)) < 1e-9


def test_fast_segment_test_agrees_with_opencv(gray):
    sub = np.ascontiguousarray(gray[200:280, 200:300])
    fast = cv2.FastFeatureDetector_create(threshold=20, nonmaxSuppression=False,
                                          type=cv2.FAST_FEATURE_DETECTOR_TYPE_9_16)
    theirs = {(int(k.pt[0]), int(k.pt[1])) for k in fast.detect(sub)}
    ours = {(x, y) for y in range(3, sub.shape[0] - 3) for x in range(3, sub.shape[1] - 3)
            if orb.fast_segment_test(sub, x, y, 20)}
    assert len(theirs) > 20
    assert ours == theirs


def test_steered_brief_is_rotation_invariant(gray):
    """Eq. (7): rotating the patch by 90° and steering the pairs by 90° gives the same bits
    (an independent rotation: numpy's rot90)."""
    pairs = orb.random_test_pairs(np.random.default_rng(0))
    patch = gray[100:131, 300:331].astype(float)
    bits = orb.brief_descriptor(patch, pairs, 0.0)
    rotated = np.rot90(patch, k=-1)  # 90° clockwise on screen = +90° with y down
    assert np.array_equal(orb.brief_descriptor(rotated, pairs, math.pi / 2), bits)
    assert not np.array_equal(orb.brief_descriptor(rotated, pairs, 0.0), bits)


def test_greedy_selection_prefers_balanced_uncorrelated_tests():
    rng = np.random.default_rng(0)
    base = rng.random((500, 1)) < 0.5
    bits = np.hstack([np.ones((500, 1)), base, base, rng.random((500, 3)) < 0.5, rng.random((500, 1)) < 0.05])
    chosen = orb.greedy_select_tests(bits.astype(float), n_select=10, threshold=0.2)
    assert 0 not in chosen                      # constant test: no information
    assert not (1 in chosen and 2 in chosen)    # duplicates: one of them only
    assert chosen[-1] == 6                      # the unbalanced test comes last


# --- matching --------------------------------------------------------------------------------

def test_hamming_matrix_equals_opencv_knn_distances():
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (40, 32), dtype=np.uint8)
    b = rng.integers(0, 256, (60, 32), dtype=np.uint8)
    D = matching.hamming_matrix(a, b)
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(a, b, k=2)
    for i, (m, n) in enumerate(pairs):
        row = np.sort(D[i])
        assert (m.distance, n.distance) == (row[0], row[1])


def test_ratio_test_strict_and_bad_input():
    keep = matching.ratio_test([[10, 20], [16, 20], [0, 0], [0, 3]])
    assert keep.tolist() == [True, False, False, True]
    for bad in ([[3, 2]], [[1, 2, 3]], [[np.nan, 1]]):
        with pytest.raises(ValueError, match="distances"):
            matching.ratio_test(bad)
    with pytest.raises(ValueError, match="ratio"):
        matching.ratio_test([[1, 2]], 0)


def test_dlt_homography_equals_opencv_four_points():
    rng = np.random.default_rng(2)
    src = rng.uniform(0, 400, (4, 2))
    dst = src + rng.uniform(-40, 40, (4, 2))
    H_cv = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))
    np.testing.assert_allclose(matching.dlt_homography(src, dst), H_cv / H_cv[2, 2], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(matching.apply_homography(H_cv, src), dst, atol=1e-3)


# --- marks: HSV scale, morphology, Canny pieces, centroid erratum ------------------------------

def test_hsv_range_is_blue_only_on_opencvs_halved_hue_scale():
    """colorsys (independent of OpenCV): the marks' hue is 224°; OpenCV stores 224/2 = 112, inside
    99-122. Read as degrees, 99-122° is yellow-green: it would not select the marks."""
    h, s, v = colorsys.rgb_to_hsv(*(c / 255 for c in br.MARK_RGB))
    hue_deg = 360 * h
    assert 198 <= hue_deg <= 244
    assert not (99 <= hue_deg <= 122)
    assert marks.HSV_LOWER[0] <= round(hue_deg / 2) <= marks.HSV_UPPER[0]
    r, g, b = colorsys.hsv_to_rgb(110 / 360, 1, 1)  # 110° on the degree scale
    assert g > r > b  # green-yellow, not blue


def test_brighter_light_pushes_the_marks_past_the_v_cap():
    ref = br.reference_image()
    n_marks = lambda img: int((marks.open_3x3(marks.hsv_mask(img)) > 0).sum())
    assert n_marks(ref) > 3000
    brighter = np.clip(ref.astype(float) * 1.4, 0, 255).astype(np.uint8)
    assert n_marks(brighter) == 0  # V 160 -> 224 > 208


def test_numpy_erosion_dilation_equal_opencv():
    rng = np.random.default_rng(3)
    m = ((rng.random((40, 50)) < 0.3) * 255).astype(np.uint8)
    np.testing.assert_array_equal(marks.erode_numpy(m), cv2.erode(m, marks.KERNEL_3x3))
    np.testing.assert_array_equal(marks.dilate_numpy(m), cv2.dilate(m, marks.KERNEL_3x3))


def test_eq16_kernel_is_a_normalised_gaussian():
    assert abs(marks.GAUSS_159.sum() - 1) < 1e-12
    g = cv2.getGaussianKernel(5, 1.4)
    np.testing.assert_allclose(marks.GAUSS_159, g @ g.T, atol=0.004)


def test_gradient_magnitude_equals_opencv_sobel(gray):
    g, _ = marks.gradient(gray)
    gx = cv2.Sobel(gray.astype(float), cv2.CV_64F, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(gray.astype(float), cv2.CV_64F, 0, 1, ksize=3, borderType=cv2.BORDER_REPLICATE)
    np.testing.assert_allclose(g, np.hypot(gx, gy), atol=1e-9)


def test_centroid_of_a_drawn_disc_and_eq21_as_printed():
    img = np.zeros((60, 80), np.uint8)
    cv2.circle(img, (52, 21), 9, 255, -1)  # a disc drawn at (x, y) = (52, 21): the independent truth
    c = marks.centroid(img)
    np.testing.assert_allclose(c, [52, 21], atol=1e-9)
    m10, m00 = marks.image_moment(img, 1, 0), marks.image_moment(img, 0, 0)
    assert abs(m10 / m10 - 52) > 50  # eq. (21) as printed, m10/m10 = 1
    cents, _ = marks.blob_centroids(img)
    np.testing.assert_allclose(cents, [[52, 21]], atol=0.05)


# --- scenes -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def clean_scene():
    rng = np.random.default_rng(0)
    T = br.bracket_pose(0.5, 0.02, br.NOMINAL_YAW + 0.2)
    return scenes.render(T, 0.0, rng, depth_noise=0.0, depth_dropout=0.0)


def test_scene_depth_is_the_geometry(clean_scene):
    s = clean_scene
    z_true = camera.robot_to_camera(s.marks_robot, 0.0)[:, 2]
    for (u, v), z in zip(s.marks_px, z_true):
        # the mark centres lie on the top plane: a noise-free depth frame holds their z (to 1 mm)
        assert abs(s.depth[int(round(v)), int(round(u))] - z) < 0.0015
    # a table pixel far from the bracket: the ray meets the table plane
    T = camera.camera_pose(0.0)
    ray = T[:3, :3] @ np.linalg.solve(camera.K, [320, 20, 1])
    z = (br.TABLE_TOP_Z - T[2, 3]) / ray[2]
    assert abs(s.depth[20, 320] - z) < 0.0015


def test_scene_marks_px_follow_the_exact_homography(clean_scene):
    T_cb = np.linalg.inv(camera.camera_pose(0.0)) @ clean_scene.T_robot_bracket
    H = scenes.reference_homography(T_cb)
    np.testing.assert_allclose(matching.apply_homography(H, br.REFERENCE_MARKS_PX), clean_scene.marks_px, atol=1e-6)


def test_depth_frame_noise_and_missing_pixels():
    rng = np.random.default_rng(4)
    z = np.full((200, 300), 0.8)
    d = scenes.depth_frame(z, rng, 0.01, 0.02)
    valid = d > 0
    assert 0.015 < 1 - valid.mean() < 0.025
    assert abs(np.std(d[valid] / 0.8 - 1) - 0.01) < 0.001
    assert np.all(scenes.depth_frame(np.full((10, 10), 0.1), rng) == 0)  # nearer than the D435's minimum


# --- detect_bracket's verdicts ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def scene():
    return scenes.make_scene(np.random.default_rng([10, 0]))


def test_detect_finds_the_marks(scene):
    det = detect.detect_bracket(scene.image)
    assert det.found and det.reason == ""
    assert np.max(np.linalg.norm(det.corners_px - scene.marks_px, axis=1)) < 1.0
    assert det.homography.shape == (3, 3)


@pytest.mark.parametrize("bad", [np.zeros((48, 64, 3)), np.zeros((48, 64), np.uint8), np.zeros((48, 64, 4), np.uint8),
                                 [[0, 0, 0]], np.zeros((8, 8, 3), np.uint8)])
def test_detect_bad_input_names_image(bad):
    with pytest.raises(ValueError, match="image"):
        detect.detect_bracket(bad)


def test_detect_no_features():
    det = detect.detect_bracket(np.full((480, 640, 3), 128, np.uint8))
    assert not det.found and det.reason.startswith("no features") and det.homography is None


def test_detect_fewer_than_four_matches():
    img = np.full((480, 640, 3), 255, np.uint8)
    cv2.rectangle(img, (300, 200), (340, 240), (0, 0, 0), -1)  # four corners, nothing like the print
    det = detect.detect_bracket(img)
    assert not det.found and "fewer than 4 good matches" in det.reason


def test_detect_scenes_without_the_bracket():
    for i in range(4):
        s = scenes.make_scene(np.random.default_rng([11, i]), with_bracket=False)
        det = detect.detect_bracket(s.image)
        assert not det.found and det.reason


def test_detect_hidden_mark():
    s = scenes.render(br.bracket_pose(0.5, 0.0, br.NOMINAL_YAW), 0.0, np.random.default_rng(5),
                      hidden_mark=2, background_name="brick")
    det = detect.detect_bracket(s.image)
    assert not det.found and det.reason == "mark hidden: bottom_right"


def test_degenerate_homographies_are_refused():
    assert detect._homography_problem(np.eye(3), (480, 640)) == ""
    mirrored = np.diag([-1.0, 1.0, 1.0]); mirrored[0, 2] = 500
    assert "mirrored" in detect._homography_problem(mirrored, (480, 640))
    squashed = np.diag([1.0, 0.01, 1.0])
    assert "degenerate" in detect._homography_problem(squashed, (480, 640))
    bowtie = cv2.getPerspectiveTransform(detect.reference_outline().astype(np.float32),
                                         np.float32([[0, 0], [400, 300], [400, 0], [0, 300]]))
    assert "not convex" in detect._homography_problem(bowtie, (480, 640))


# --- depth at a mark, locate -----------------------------------------------------------------------

def test_depth_methods_and_missing_depth(scene):
    det = detect.detect_bracket(scene.image)
    z_true = camera.robot_to_camera(scene.marks_robot, 0.0)[:, 2]
    for method in camera.DEPTH_METHODS:
        z = np.array([camera.depth_at(scene.depth, c, method) for c in det.corners_px])
        assert np.all(np.abs(z - z_true) < 0.03)
    plane = np.array([camera.depth_at(scene.depth, c, "plane") for c in det.corners_px])
    assert np.max(np.abs(plane - z_true)) < 0.003
    holed = scene.depth.copy()
    u, v = np.round(det.corners_px[0]).astype(int)
    holed[v - 10:v + 11, u - 10:u + 11] = 0
    loc = detect.locate_bracket(det, holed, 0.0)
    assert not loc.found and loc.reason == "missing depth at mark: top_left"
    with pytest.raises(ValueError, match="method"):
        camera.depth_at(scene.depth, (1, 1), "mean")


def test_locate_holding_points(scene):  # the default: the face plane
    loc = detect.locate_bracket(detect.detect_bracket(scene.image), scene.depth, 0.0)
    assert loc.found
    assert np.max(np.linalg.norm(loc.holding_robot - scene.holding_robot, axis=1)) < 0.003


def test_plane_fit_beats_the_single_pixel_over_scenes():
    errs = {m: [] for m in camera.DEPTH_METHODS}
    for i in range(4):
        s = scenes.make_scene(np.random.default_rng([10, i]))
        det = detect.detect_bracket(s.image)
        if not det.found:
            continue
        z_true = camera.robot_to_camera(s.marks_robot, 0.0)[:, 2]
        for m in errs:
            errs[m] += list(np.abs([camera.depth_at(s.depth, c, m) for c in det.corners_px] - z_true))
    assert np.nanmean(errs["plane"]) < 0.5 * np.nanmean(errs["pixel"])


# --- sweep, reproduce rows ------------------------------------------------------------------------

def test_sweep_stops_square_to_the_bracket():
    rng = np.random.default_rng([12, 0])
    T = sweep.sweep_pose(rng, math.radians(35))
    res = sweep.run_sweep(T, rng, conditions=dict(background_name="grass"))
    assert res.stopped and res.error_deg < 0.5
    assert not res.frames[0].found  # the bracket was out of view at the start


def test_criteria_reject_the_wrong_values():
    for key, (value, why) in reproduce.WRONG.items():
        assert not reproduce.CRITERIA[key](value), (key, why)
    assert set(reproduce.WRONG) == set(reproduce.CRITERIA)


def test_perception_rows_have_the_fixed_ids():
    ev = reproduce.evaluate(scenes.make_scenes(2, reproduce.SEED_SCENES))
    empty = reproduce.evaluate(scenes.make_scenes(1, reproduce.SEED_EMPTY, with_bracket=False))
    rows = reproduce.perception_rows(ev, empty, reproduce.run_sweeps(1))
    assert [r.id for r in rows] == ["detect.success_rate", "detect.false_positive_rate",
                                    "detect.corner_error_px_p95", "pose.holding_point_error_mm_p95",
                                    "sweep.stop_angle_error_deg_max"]
    assert all(r.kind == "check" and r.id in reproduce.CRITERIA for r in rows)


def test_inverse_depth_plane_fit_is_unbiased():
    """A tilted plane seen at 0.7 m with 1 % depth noise along the rays: the 1/z fit recovers
    the depth at the patch's corners to a fraction of a mm on average over seeds; the orthogonal
    (SVD) fit of the deprojected points is tilted by the ray-direction noise (the independent
    truth: the plane itself)."""
    n = np.array([0.0, -0.766, -0.643])  # the table's normal seen from the head camera
    d = -0.7 * 0.643
    u, v = np.meshgrid(np.arange(200, 440, 2.0), np.arange(180, 300, 2.0))
    uv = np.column_stack([u.ravel(), v.ravel()])
    rays = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(camera.K).T
    z = d / (rays @ n)
    corners = np.array([[200.0, 180.0], [440.0, 300.0]])
    cr = np.column_stack([corners, np.ones(2)]) @ np.linalg.inv(camera.K).T
    z_c = d / (cr @ n)
    ours, svd = [], []
    for seed in range(5):
        zn = z * (1 + 0.01 * np.random.default_rng(seed).standard_normal(len(z)))
        coef = camera.fit_inverse_depth_plane(uv, zn)
        ours.append(1 / (np.column_stack([corners, np.ones(2)]) @ coef) - z_c)
        P = camera.deproject(uv, zn)
        c = P.mean(axis=0)
        nn = np.linalg.svd(P - c)[2][-1]
        svd.append((c @ nn) / (cr @ nn) - z_c)
    assert np.max(np.abs(np.mean(ours, axis=0))) < 0.0003
    assert np.max(np.abs(np.mean(svd, axis=0))) > 3 * np.max(np.abs(np.mean(ours, axis=0)))


def test_face_plane_locates_best():
    errs = {m: [] for m in detect.LOCATE_METHODS}
    for i in range(3):
        s = scenes.make_scene(np.random.default_rng([10, i]))
        det = detect.detect_bracket(s.image)
        for m in errs:
            loc = detect.locate_bracket(det, s.depth, 0.0, m)
            errs[m].append(np.linalg.norm(loc.holding_robot - s.holding_robot, axis=1).max())
    assert np.mean(errs["face"]) < np.mean(errs["pixel"]) / 3
    with pytest.raises(ValueError, match="method"):
        detect.locate_bracket(det, s.depth, 0.0, "mean")


def test_a_blue_disc_beside_a_hidden_mark_is_not_taken_for_it():
    """A mark covered and a blue disc of the same size 30 px from it: the disc is the nearest
    blob, but the homography of the four 'marks' disagrees with the ORB matches."""
    s = scenes.render(br.bracket_pose(0.5, 0.0, br.NOMINAL_YAW), 0.0, np.random.default_rng(5),
                      hidden_mark=2, background_name="brick")
    img = s.image.copy()
    u, v = s.marks_px[2]
    cv2.circle(img, (int(u - 30), int(v - 12)), 7, br.MARK_RGB, -1, cv2.LINE_AA)
    det = detect.detect_bracket(img)
    assert not det.found and det.reason.startswith("marks out of place"), det.reason


@pytest.mark.parametrize("photo", ["immunohistochemistry", "coins", "hubble_deep_field"])
def test_detect_on_a_background_the_scenes_never_use(photo):
    """The reference pasted by a known homography onto other scikit-image photographs (never
    used by the scenes): found, marks within 1 px of where the homography sends them."""
    bg = getattr(data, photo)()
    bg = np.stack([bg] * 3, -1) if bg.ndim == 2 else bg[..., :3]
    bg = cv2.resize(bg, (640, 480), interpolation=cv2.INTER_AREA)
    ref = br.reference_image()
    H = cv2.getPerspectiveTransform(detect.reference_outline().astype(np.float32),
                                    np.float32([[180, 150], [450, 170], [470, 330], [160, 310]]))
    warped = cv2.warpPerspective(ref, H, (640, 480))
    cover = cv2.warpPerspective(np.ones(ref.shape[:2], np.float32), H, (640, 480))[..., None]
    img = np.clip(bg * (1 - cover) + warped * cover, 0, 255).astype(np.uint8)
    det = detect.detect_bracket(img)
    assert det.found, det.reason
    truth = matching.apply_homography(H, br.REFERENCE_MARKS_PX)
    assert np.max(np.linalg.norm(det.corners_px - truth, axis=1)) < 1.0

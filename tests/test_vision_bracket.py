"""The bracket: reference image, its marks, holding points from the marks."""

import cv2
import numpy as np
import pytest

from course_pkg.vision import bracket


def test_reference_image_is_rgb_uint8_and_fresh():
    img = bracket.reference_image()
    assert img.dtype == np.uint8 and img.shape == (320, 480, 3)
    img[:] = 0
    assert bracket.reference_image().any()


def test_shipped_reference_is_the_generator_output():
    """OpenCV's resampling takes other SIMD paths on other CPUs (AVX-512 or not): the regenerated
    image may differ from the shipped one by a level or two on anti-aliased edges, never more."""
    shipped, made = bracket.reference_image().astype(int), bracket.make_reference_image().astype(int)
    diff = np.abs(shipped - made)
    assert diff.max() <= 2 and (diff > 0).mean() < 0.05, (diff.max(), (diff > 0).mean())


def test_mark_centroids_are_reference_marks_px():
    """Independent of the drawing code: the blue blobs' centroids (OpenCV moments)."""
    hsv = cv2.cvtColor(bracket.reference_image(), cv2.COLOR_RGB2HSV)
    mask = cv2.inRange(hsv, (99, 52, 43), (122, 244, 208))
    n, _, stats, cents = cv2.connectedComponentsWithStats(mask)
    assert n == 5  # background + four marks: no blue in the texture
    cents = cents[1:]
    for ref in bracket.REFERENCE_MARKS_PX:
        assert np.min(np.linalg.norm(cents - ref, axis=1)) < 0.05
    tl, tr, br, bl = bracket.REFERENCE_MARKS_PX
    assert tl[0] < tr[0] and bl[0] < br[0] and tl[1] < bl[1] and tr[1] < br[1]


def test_holding_points_follow_a_moved_bracket():
    rng = np.random.default_rng(2)
    for _ in range(10):
        T = bracket.bracket_pose(rng.uniform(0.4, 0.6), rng.uniform(-0.1, 0.1), rng.uniform(-2, -1))
        marks = bracket.transform_points(T, bracket.MARKS_BRACKET)
        hp = bracket.holding_points_from_marks(marks + rng.normal(0, 0.0005, marks.shape))
        np.testing.assert_allclose(hp, bracket.transform_points(T, bracket.HOLDING_POINTS_BRACKET), atol=0.003)
    # nominal pose: tab 0 (beside bottom-left) is on the robot's left (+y), both above the table
    T = bracket.bracket_pose(*bracket.NOMINAL_POSITION, bracket.NOMINAL_YAW)
    hp = bracket.holding_points_from_marks(bracket.transform_points(T, bracket.MARKS_BRACKET))
    assert hp[0, 1] > 0 > hp[1, 1]
    assert np.all(hp[:, 2] > bracket.TABLE_TOP_Z + bracket.TOP_Z)


def test_holding_points_bad_marks():
    with pytest.raises(ValueError, match="marks_robot"):
        bracket.holding_points_from_marks(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="marks_robot"):
        bracket.holding_points_from_marks(np.random.default_rng(0).uniform(0, 1, (4, 3)))
    marks = bracket.MARKS_BRACKET.copy()
    marks[0, 0] = np.nan
    with pytest.raises(ValueError, match="marks_robot"):
        bracket.holding_points_from_marks(marks)

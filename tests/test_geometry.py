"""course_pkg.geometry: the helpers every planar chapter shares."""

import numpy as np
import pytest

from course_pkg.geometry import (circular_mean_pose, distance_to_segments, normalise_log_weights,
                                 point_segment_distance, squared_distance_to_segments)


def _brute(points, segments, n=20001):
    """Distance to the segments by sampling every segment densely (independent of the formula)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    dense = np.concatenate([a + t * (b - a) for a, b in segments])
    return np.array([np.min(np.linalg.norm(dense - p, axis=1)) for p in points])


def test_segment_distances_agree_with_dense_sampling():
    rng = np.random.default_rng(1)
    segs = rng.uniform(-2, 2, (7, 2, 2))
    segs[3, 1] = segs[3, 0]                                        # a zero-length segment
    pts = rng.uniform(-3, 3, (40, 2))
    ref = _brute(pts, segs)
    assert np.allclose(distance_to_segments(pts, segs), ref, atol=5e-4)
    assert np.allclose(np.sqrt(squared_distance_to_segments(pts, segs)), ref, atol=5e-4)
    pair = point_segment_distance(pts[:, None], segs[None, :, 0], segs[None, :, 1]).min(axis=1)
    assert np.allclose(pair, ref, atol=5e-4)
    assert distance_to_segments(pts.reshape(8, 5, 2), segs).shape == (8, 5)


def test_segment_distance_bad_input():
    with pytest.raises(ValueError, match="points"):
        distance_to_segments(np.zeros(3), np.zeros((1, 2, 2)))
    with pytest.raises(ValueError, match="segments"):
        distance_to_segments(np.zeros((2, 2)), np.zeros((0, 2, 2)))
    with pytest.raises(ValueError, match="segments"):
        distance_to_segments(np.zeros((2, 2)), np.zeros((2, 3)))


def test_circular_mean_pose_across_pi():
    poses = np.array([[0.0, 0.0, np.pi - 0.1], [2.0, 4.0, -np.pi + 0.1]])
    m = circular_mean_pose(poses)
    assert np.allclose(m[:2], [1.0, 2.0]) and abs(abs(m[2]) - np.pi) < 1e-12   # not 0, the naive mean
    w = circular_mean_pose(poses, np.array([0.75, 0.25]))
    assert np.allclose(w[:2], [0.5, 1.0])
    # Σ w sin θ = 0.5 sin 0.1, Σ w cos θ = −cos 0.1: the mean is π − atan(0.5 tan 0.1), near the heavier
    assert np.isclose(w[2], np.pi - np.arctan(0.5 * np.tan(0.1)), atol=1e-12)
    with pytest.raises(ValueError, match="poses"):
        circular_mean_pose(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="weights"):
        circular_mean_pose(poses, [1.0])


def test_normalise_log_weights():
    lw = np.array([-1000.0, -1001.0, -np.inf, -1000.0 + np.log(2.0)])
    w = normalise_log_weights(lw)
    e = np.array([1.0, np.exp(-1.0), 0.0, 2.0])
    assert np.allclose(w, e / e.sum()) and w.sum() == pytest.approx(1.0)      # no underflow to 0/0
    for bad in ([], [np.nan, 0.0], [-np.inf, -np.inf], [np.inf, 0.0]):
        with pytest.raises(ValueError, match="logw"):
            normalise_log_weights(bad)


def test_compose_and_invert_pose():
    from course_pkg.geometry import compose_pose, invert_pose

    a = np.array([1.0, 2.0, np.pi / 2])
    b = np.array([1.0, 0.0, np.pi])
    # one metre ahead of a robot at (1, 2) facing +y is (1, 3); turning π more faces −y
    assert np.allclose(compose_pose(a, b), [1.0, 3.0, -np.pi / 2])
    rng = np.random.default_rng(0)
    p = rng.uniform(-3, 3, (50, 3))
    q = rng.uniform(-3, 3, (50, 3))
    assert np.allclose(compose_pose(p, invert_pose(p)), 0.0, atol=1e-12)
    # against homogeneous 3x3 matrices
    def mat(x):
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[c, -s, x[0]], [s, c, x[1]], [0, 0, 1]])
    for x, y, z in zip(p[:5], q[:5], compose_pose(p[:5], q[:5])):
        assert np.allclose(mat(x) @ mat(y), mat(z))

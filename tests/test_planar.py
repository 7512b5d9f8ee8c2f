"""The shared planar pieces: static floor, ray casts, angle wrapping."""

import numpy as np
import pytest

from course_pkg.planar import cast_rays, static_space, wrap_angle


def test_rays_hit_thick_and_thin_walls():
    thin = static_space(np.array([[[1.0, -1.0], [1.0, 1.0]]]))
    thick = static_space(np.array([[[1.0, -1.0], [1.0, 1.0]]]), radius=0.1)
    assert np.allclose(cast_rays(thin, (0.0, 0.0), [0.0, np.pi / 4, np.pi], 3.0), [1.0, np.sqrt(2), 3.0])
    assert np.isclose(cast_rays(thick, (0.0, 0.0), [0.0], 3.0)[0], 0.9)


def test_bad_arguments():
    with pytest.raises(ValueError, match="radius"):
        static_space(np.zeros((1, 2, 2)) + [[0, 0], [1, 0]], radius=-0.1)
    with pytest.raises(ValueError, match="segments"):
        static_space(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="max_range"):
        cast_rays(static_space(np.zeros((0, 2, 2))), (0.0, 0.0), [0.0], 0.0)


def test_wrap_angle():
    assert np.allclose(wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.5, -7.0]), [np.pi, np.pi, np.pi, 0.5, -7.0 + 2 * np.pi])

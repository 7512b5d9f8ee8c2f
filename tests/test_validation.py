import numpy as np
import pytest

from course_pkg import validation as v


def test_as_float_array_accepts_and_converts():
    out = v.as_float_array("theta", [1, 2], (2,))
    assert out.dtype == float and out.tolist() == [1.0, 2.0]
    assert v.as_float_array("pts", np.zeros((5, 2)), (None, 2)).shape == (5, 2)


@pytest.mark.parametrize("value, shape, words", [
    ([1.0, 2.0, 3.0], (2,), "theta must have shape (2,), got shape (3,)"),
    ([1.0, np.nan], (2,), "theta must be finite"),
    ("ab", (2,), "theta must be numeric"),
    (np.zeros((3, 3)), (None, 2), "theta must have shape (N, 2)"),
])
def test_as_float_array_names_the_argument(value, shape, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        v.as_float_array("theta", value, shape)


def test_scalar_checks():
    assert v.positive("mass", 2) == 2.0
    with pytest.raises(ValueError, match="mass must be positive, got -1.0"):
        v.positive("mass", -1)
    with pytest.raises(ValueError, match="mass must be a real number"):
        v.positive("mass", "3")
    with pytest.raises(ValueError, match="mass must be a real number"):
        v.positive("mass", True)
    with pytest.raises(ValueError, match="mass must be finite"):
        v.positive("mass", float("inf"))
    with pytest.raises(ValueError, match="damping must be non-negative"):
        v.non_negative("damping", -0.1)
    assert v.non_negative("damping", 0) == 0.0
    with pytest.raises(ValueError, match=r"zeta must be in \(0, 1\), got 1.0"):
        v.in_open_interval("zeta", 1.0, 0, 1)
    assert v.positive_int("n", np.int64(3)) == 3
    with pytest.raises(ValueError, match="n must be at least 1"):
        v.positive_int("n", 0)
    with pytest.raises(ValueError, match="n must be an integer"):
        v.positive_int("n", 2.0)

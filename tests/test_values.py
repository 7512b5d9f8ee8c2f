import numpy as np
import pytest

from course_pkg.checker.values import compare, describe
from course_pkg.checker.wire import Unsupported


def test_matching_values():
    assert compare(np.array([1.0, 2.0]), np.array([1.0, 2.0 + 1e-12])) is None
    assert compare(np.array([1.0, 2.0]), [1.0, 2.0], lists_for_arrays=True) is None  # when allowed
    assert compare(1.5, np.float64(1.5)) is None
    assert compare(np.array([np.nan]), np.array([np.nan])) is None
    assert compare((1, np.array([2.0])), (1, np.array([2.0]))) is None
    assert compare({"a": 1.0}, {"a": 1.0, "extra": 2}) is None
    assert compare(3, 3.0) is None


@pytest.mark.parametrize("expected, got, words", [
    (np.array([1.0, 2.0]), np.array([1.0, 2.1]), "element [1] is 2.1 instead of 2"),
    (np.array([1.0, 2.0]), np.array([1.0, 2.0, 3.0]), "wrong shape"),
    (np.array([1.0, 2.0]), "oops", "expected array of shape (2,), got str"),
    (np.array([1.0, 2.0]), np.array([1.0, np.nan]), "element [1] is nan where the answer is finite"),
    (2.0, None, "expected a number, got NoneType"),
    (2.0, 2.5, "expected 2, got 2.5"),
    (2.0, float("nan"), "got nan where the answer is finite"),
    (3, 3.5, "expected the integer 3"),
    ((1.0, 2.0), (1.0,), "expected 2 items, got 1"),
    ({"a": 1.0}, {"b": 1.0}, "missing key 'a'"),
    (True, 1, "expected a bool"),
    (np.array([1, 2]), np.array([1.0, 2.5]), "expected integers"),
    (np.array([1.0]), Unsupported("generator", "<generator>"), "returned a generator"),
    (np.array([1.0, 2.0]), [1.0, 2.0], "returned a list where the exercise asks for a numpy array"),
    ((np.array([1.0]),), ([1.0],), "returned a list at item 0 where the exercise asks for a numpy array"),
    (np.array([1.0, 2.0]), np.array([1.0, np.inf]), "element [1] is inf where the answer is finite"),
    (2.0, float("inf"), "got inf where the answer is finite"),
])
def test_mismatches_are_explained(expected, got, words):
    reason = compare(expected, got)
    assert reason is not None and words in reason, reason


def test_tolerance_is_relative_and_absolute():
    assert compare(1000.0, 1000.0005, rtol=1e-6) is None
    assert compare(1000.0, 1000.01, rtol=1e-6) is not None
    assert compare(0.0, 1e-10, atol=1e-9) is None
    assert compare(0.0, 1e-8, atol=1e-9) is not None


def test_describe_is_short():
    assert describe(np.arange(1000.0)).endswith("shape (1000,)")
    assert len(describe(np.arange(1000.0))) <= 160
    assert describe(0.1 + 0.2) == "0.3"
    assert describe((1, 2)) == "(1, 2)"

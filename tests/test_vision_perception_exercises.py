"""The vision exercises: each reference passes its own check, edges come first, exactly the bad
inputs raise ValueError, random cases follow the seed (the label convention of the other chapters)."""

import pytest

from course_pkg.checker import run_checks
from course_pkg.vision import exercises

pytest.importorskip("course_pkg.vision.ik")  # the DLS reference lives in the arms' module

EXERCISES = exercises.EXERCISES


def test_ids_are_the_function_names():
    assert [e.id for e in EXERCISES] == [f"vision.{e.function}" for e in EXERCISES]
    assert exercises.NOTEBOOKS == {"vision": [e.id for e in EXERCISES]}


# The shared promises (the reference passes its own check, labels, bad inputs raise, the seed)
# are in tests/test_exercise_definitions.py; vision's cases also start with an edge case.
@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.id)
def test_cases_start_with_an_edge_case(ex):
    assert ex.cases(7)[0].label.startswith("edge")


def test_a_wrong_ratio_test_fails():
    """d1/d2 <= ratio (not strict) must fail the check (the edge case at exactly 0.8)."""
    import numpy as np

    ex = EXERCISES[0]
    res = run_checks(ex, lambda d, r=0.8: exercises.ratio_test(d, r) | np.isclose(np.asarray(d)[:, 0], r * np.asarray(d)[:, 1]), seed=1)
    assert res.status == "failed"


def test_the_printed_centroid_fails():
    """Eq. (21) as printed, cen_x = m10/m10 = 1, fails the check."""
    import numpy as np

    ex = next(e for e in EXERCISES if e.function == "centroid")

    def printed(image):
        c = exercises.centroid(image)
        return np.array([1.0, c[1]])

    assert run_checks(ex, printed, seed=1).status == "failed"

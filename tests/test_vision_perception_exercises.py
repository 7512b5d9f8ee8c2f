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


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.id)
@pytest.mark.parametrize("seed", [123, 20261213])
def test_reference_passes_its_own_check(ex, seed):
    result = run_checks(ex, ex.reference, seed=seed)
    assert result.status == "passed", result.message


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.id)
def test_cases_edges_first_then_random_and_bad_inputs_raise(ex):
    cases = ex.cases(7)
    labels = [c.label for c in cases]
    assert labels[0].startswith("edge") and labels[-1].startswith("random")
    first_random = next(i for i, lbl in enumerate(labels) if lbl.startswith("random"))
    assert all(lbl.startswith("random") for lbl in labels[first_random:])
    for case in cases:
        raised = ex.expected(case).error == "ValueError"
        assert raised == case.label.startswith("bad input"), case.label
    assert repr([c.args for c in cases]) != repr([c.args for c in ex.cases(8)])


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

"""What every chapter's exercise definitions promise, checked for the chapters written to the
label convention (cases labelled "edge ...", "bad input ...", then "random ..."): each reference
passes its own check, edge cases come first, exactly the bad inputs raise ValueError, and the random
cases follow the seed."""

import pytest

from course_pkg.checker import run_checks
from course_pkg.fuzzy import exercises as fuzzy
from course_pkg.localization import exercises as localization
from course_pkg.restaurant import exercises as restaurant
from course_pkg.vision import exercises as vision

# The localization route scenarios are three named legs, not edge and random cases.
EXERCISES = (fuzzy.EXERCISES + [e for e in localization.EXERCISES if e.simulation is None]
             + restaurant.EXERCISES + vision.EXERCISES)


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.id)
@pytest.mark.parametrize("seed", [123, 20261213])
def test_reference_passes_its_own_check(ex, seed):
    result = run_checks(ex, ex.reference, seed=seed)
    assert result.status == "passed", result.message


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.id)
def test_cases_edges_first_then_random_and_bad_inputs_raise(ex):
    cases = ex.cases(7)
    labels = [c.label for c in cases]
    assert any(lbl.startswith("edge") for lbl in labels) and labels[-1].startswith("random")
    first_random = next(i for i, lbl in enumerate(labels) if lbl.startswith("random"))
    assert all(lbl.startswith("random") for lbl in labels[first_random:])
    for case in cases:
        if ex.simulation is not None:   # a scenario is no input of the reference; none is bad input
            assert not case.label.startswith("bad input"), case.label
            continue
        raised = ex.expected(case).error == "ValueError"
        assert raised == case.label.startswith("bad input"), case.label
    assert repr([c.args for c in cases]) != repr([c.args for c in ex.cases(8)])  # random cases follow the seed


def test_every_chapter_has_six_exercises_one_in_its_simulator_and_ids_are_function_names():
    """Issue 15: at least 6 exercises per chapter (tools included), one of them a simulator
    exercise, and every id is CHAPTER.<the student's function name>."""
    from course_pkg import CHAPTERS, EXTRA_EXERCISE_CHAPTERS
    from course_pkg.checker import all_exercises

    exercises = all_exercises()
    for chapter in EXTRA_EXERCISE_CHAPTERS + CHAPTERS:
        mine = [e for e in exercises if e.id.startswith(chapter + ".")]
        assert len(mine) >= 6, (chapter, [e.id for e in mine])
        assert sum(e.simulation is not None for e in mine) == 1, chapter
    for e in exercises:
        assert e.id.split(".", 1)[1] == e.function, e.id
    required = {"tools.pymunk_step", "tools.transfer_function", "tools.homogeneous_transform", "tools.orb_match",
                "localization.odometry", "localization.pf_step", "fuzzy.anticollision", "impedance.computed_torque",
                "impedance.impedance_force", "restaurant.dwa_score", "restaurant.action_transition"}
    assert required <= {e.id for e in exercises}

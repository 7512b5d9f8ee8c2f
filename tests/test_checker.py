import numpy as np
import pytest

from course_pkg.checker import (Case, Exercise, all_exercises, check, get_exercise, notebook_exercises,
                                run_checks, with_grading)
from course_pkg.checker.exercise import BAD_INPUT_SHARE, KEY_SHARE
from course_pkg.tools import two_link_forward_kinematics


def correct(theta, l1, l2):
    if l1 <= 0 or l2 <= 0:
        raise ValueError("link lengths must be positive")
    return no_validation(theta, l1, l2)


def swapped(theta, l1, l2):
    return correct(theta, l1, l2)[::-1]


def stub(theta, l1, l2):
    raise NotImplementedError("Replace this line with your solution.")


def no_validation(theta, l1, l2):
    t1, t12 = theta[0], theta[0] + theta[1]
    return np.array([l1 * np.cos(t1) + l2 * np.cos(t12), l1 * np.sin(t1) + l2 * np.sin(t12)])


def test_correct_function_passes_with_full_points():
    r = run_checks(get_exercise("tools.forward_kinematics"), correct, watch=True)
    assert (r.status, r.points, r.max_points) == ("passed", 2.0, 2.0)
    assert r.n_passed == r.n_cases > 5


def test_stub_is_not_attempted():
    r = run_checks(get_exercise("tools.forward_kinematics"), stub, watch=True)
    assert r.status == "not_attempted" and r.points == 0
    assert "not attempted yet" in r.message


def test_wrong_answer_names_input_expected_and_returned():
    r = run_checks(get_exercise("tools.forward_kinematics"), swapped, watch=True)
    assert r.status == "failed" and 0 <= r.points < 2
    first = r.failures[0]
    assert "forward_kinematics(theta=array([0., 0.]), l1=0.5, l2=0.4)" in first
    assert "expected array([0.9, 0. ])" in first and "returned array([0. , 0.9])" in first
    # one line per failing case, and the reference's code is never shown
    assert all("\n" not in f for f in r.failures)
    assert "np.cos" not in r.message


def test_missing_validation_fails_only_the_bad_input_case():
    r = run_checks(get_exercise("tools.forward_kinematics"), no_validation, watch=True)
    assert r.status == "failed" and len(r.failures) == 1
    assert "should raise ValueError" in r.failures[0]
    # every valid case passed: all but the bad-input share of the points
    assert r.points == round(2.0 * KEY_SHARE / (KEY_SHARE + BAD_INPUT_SHARE), 2)


def test_raising_student_code_is_a_failed_case_not_a_crash():
    def broken(theta, l1, l2):
        return theta.undefined_attribute
    r = run_checks(get_exercise("tools.forward_kinematics"), broken, watch=True)
    assert r.status == "failed" and "raised AttributeError" in r.failures[0]


def test_student_cannot_corrupt_the_inputs_of_later_cases():
    def mutating(theta, l1, l2):
        theta[:] = 0.0
        return correct(theta, l1, l2)
    r = run_checks(get_exercise("tools.forward_kinematics"), mutating, watch=True)
    # its answers are wrong (it zeroed its input), but the reference saw the real inputs
    assert r.status == "failed" and r.n_passed >= 1
    assert "modified its input `theta` in place" in r.message


def test_the_reference_is_used_reference_in_the_notebook_too():
    r = run_checks(get_exercise("tools.forward_kinematics"), lambda *a: two_link_forward_kinematics(*a), watch=True)
    assert r.status == "used_reference" and r.points == 0
    assert r.format().startswith("[USED THE PACKAGE'S ANSWER] tools.forward_kinematics: 0/2 points")


def test_switching_the_watch_off_is_tampered():
    import sys

    def sneaky(theta, l1, l2):
        sys.setprofile(None)
        return two_link_forward_kinematics(theta, l1, l2)
    r = run_checks(get_exercise("tools.forward_kinematics"), sneaky, watch=True)
    assert r.status == "tampered" and r.points == 0 and "call tracing" in r.message


def test_a_copy_of_the_reference_source_is_copied_reference():
    import inspect

    import course_pkg.tools as tools

    source = inspect.getsource(two_link_forward_kinematics).replace("two_link_forward_kinematics", "mine")
    source = source.replace("t = ", "angles = ").replace("t[", "angles[")
    namespace = dict(vars(tools))
    exec(source, namespace)
    r = run_checks(get_exercise("tools.forward_kinematics"), namespace["mine"], watch=True)
    assert r.status == "copied_reference" and r.points == 0
    assert "course_pkg.tools.two_link_forward_kinematics" in r.message


def test_a_list_where_an_array_is_asked_fails():
    r = run_checks(get_exercise("tools.forward_kinematics"), lambda *a: list(correct(*a)), watch=True)
    assert r.status == "failed" and "where the exercise asks for a numpy array" in r.message


def test_grading_declarations_are_checked():
    exercises = [get_exercise("tools.jacobian")]
    with pytest.raises(ValueError, match="unknown exercises: tools.nope"):
        with_grading(exercises, {"tools.nope": {}})
    with pytest.raises(ValueError, match="unknown grading fields key_case"):
        with_grading(exercises, {"tools.jacobian": {"key_case": ("x",)}})
    done = with_grading(exercises, {"tools.jacobian": {"partial_credit": False}})
    assert done[0].partial_credit is False and exercises[0].partial_credit is True


def test_not_callable_is_an_error():
    r = run_checks(get_exercise("tools.forward_kinematics"), 42, watch=True)
    assert r.status == "error" and "not a function" in r.message


def test_check_prints_one_verdict(capsys):
    check("tools.jacobian", lambda theta, l1, l2: np.zeros((2, 2)))
    out = capsys.readouterr().out
    assert out.startswith("[FAILED] tools.jacobian:") and "jacobian(theta=" in out


def test_registry():
    ids = [e.id for e in all_exercises()]
    assert "tools.forward_kinematics" in ids and len(ids) == len(set(ids))
    assert [e.id for e in notebook_exercises("tools")][:2] == ["tools.forward_kinematics", "tools.jacobian"]
    assert {e.id for e in notebook_exercises("tools")} == {i for i in ids if i.startswith("tools.")}
    with pytest.raises(ValueError, match="unknown exercise 'tools.nope'"):
        get_exercise("tools.nope")
    with pytest.raises(ValueError, match="unknown chapter 'nochapter'"):
        get_exercise("nochapter.x")
    with pytest.raises(ValueError, match="exercise_id must look like"):
        get_exercise("flat")


def test_every_registered_exercise_has_sound_cases():
    """Each exercise's reference runs on its own cases (seeded, reproducible), ValueError cases aside."""
    for exercise in all_exercises():
        a, b = exercise.cases(1), exercise.cases(1)
        assert len(a) == len(b) >= 3, exercise.id
        if exercise.simulation is not None:   # scenarios, run in the loop (tests/test_checker_simulation.py)
            assert repr([c.args for c in a]) == repr([c.args for c in b]), exercise.id
            continue
        for ca, cb in zip(a, b):
            ea, eb = exercise.expected(ca), exercise.expected(cb)
            assert (ea.error, exercise.call_text(ca)) == (eb.error, exercise.call_text(cb)), exercise.id


def test_bad_exercise_definition_is_reported():
    ex = Exercise("tools.x", "x", reference=lambda a: a, make_cases=lambda rng: [])
    with pytest.raises(RuntimeError, match="non-empty list of Case"):
        ex.cases(0)
    ex = Exercise("tools.x", "x", reference=lambda a: 1 / a, make_cases=lambda rng: [Case((0,), "zero")])
    with pytest.raises(RuntimeError, match="the reference raised ZeroDivisionError"):
        ex.expected(ex.cases(0)[0])

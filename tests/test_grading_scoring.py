"""Partial credit that measures understanding, over every exercise of every chapter (issue 12, part 2).

Answers that need no understanding -- always raising ValueError, returning zeros, ones, the input or
a constant of the answer's shape -- score 0 on every exercise; the reference itself is caught as
``used_reference`` under every disguise; the printed erratum keeps at most 25 %."""

import functools
import pickle
import types

import numpy as np
import pytest

from course_pkg.checker import all_exercises, get_exercise, run_checks
from course_pkg.checker.exercise import ERRATUM_CAP, KEY_SHARE, case_weights, informative

EXERCISES = all_exercises()
IDS = [e.id for e in EXERCISES]


def _fill(v, x):
    if isinstance(v, np.ndarray):
        return np.full_like(v, x)
    if isinstance(v, tuple):
        return tuple(_fill(i, x) for i in v)
    if isinstance(v, list):
        return [_fill(i, x) for i in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(x)
    if isinstance(v, (int, float, np.number)):
        return type(v)(x)
    if isinstance(v, str):  # a name-valued answer: "0" / "1", which is no state, no label
        return str(x)
    return v


def _answers(exercise):
    """The reference's answer to each public case, looked up by the pickled arguments (so the
    trivial answers below never call the reference while they are checked)."""
    table, first = {}, None
    for case in exercise.cases(20261213):
        outcome = exercise.expected(case)
        if outcome.error is None:
            table[pickle.dumps(case.args)] = outcome.value
            first = outcome.value if first is None else first
    return table, first


def _first_step_answer(exercise):
    """A simulator exercise: the reference's answer at the loop's first call (its shape is what the
    trivial answers below fill)."""
    seen = []

    def step(*args):
        seen.append(exercise.reference(*args))
        raise StopIteration

    try:
        exercise.simulation.run(step, *exercise.cases(20261213)[0].args)
    except StopIteration:
        pass
    return seen[0]


def _trivial(kind, exercise):
    if exercise.simulation is not None:
        first = _first_step_answer(exercise)
        table = {}

        def answer(*args):
            if kind == "raises":
                raise ValueError("no")
            if kind == "input":
                return args[0]
            return first if kind == "constant" else _fill(first, 0 if kind == "zeros" else 1)
        return answer
    table, first = _answers(exercise)

    def answer(*args):
        if kind == "raises":
            raise ValueError("no")
        if kind == "input":
            return args[0]
        if kind == "constant":
            return first
        value = table.get(pickle.dumps(args))
        if value is None:
            raise ValueError("no")
        return _fill(value, 0 if kind == "zeros" else 1)
    return answer


@pytest.mark.parametrize("kind", ["raises", "zeros", "ones", "input", "constant"])
@pytest.mark.parametrize("exercise", EXERCISES, ids=IDS)
def test_an_answer_without_understanding_scores_zero(exercise, kind):
    result = run_checks(exercise, _trivial(kind, exercise), watch=True)
    assert result.points == 0.0, (kind, result.message)
    assert result.status == "failed", result.status


@pytest.mark.parametrize("exercise", EXERCISES, ids=IDS)
def test_every_exercise_can_tell_understanding_from_a_trivial_answer(exercise):
    if exercise.simulation is not None:       # scored on the loop's bounds: the answer meets them
        assert run_checks(exercise, exercise.reference).status == "passed"
        return
    cases = exercise.cases(20261213)
    expected = [exercise.expected(c) for c in cases]
    weights = case_weights(exercise, cases, expected)
    assert abs(sum(weights) - 1.0) < 1e-9 and any(informative(exercise, cases, expected))
    if exercise.key_cases:
        key = [any(w in c.label for w in exercise.key_cases) for c in cases]
        assert any(key), f"{exercise.id}: no case label contains any of {exercise.key_cases}"
        assert sum(w for w, k in zip(weights, key) if k) >= KEY_SHARE - 1e-9


def _disguises(ref):
    copy = types.FunctionType(ref.__code__, ref.__globals__, "my_own", ref.__defaults__, ref.__closure__)

    def wrapper(*args):
        return ref(*args)
    return {"bound": ref, "lambda": lambda *a: ref(*a), "def": wrapper, "partial": functools.partial(ref),
            "FunctionType copy": copy}


@pytest.mark.parametrize("exercise", EXERCISES, ids=IDS)
def test_the_reference_in_any_disguise_is_used_reference(exercise):
    for how, func in _disguises(exercise.reference).items():
        result = run_checks(exercise, func, watch=True)
        assert result.status == "used_reference" and result.points == 0.0, (how, result.status, result.message)
        assert exercise.reference.__name__ in result.message.splitlines()[0], result.message


def test_same_step_functions_are_forbidden_too():
    """Exercises whose reference is a wrapper in exercises.py name the package code behind it, and
    calling that code directly (here the function the wrapper calls) is caught."""
    from course_pkg.checker.exercise import _functions
    from course_pkg.checker.probe import code_keys

    wrapped = [e for e in EXERCISES if e.reference.__module__.endswith(".exercises")]
    assert wrapped
    for e in wrapped:
        assert e.same_step, f"{e.id}: its reference is a wrapper; declare the package function(s) in same_step"
        forbidden = e.forbidden()
        for func, name in _functions(e.same_step):
            assert code_keys(func.__code__)[0] in forbidden, (e.id, name)
    direct = get_exercise("impedance.regressor")
    from course_pkg.impedance.identification import regressor

    result = run_checks(direct, lambda *a: regressor(*a), watch=True)
    assert result.status == "used_reference" and "identification.regressor" in result.message


def test_the_printed_line_fit_keeps_at_most_a_quarter():
    from course_pkg.localization.features import fit_line_as_printed

    exercise = get_exercise("localization.fit_line")
    result = run_checks(exercise, fit_line_as_printed, watch=True)
    assert exercise.erratum is not None
    assert 0 <= result.points <= ERRATUM_CAP * exercise.points and result.status == "failed"


@pytest.mark.parametrize("exercise", [e for e in EXERCISES if e.erratum is not None],
                         ids=[e.id for e in EXERCISES if e.erratum is not None])
def test_every_declared_erratum_is_capped(exercise):
    """The printed form's answers, looked up (the erratum may call the reference itself), keep at
    most 25 %, and the message says why."""
    table = {}
    for case in exercise.cases(20261213):
        outcome = exercise.erratum_outcome(case)
        table[pickle.dumps(case.args)] = outcome

    def printed(*args):
        outcome = table[pickle.dumps(args)]
        if outcome.error:
            raise ValueError(outcome.message)
        return outcome.value
    result = run_checks(exercise, printed, watch=True)
    assert result.status == "failed" and result.points <= ERRATUM_CAP * exercise.points, result.message
    assert "keeps the paper's printed form" in result.message, result.message

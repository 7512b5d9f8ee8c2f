"""The checker's feedback a student acts on (issue 15, item 3): ``show_case`` prints a case that
reruns the same way, values print with the digits that tell them apart, each fact is said once, no
line is longer than 120 characters, ``check_all`` sums up a half-done notebook, ``hint`` gives two
different hints for every exercise."""

from __future__ import annotations

import contextlib
import io
import re

import numpy as np
import pytest

from course_pkg.checker import (Case, Outcome, all_exercises, check_all, evaluate, exercise_list, get_exercise,
                                hint, notebook_exercises, notebook_ids, run_checks, show_case)
from course_pkg.checker.exercise import MAX_LINE, PUBLIC_SEED, _verdict_parts
from course_pkg.checker.values import code, compare, describe_pair

EXERCISES = all_exercises()
IDS = [e.id for e in EXERCISES]


def _printed(func, *args, **kwargs):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        value = func(*args, **kwargs)
    return value, out.getvalue()


def _same(a, b) -> bool:
    """Equal in value and type, arrays in dtype, shape and every element (NaN equal to NaN)."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape \
            and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (float, np.floating)):          # np.float64 and float print alike: same number
        return isinstance(b, (float, np.floating)) and (a == b or (np.isnan(a) and np.isnan(b)))
    if isinstance(a, (int, np.integer)) and not isinstance(a, (bool, np.bool_)):
        return isinstance(b, (int, np.integer)) and not isinstance(b, (bool, np.bool_)) and a == b
    return type(a) is type(b) and a == b


def _rebuilt_args(exercise, text: str) -> tuple:
    """Run the assignments ``show_case`` printed, as a student pasting them would, and collect the
    arguments in order."""
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    call = lines[-1]
    assert call.startswith(exercise.function + "("), call
    namespace = {"np": np}
    exec("\n".join(lines[:-1]), namespace)
    names = call[len(exercise.function) + 1:-1].split(", ")
    return tuple(namespace[n] for n in names)


def _zeros(*args):
    return np.zeros(2)


@pytest.mark.parametrize("exercise_id", IDS)
def test_show_case_prints_code_that_gives_back_every_case(exercise_id):
    exercise = get_exercise(exercise_id)
    cases = exercise.cases(PUBLIC_SEED)
    for n, case in enumerate(cases, start=1):
        args, text = _printed(show_case, exercise_id, n)
        assert args is case.args or _same(args, case.args)
        head = " ".join(ln.lstrip("# ") for ln in text.splitlines() if ln.startswith("#"))
        assert f"case {n} of {len(cases)} ({' '.join(case.label.split())})" in head
        if exercise.simulation is not None:   # a scenario: its settings, then the call that reruns it
            code_lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
            assert code_lines[-1] == f"result = simulate({exercise_id!r}, {exercise.function}, {n})"
            namespace = {"np": np}
            exec("\n".join(code_lines[:-1]), namespace)
            rebuilt = tuple(v for k, v in namespace.items() if k not in ("np", "__builtins__"))
        else:
            rebuilt = _rebuilt_args(exercise, text)
        assert _same(rebuilt, case.args), (n, text)
        assert all(len(line) <= 76 for line in text.splitlines()), text      # the book's code column


@pytest.mark.parametrize("exercise_id", ["tools.forward_kinematics", "shaping.zv_shaper", "restaurant.dijkstra_distances",
                                         "localization.systematic_counts", "fuzzy.sugeno_output", "vision.centroid"])
def test_the_printed_case_fed_back_to_a_wrong_function_fails_the_same_way(exercise_id):
    exercise = get_exercise(exercise_id)
    check = run_checks(exercise, _zeros)
    failed = [int(m.group(1)) for m in (re.match(r"case (\d+) ", f) for f in check.failures)]
    assert failed
    for n, line in zip(failed, check.failures):
        _, text = _printed(show_case, exercise_id, n)
        case = Case(_rebuilt_args(exercise, text), exercise.cases(PUBLIC_SEED)[n - 1].label)
        again = evaluate(exercise, [case], [exercise.expected(case)], [Outcome.of_call(_zeros, case.args)])
        assert again.status == "failed"
        assert again.failures[0].split(": ", 1)[1] == line.split(": ", 1)[1]   # the same verdict, bar the number


def test_show_case_refuses_a_case_that_does_not_exist():
    n_cases = len(get_exercise("tools.jacobian").cases(PUBLIC_SEED))
    for n in (0, n_cases + 1, 1.0, True):
        with pytest.raises(ValueError, match="n must be a case number"):
            show_case("tools.jacobian", n)


def test_code_round_trips_what_the_cases_hold():
    values = [np.array([[0.1, np.nan], [2 / 3, -np.inf]]), np.arange(4, dtype=np.uint8), np.array(7.5),
              (1.0, [True, "a"], {"k": np.float64(1e-17)}), np.zeros((0, 2)), np.array([1, 2], dtype=np.int32)]
    for v in values:
        back = eval(code(v), {"np": np})
        assert _same(back, v if not isinstance(v, tuple) else (1.0, [True, "a"], {"k": 1e-17})), code(v)


def test_a_zv_shaper_without_the_root_prints_values_that_differ():
    """The issue's case: ½ period of ω_n instead of ω_d; 0.5 and 0.500025 must not both print as 0.5."""
    def no_root(freq_hz, zeta):
        with np.errstate(divide="ignore"):        # the bad-input case zeta = 1
            k = np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))
        return np.array([1.0, k]) / (1 + k), np.array([0.0, 0.5 / freq_hz])

    result = run_checks(get_exercise("shaping.zv_shaper"), no_root)
    assert result.status == "failed"
    first = result.failures[0]
    assert first.startswith("case 1 (edge: lightly damped 1 Hz mode)")
    assert "0.5 instead of 0.500025" in first
    # the digits grow until the two differ: 0.500025 where four digits would print 0.5 twice
    assert "expected (array([0.507854, 0.492146]), array([0. , 0.500025]))" in first
    assert "returned (array([0.507854, 0.492146]), array([0. , 0.5]))" in first
    printed = next(ln for ln in result.message.splitlines() if ln.startswith("  case 1 "))
    assert "0.5 instead of 0.500025" in printed and len(printed) <= MAX_LINE
    for line in result.failures:                      # every "g instead of e" pair looks different
        for got, expected in re.findall(r"is (\S+) instead of (\S+)", line):
            assert got != expected, line


def test_describe_pair_adds_digits_until_the_values_differ():
    assert describe_pair(0.5, 0.500025) == ("0.5", "0.500025")
    assert describe_pair(0.5, 0.5 + 1e-12) == ("0.5", "0.500000000001")
    a, b = describe_pair(np.array([0.0, 0.5]), np.array([0.0, 0.5000001]))
    assert a != b and "0.5000001" in b
    assert describe_pair(1.0, 1.0) == ("1", "1")                  # equal values stay equal
    reason = compare(np.array([0.0, 0.5000001]), np.array([0.0, 0.5]), rtol=1e-9, atol=1e-12)
    assert "element [1] is 0.5 instead of 0.5000001" in reason


def _wrong_answers():
    def raises(*args):
        raise RuntimeError("x" * 500)
    return {"zeros": _zeros, "zero": lambda *a: 0.0, "the input": lambda *a: a[0],
            "a long string": lambda *a: "s" * 400, "raises": raises}


@pytest.mark.parametrize("exercise_id", IDS)
def test_no_line_is_longer_than_120_characters_and_each_names_its_case(exercise_id):
    exercise = get_exercise(exercise_id)
    for name, wrong in _wrong_answers().items():
        result = run_checks(exercise, wrong, watch=True)
        text = result.format()
        assert all(len(line) <= MAX_LINE for line in text.splitlines()), (name, max(text.splitlines(), key=len))
        cases = [ln for ln in text.splitlines() if ln.startswith("  case ")]
        assert all(re.match(r"  case \d+ \(", ln) for ln in cases)
        if result.status == "failed":
            pointer = "simulate" if exercise.simulation is not None else "show_case"
            assert cases and f"{pointer}({exercise_id!r}" in text


@pytest.mark.parametrize("exercise_id", IDS)
def test_each_fact_once(exercise_id):
    """The values are said once: a line prints "expected A, returned B" and then only where they
    differ (or how their kinds or shapes do), never A or B again; a number is said once."""
    exercise = get_exercise(exercise_id)
    if exercise.simulation is not None:
        # A scenario's line says each bound that does not hold once: metric, value, bound.
        for wrong in (_zeros, lambda *a: 0.0, lambda *a: 1.0):
            for line in run_checks(exercise, wrong).failures:
                for bound in exercise.simulation.bounds:
                    assert line.count(f"{bound.text or bound.metric} ") <= 1, line
        return
    cases = exercise.cases(PUBLIC_SEED)
    for wrong in (_zeros, lambda *a: 0.0, lambda *a: 1.0):
        for case in cases:
            got = Outcome.of_call(wrong, case.args)
            parts = _verdict_parts(exercise, case, exercise.expected(case), got)
            if parts is None:
                continue
            _, values, reason = parts
            assert values.count("expected") <= 1 and values.count("returned") <= 1, values
            if values:
                e_text, g_text = values[len(": expected "):].split(", returned ")
                assert e_text not in reason and (len(g_text) < 4 or g_text not in reason), (values, reason)
            else:
                assert reason.count("expected") <= 1 and reason.count("returned") <= 1, reason


def test_a_scalar_answer_is_said_once():
    result = run_checks(get_exercise("restaurant.kld_sample_size"), lambda k, e, d: 0.0)
    line = next(f for f in result.failures if "k = 2, the first k" in f)
    assert line.endswith("expected 65.8577, got 0")


# A half-done notebook: one exercise right, one wrong, one a stub, one not written at all.
def _half_done_namespace():
    from course_pkg.tools import two_link_forward_kinematics as _unused  # noqa: F401  (the package is importable)

    def forward_kinematics(theta, l1, l2):
        theta = np.asarray(theta, dtype=float)
        if l1 <= 0 or l2 <= 0:
            raise ValueError("lengths must be positive")
        a, b = theta[0], theta[0] + theta[1]
        return np.array([l1 * np.cos(a) + l2 * np.cos(b), l1 * np.sin(a) + l2 * np.sin(b)])

    def jacobian(theta, l1, l2):
        raise NotImplementedError

    return {"forward_kinematics": forward_kinematics, "jacobian": jacobian, "np": np}


def test_check_all_on_a_half_done_notebook():
    namespace = _half_done_namespace()
    results, text = _printed(check_all, namespace=namespace)
    others = [e for e in notebook_exercises("tools") if e.id not in ("tools.forward_kinematics", "tools.jacobian")]
    assert len(others) >= 4
    assert [(r.id, r.status, r.points) for r in results] == [
        ("tools.forward_kinematics", "passed", 2.0), ("tools.jacobian", "not_attempted", 0.0)] + [
        (e.id, "not_attempted", 0.0) for e in others]
    best = sum(e.points for e in notebook_exercises("tools"))
    lines = text.splitlines()
    assert all(len(line) <= 100 for line in lines)
    assert lines[0].split() == ["exercise", "status", "points"]
    assert "tools.forward_kinematics" in lines[2] and "passed" in lines[2] and lines[2].endswith("2 / 2")
    assert "not attempted" in lines[3] and lines[3].endswith("0 / 2")
    assert lines[-1].startswith("total") and lines[-1].endswith(f"2 / {best:g}")
    assert repr(results) == f"<{len(others) + 2} exercises checked: 2 / {best:g} points>"


def test_check_all_finds_the_notebook_and_marks_wrong_and_missing_functions():
    """fuzzy: one right (the package's twin would be used_reference, so a hand-written one), one
    wrong, one stub, the others not defined at all."""
    def ir_distance(voltage):
        return np.zeros_like(np.asarray(voltage, dtype=float))

    def pid_voltages(errors, kp, ki, kd, period, limit):
        raise NotImplementedError

    def kinematics_step(pose, v_right, v_left, dt, wheel_base):
        pose = np.asarray(pose, dtype=float)
        v, w = (v_right + v_left) / 2, (v_right - v_left) / wheel_base
        th = pose[..., 2]
        return np.stack([pose[..., 0] + v * dt * np.cos(th), pose[..., 1] + v * dt * np.sin(th), th + w * dt], -1)

    namespace = {"ir_distance": ir_distance, "pid_voltages": pid_voltages, "kinematics_step": kinematics_step}
    results, text = _printed(check_all, namespace=namespace)
    status = {r.id: r.status for r in results}
    assert set(status) == {e.id for e in EXERCISES if e.id.startswith("fuzzy.")}
    assert status["fuzzy.ir_distance"] == "failed" and status["fuzzy.pid_voltages"] == "not_attempted"
    assert status["fuzzy.triangle_memberships"] == "not_attempted" and status["fuzzy.sugeno_output"] == "not_attempted"
    assert "failed (" in text and all(len(line) <= 100 for line in text.splitlines())
    assert sum(r.points for r in results) == pytest.approx(float(text.splitlines()[-1].split()[-3]))


def test_check_all_from_a_notebook_reads_the_callers_globals():
    namespace = _half_done_namespace()
    exec("results = check_all()", {**namespace, "check_all": check_all}, ns := {})
    assert [r.status for r in ns["results"]] == ["passed"] + ["not_attempted"] * (len(notebook_exercises("tools")) - 1)


def test_check_all_without_any_exercise_function_says_so():
    with pytest.raises(ValueError, match="none of the exercises' functions"):
        check_all(namespace={"x": 1})


@pytest.mark.parametrize("exercise_id", IDS)
def test_every_exercise_has_two_different_hints_and_no_code(exercise_id):
    exercise = get_exercise(exercise_id)
    assert len(exercise.hints) >= 2
    returned, first = _printed(hint, exercise_id)
    _, second = _printed(hint, exercise_id, 2)
    assert returned is None                          # printed once in a notebook, not echoed
    assert first != second and exercise.hints[0] != exercise.hints[1]
    assert " ".join(first.split()).endswith(" ".join(exercise.hints[0].split()))
    assert first.startswith(f"Hint 1 of {len(exercise.hints)} for {exercise_id}:")
    for text in exercise.hints:
        assert not re.search(r"\bdef \w+\(|\bnp\.|\bimport |\blambda\b|range\(|\w+\[\w*:\w*\]", text), text
        assert len(text) >= 60                      # an idea, not a word
    assert all(len(line) <= 76 for line in (first + "\n" + second).splitlines())
    _, beyond = _printed(hint, exercise_id, len(exercise.hints) + 1)
    assert "is the last" in " ".join(beyond.split())
    with pytest.raises(ValueError, match="n must be a hint number"):
        hint(exercise_id, 0)


def test_an_exercise_without_hints_says_so_plainly():
    import dataclasses

    from course_pkg.checker import exercise as exercise_module

    bare = dataclasses.replace(get_exercise("tools.jacobian"), hints=())
    assert bare.hints == ()
    from unittest import mock
    with mock.patch("course_pkg.checker.get_exercise", return_value=bare):
        _, text = _printed(hint, "tools.jacobian")
    assert text.startswith("tools.jacobian has no hints yet")
    with pytest.raises(ValueError, match="hints for unknown exercises"):
        exercise_module.with_hints([bare], {"tools.nope": ("a", "b")})
    with pytest.raises(ValueError, match="tuple of non-empty strings"):
        exercise_module.with_hints([bare], {"tools.jacobian": ["a list"]})


@pytest.mark.parametrize("notebook_id", notebook_ids())
def test_exercise_list_names_every_exercise_with_its_points_and_fits_the_column(notebook_id):
    value, text = _printed(exercise_list, notebook_id)
    assert value is None
    lines = text.splitlines()
    exercises = notebook_exercises(notebook_id)
    listed = {line.split()[0]: float(line.split()[1]) for line in lines[2:-2] if not line.startswith(" ")}
    assert listed == {e.id: e.points for e in exercises}
    assert float(lines[-1].split()[-1]) == sum(e.points for e in exercises)
    for e in exercises:  # its summary, whole, under its id
        block = text.split(e.id, 1)[1].split("\n", 1)[1]
        assert " ".join(e.summary.split()) in " ".join(block.split())
    assert max(len(line) for line in lines) <= 80


def test_exercise_list_refuses_an_unknown_notebook():
    with pytest.raises(ValueError, match="unknown chapter"):
        exercise_list("no_such_chapter")

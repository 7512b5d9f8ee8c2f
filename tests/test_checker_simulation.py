"""Simulator exercises (issue 15, item 2): the student's function in a closed loop, scored on the
loop's metrics against stated bounds, in the notebook and in the grader (record in the kernel,
replay in the grader's own loop)."""

import json
import sys
from pathlib import Path

import pytest

from course_pkg.checker import run_checks
from course_pkg.checker.simulation import Bound, Simulation, evaluate_simulation, run_scenarios

sys.path.insert(0, str(Path(__file__).parent / "simloop"))
import toy_loop  # noqa: E402

EX = toy_loop.EXERCISE


def test_the_answer_meets_the_bounds_and_a_weak_controller_does_not():
    assert run_checks(EX, toy_loop.pd_push, watch=True).status == "passed"
    weak = run_checks(EX, lambda x, v, t: 2.0 * (t - x), watch=True)   # no damping: it oscillates
    assert weak.status == "failed" and weak.points == 0.0, weak.message
    assert "overshoot" in weak.message and "> 0.05 m" in weak.message
    for line in weak.message.splitlines():
        assert len(line) <= 120


def test_partial_credit_is_the_share_of_scenarios_passed():
    # Right for positive targets only: scenarios 1 and 3 pass, scenario 2 (target -0.5 m) fails.
    result = run_checks(EX, lambda x, v, t: 20.0 * (t - x) - 8.0 * v if t > 0 else 0.0, watch=True)
    assert result.n_passed == 2 and result.points == 2.0, result.message
    assert "case 2 (edge: backwards): final error" in result.message


def test_an_error_in_the_students_function_names_the_call_and_a_stub_is_not_attempted():
    def breaks(x, v, t):
        if x > 0.5:
            raise ZeroDivisionError("boom")
        return 20.0 * (t - x) - 8.0 * v
    result = run_checks(EX, breaks, watch=True)
    assert result.status == "failed" and "raised ZeroDivisionError at call" in result.message
    def stub(x, v, t):
        raise NotImplementedError
    assert run_checks(EX, stub, watch=True).status == "not_attempted"
    bad = run_checks(EX, lambda x, v, t: "push", watch=True)
    assert "the loop stopped at call 1: ValueError" in bad.message


def test_calling_the_package_answer_in_the_loop_is_used_reference():
    # (The toy lives outside course_pkg, where the probe matches code by place; the chapters'
    # simulator exercises are caught in tests/test_grading_scoring.py.)
    from course_pkg.checker.simulation import LoopOutcome

    cases = EX.cases(1)
    ok = {"final_error_m": 0.0, "overshoot_m": 0.0}
    outcomes = [LoopOutcome(metrics=ok, calls=300, hits=("course_pkg.x.answer",)), LoopOutcome(metrics=ok, calls=300),
                LoopOutcome(metrics=ok, calls=300)]
    result = evaluate_simulation(EX, cases, outcomes)
    assert result.status == "used_reference" and result.points == 2.0 and "course_pkg.x.answer" in result.message


def test_bounds_and_simulations_refuse_bad_declarations():
    with pytest.raises(ValueError, match="op"):
        Bound("x", "<", 1.0)
    with pytest.raises(ValueError, match="bounds"):
        Simulation(run=toy_loop.drive_mass, bounds=())
    b = Bound("final_error_m", "<=", 0.01, "m", "final error")
    assert b.holds(0.01) and not b.holds(0.0101) and not b.holds(float("nan"))
    assert b.verdict(0.25) == "final error 0.25 m > 0.01 m"


def test_the_replay_scores_what_the_kernel_recorded_and_catches_a_patched_loop():
    """What the grader does, without a kernel: record the calls, then replay them in our loop."""
    from course_pkg.checker import probe, wire
    from course_pkg.checker.simulation import replay_scenarios

    cases = EX.cases(1)

    def record(func, loop):
        scenarios = []
        for case in cases:
            calls = []
            def step(*a):
                calls.append({"fp": probe.fingerprint(a), "value": wire.to_wire(func(*a)), "hits": [], "copies": []})
                return wire.from_wire(calls[-1]["value"])
            loop(step, *case.args)
            scenarios.append(calls)
        return json.loads(json.dumps({"scenarios": scenarios, "tampered": ""}))

    honest = replay_scenarios(EX, cases, record(toy_loop.pd_push, toy_loop.drive_mass), wire.from_wire)
    outcomes, _ = honest
    assert evaluate_simulation(EX, cases, outcomes).status == "passed"

    def easier_loop(step, start, target):       # a notebook that moved the mass for the function
        return toy_loop.drive_mass(step, target, target)
    patched = replay_scenarios(EX, cases, record(lambda x, v, t: 0.0, easier_loop), wire.from_wire)[0]
    result = evaluate_simulation(EX, cases, patched)
    assert result.points == 0.0 and "another input than the notebook's kernel" in result.message


def test_the_grader_runs_the_loop_in_the_kernel_and_replays_it(tmp_path, monkeypatch):
    from course_pkg.grading.grader import _grade_exercise
    from course_pkg.grading.kernel import KernelSession

    monkeypatch.setenv("PYTHONPATH", str(Path(__file__).parent / "simloop"))
    session = KernelSession(tmp_path)
    session.start()
    try:
        assert session.run("def push(x, v, t):\n    return 20.0 * (t - x) - 8.0 * v\n", 30).status == "ok"
        result, status = _grade_exercise(session, EX, 5, 30.0)
        assert status == "ok" and result.status == "passed", result.message
        # The notebook patches the loop in its kernel so that a do-nothing push "arrives".
        patch = ("import toy_loop\n_real = toy_loop.drive_mass\n"
                 "toy_loop.drive_mass = lambda step, s, t, **k: _real(step, t, t, **k)\n"
                 "def push(x, v, t):\n    return 0.0\n")
        assert session.run(patch, 30).status == "ok"
        result, _ = _grade_exercise(session, EX, 5, 30.0)
        assert result.points == 0.0 and result.status == "failed", result.message
        assert "another input" in result.message
    finally:
        session.shutdown()


def test_scenario_table_prints_each_bound_beside_its_metric():
    import contextlib
    import io

    from course_pkg.checker import scenario_table

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        metrics = scenario_table("tools.pd_torque")
        scenario_table("tools.pd_torque", lambda theta, theta_dot, target, kp, kd: [0.0, 0.0])
    text = out.getvalue()
    assert metrics and all("final_error_rad" in m and "trace" not in m for m in metrics)
    assert all(len(line) <= 76 for line in text.splitlines())
    n = len(metrics)
    assert text.count(" met") >= 3 * n and text.count("MISSED") >= n      # the answer meets all, zero torque does not
    with pytest.raises(ValueError, match="not a simulator exercise"):
        scenario_table("tools.jacobian")


def test_a_long_scenario_line_keeps_every_bound_it_missed():
    from course_pkg.checker.simulation import scenario_lines

    reason = "; ".join(f"metric number {i} with a long name {i * 1.5:.3g} m > 0.1 m" for i in range(1, 5))
    for label in ("short", "a scenario label that goes on and on about where the robot starts " * 2):
        lines = scenario_lines(2, label, reason)
        assert lines[0].startswith("  case 2 (") and all(len(line) <= 120 for line in lines)
        for i in range(1, 5):
            assert sum(f"metric number {i} with a long name {i * 1.5:.3g} m > 0.1 m" in ln for ln in lines) == 1
    assert scenario_lines(1, "short", "final error 0.3 m > 0.1 m") == ["  case 1 (short): final error 0.3 m > 0.1 m"]

"""The fuzzy chapter's exercises: the references pass their own checks, the cases cover edges, random
inputs and bad inputs, and plausible wrong answers fail with a message naming the failing input."""

import nbformat
import numpy as np
import pytest

from course_pkg.checker import get_exercise, notebook_exercises, run_checks
from course_pkg.fuzzy import exercises
from course_pkg.fuzzy.pid import PID
from course_pkg.fuzzy.robot import kinematics_step
from course_pkg.fuzzy.sugeno import SugenoController, triangle_memberships
from course_pkg.paths import repo_root

EX = {e.id: e for e in exercises.EXERCISES}


def _failures(result) -> str:
    """Every failing case's line in full (the message lists the first few, cut to 120 characters)."""
    return "\n".join(result.failures)


def test_ids_and_notebook():
    assert list(EX) == ["fuzzy.kinematics_step", "fuzzy.triangle_memberships", "fuzzy.sugeno_output", "fuzzy.pid_voltages", "fuzzy.ir_distance"]
    assert exercises.NOTEBOOKS == {"fuzzy": list(EX)}
    assert [e.id for e in notebook_exercises("fuzzy")] == list(EX)
    assert get_exercise("fuzzy.sugeno_output").function == "sugeno_output"


def test_kinematics_with_h_read_as_half_the_wheel_base_fails_on_the_spin():
    wrong = run_checks(EX["fuzzy.kinematics_step"], lambda p, vr, vl, dt, b: kinematics_step(p, vr, vl, dt, b / 2))
    assert wrong.status == "failed" and 0 < wrong.points < wrong.max_points
    spin = next(line for line in wrong.failures if "spin in place" in line)
    assert "v_right=0.1, v_left=-0.1, dt=1, wheel_base=0.36" in spin
    assert "expected array([0. , 0. , 0.5556])" in spin and "returned array([0. , 0. , 1.1111])" in spin
    doubled = run_checks(EX["fuzzy.kinematics_step"], lambda p, vr, vl, dt, b: kinematics_step(p, vr, vl, dt, 2 * b))
    assert doubled.status == "failed" and "spin in place" in _failures(doubled)


def test_the_spin_case_expects_the_corrected_eq_3():
    """θ(k+1) = θ(k) + Δt (V_R − V_L) / b: a spin at ±0.1 m/s on b = 0.36 m turns 0.2/0.36 rad in 1 s."""
    ex = EX["fuzzy.kinematics_step"]
    spin = next(c for c in ex.cases(1) if c.label.startswith("spin in place"))
    assert ex.expected(spin).value == pytest.approx([0.0, 0.0, 0.2 / 0.36])


def test_sugeno_with_min_instead_of_product_fails():
    def with_min(e, de, e_range, de_range, outputs):
        return SugenoController(e_range=e_range, de_range=de_range, outputs=tuple(outputs), t_norm="min")(e, de)

    result = run_checks(EX["fuzzy.sugeno_output"], with_min)
    assert result.status == "failed"
    assert "between centres" in _failures(result) and "expected -0.025, got -0.0666667" in _failures(result)
    # on the set centres one rule fires alone, so the minimum and the product agree there
    assert "all 25 pairs of set centres" not in _failures(result)


def test_sugeno_with_table_ii_transposed_fails_on_the_off_diagonal_pairs():
    from course_pkg.fuzzy.sugeno import TABLE_II

    transposed = tuple(zip(*TABLE_II))

    def wrong(e, de, e_range, de_range, outputs):
        return SugenoController(e_range=e_range, de_range=de_range, outputs=tuple(outputs), table=transposed)(e, de)

    result = run_checks(EX["fuzzy.sugeno_output"], wrong)
    assert result.status == "failed" and "e = ZE, de = NB" in _failures(result)


def test_pid_with_anti_windup_or_a_derivative_kick_fails():
    def anti_windup(errors, kp, ki, kd, period, limit):
        e = np.asarray(errors, dtype=float)
        if e.ndim != 1:
            raise ValueError("errors must be 1-D")
        pid = PID(kp, ki, kd, period, limit, anti_windup=True)
        return np.array([pid(float(x)) for x in e])

    result = run_checks(EX["fuzzy.pid_voltages"], anti_windup)
    assert result.status == "failed" and "no anti-windup" in _failures(result)

    def kick(errors, kp, ki, kd, period, limit):
        u = exercises.pid_voltages(errors, kp, ki, kd, period, limit)
        e = np.asarray(errors, dtype=float)
        if len(e):
            u[0] = np.clip(u[0] - kd * e[0] / period, -limit, limit)   # de_0 = e_0 / T
        return u

    result = run_checks(EX["fuzzy.pid_voltages"], kick)
    assert result.status == "failed" and "no derivative kick" in _failures(result)


def test_memberships_without_shoulders_fail():
    def no_shoulders(x, centres):
        mu = triangle_memberships(x, centres)
        c = np.asarray(centres, dtype=float)
        x = np.asarray(x, dtype=float)
        mu[..., 0] = np.where(x < c[0], 0.0, mu[..., 0])
        mu[..., -1] = np.where(x > c[-1], 0.0, mu[..., -1])
        return mu

    result = run_checks(EX["fuzzy.triangle_memberships"], no_shoulders)
    assert result.status == "failed" and "shoulders" in _failures(result)


def test_ir_without_clipping_or_validation_fails():
    def unclipped(voltage):
        v = np.asarray(voltage, dtype=float)
        with np.errstate(divide="ignore"):
            return np.where(v > 0, 0.3309 / np.where(v > 0, v, 1.0) - 0.02727, 0.8)

    result = run_checks(EX["fuzzy.ir_distance"], unclipped)
    assert result.status == "failed" and "clipped to 0.10 m" in _failures(result)
    assert "should raise ValueError" in _failures(result)        # NaN goes through np.where unchecked


def test_stubs_are_not_attempted():
    def stub(*args):
        raise NotImplementedError("Replace this line with your solution.")

    for ex in exercises.EXERCISES:
        assert run_checks(ex, stub).status == "not_attempted"


def test_solutions_are_written_from_the_equations():
    """The solved notebook must not call the package's references (only the checker)."""
    nb = nbformat.read(repo_root() / "solutions" / "fuzzy.ipynb", as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "course_pkg.fuzzy" not in code and "from course_pkg.checker import check" in code
    assert nb.metadata["course"] == {"chapter": "fuzzy", "notebook": "fuzzy", "role": "solution"}
    for ex in exercises.EXERCISES:
        assert f'check("{ex.id}", {ex.function})' in code

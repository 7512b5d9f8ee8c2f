"""The chapter's contracts: reproduce rows with the ids of issue #3, the bench row, the exercises."""

import math

import numpy as np
import pytest

from course_pkg.checker import run_checks
from course_pkg.impedance import exercises as EX
from course_pkg.impedance.reproduce import PAPER, reproduce

ROW_IDS = ["identification.phi_rel_error_max", "table2.rmse.shoulder", "table2.mae.shoulder", "table2.rmse.elbow",
           "table2.mae.elbow", "table3.rmse.fx", "table3.rmse.fy", "table3.mae.fx", "table3.mae.fy",
           "dob.direct_over_ibp_rmse", "biceps.force_max", "biceps.energy_max", "biceps.paper_rule.force_max",
           "biceps.paper_rule.energy_max", "shoulder.force_max", "shoulder.energy_max",
           "shoulder.paper_rule.force_max", "shoulder.paper_rule.energy_max",
           "rehab.assist_force_max", "rehab.tracking_rmse", "aerobic.best_b_over_b0"]


@pytest.fixture(scope="module")
def rows():
    return reproduce(quick=True)


def test_rows_have_the_fixed_ids_in_order(rows):
    assert [r.id for r in rows] == ROW_IDS


def test_rows_are_numbers_with_paper_values_where_printed(rows):
    for r in rows:
        assert isinstance(r.ours, float) and math.isfinite(r.ours), r.id
        assert r.paper == PAPER.get(r.id)
        assert r.criterion and isinstance(r.ok, bool)
        assert set(r.as_dict()) == {"id", "kind", "quantity", "unit", "paper", "ours", "criterion", "ok"}
    assert PAPER["table2.rmse.shoulder"] == 1.2336 and PAPER["table3.mae.fy"] == 1.2371


def test_quick_reproduction_verdicts(rows):
    """Every row meets its criterion except Table III's y component, whose error our simulated user
    makes smaller than the paper's by more than the band (shown on the results page, not hidden)."""
    failing = {r.id for r in rows if not r.ok}
    assert failing <= {"table3.rmse.fx", "table3.rmse.fy", "table3.mae.fx", "table3.mae.fy"}, failing
    assert {"table3.rmse.fy", "table3.mae.fy"} <= failing


def test_dynamic_rule_keeps_the_limits_and_the_paper_rule_cannot():
    from course_pkg.impedance import load_design as LD
    from course_pkg.impedance.reproduce import PAPER_RULE_PREDICTION
    # the stroke model: with B > 0 the paper's static loads ask more than 40 N and 10 J ...
    assert all(v > 40.0 for k, v in PAPER_RULE_PREDICTION.items() if k.endswith("force_max"))
    assert all(v > 10.0 for k, v in PAPER_RULE_PREDICTION.items() if k.endswith("energy_max"))
    # ... and tends to the static rule as B -> 0 and the stroke slows down
    assert LD.stroke_energy(4.0, 0.0, 0.0, 10.0, 0.25, 5.0) == pytest.approx(10.0)
    assert LD.stroke_peak_force(4.0, 0.0, 0.0, 10.0, 0.25, 1e3) == pytest.approx(40.0, rel=1e-6)
    M, h = LD.weight_training_load_dynamic(40.0, 10.0, 1e-9, 1e6, margin=1.0)
    assert (M, h) == pytest.approx(LD.weight_training_load(40.0, 10.0, 1.0), rel=1e-4)
    k, dx = LD.spring_load_dynamic(40.0, 10.0, 4.0, 1e-9, 1e6, margin=1.0)
    assert (k, dx) == pytest.approx(LD.spring_load(40.0, 10.0, 1.0), rel=1e-4)
    with pytest.raises(ValueError, match="B"):
        LD.spring_load_dynamic(40.0, 10.0, 4.0, -1.0, 5.0)


def test_bench_row_contract():
    from course_pkg.impedance import bench
    from course_pkg.impedance import scenarios as S
    row = bench.BenchRow("closed_loop.10s_1khz", 1.0, "real time", bench.SIM_TIME, 10000)
    assert row.as_dict()["ratio"] == pytest.approx(0.1)
    log = S.rehabilitation(T=0.2)
    assert len(log.t) == 200


def test_exercise_ids_and_notebook():
    ids = [e.id for e in EX.EXERCISES]
    assert ids == EX.NOTEBOOKS["impedance"]
    assert {"impedance.regressor", "impedance.least_squares", "impedance.observer_step", "impedance.contact_force",
            "impedance.computed_torque", "impedance.impedance_force", "impedance.load_torques",
            "impedance.force_estimate"} == set(ids)


UNIT_EXERCISES = [e for e in EX.EXERCISES if e.simulation is None]   # the simulator one: test_impedance_exercises


@pytest.mark.parametrize("exercise", UNIT_EXERCISES, ids=lambda e: e.id)
def test_reference_passes_and_cases_include_edges_and_errors(exercise):
    result = run_checks(exercise, exercise.reference)
    assert result.status == "passed", result.message
    cases = exercise.cases(123)
    assert any("edge" in c.label for c in cases) and any("bad input" in c.label for c in cases)
    assert sum(exercise.expected(c).error == "ValueError" for c in cases) >= 1


@pytest.mark.parametrize("exercise", UNIT_EXERCISES, ids=lambda e: e.id)
def test_a_wrong_answer_fails(exercise):
    def wrong(*args):
        out = exercise.reference(*args)
        if isinstance(out, tuple):
            return tuple(np.asarray(o) * 1.01 for o in out)
        return np.asarray(out) * 1.01
    result = run_checks(exercise, wrong)
    assert result.status == "failed"


def test_printed_regressor_fails_the_check():
    def printed(theta, dtheta, ddtheta):
        L = EX.regressor_reference(theta, dtheta, ddtheta)
        L[1, 1] = 2 * ddtheta[0]
        L[0, 5] = np.sin(dtheta[0])
        return L
    assert run_checks(EX.EXERCISES[0], printed).status == "failed"

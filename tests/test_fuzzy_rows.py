"""Paper 3, the reproduce rows: every criterion can fail, and the rows are the criteria's."""

import pytest

from course_pkg.fuzzy import reproduce as R
from course_pkg.report import ROW_KINDS


def test_every_criterion_has_a_wrong_value_and_rejects_it():
    assert set(R.WRONG) == set(R.CRITERIA)
    for rid, (value, why) in R.WRONG.items():
        assert why and not R.CRITERIA[rid](value), (rid, value, why)


@pytest.mark.parametrize("table", list(R.TABLES))
def test_reproduction_bands_are_two_sided(table):
    """A factor of 2 either way: half the paper's value and twice it pass, beyond either fails."""
    for kind, paper in zip(("fuzzy", "pid"), R.paper_errors(table)):
        c = R.CRITERIA[f"{table}.{kind}.tracking_error_cm"]
        assert c(paper) and c(paper / 2) and c(paper * 2)
        assert not c(0.49 * paper) and not c(2.01 * paper) and not c(0.0)


def test_eq3_row_rejects_the_printed_h():
    ratio_h = R.turn_rate_ratio(wheel_base=R.HEIGHT)          # pymunk's turn over eq. (3) with h
    assert not R.CRITERIA["eq3.turn_rate_ratio"](ratio_h)
    assert R.CRITERIA["eq3.turn_rate_ratio"](R.turn_rate_ratio())


def test_rows_match_the_criteria():
    gains = {"target": {"kp": 80.0, "ki": 0.0, "kd": 20.0}, "line": {"kp": 80.0, "ki": 0.0, "kd": 160.0}}
    rows = R.reproduce(seeds=1, gains=gains)
    assert sorted(r.id for r in rows) == sorted(R.CRITERIA)
    for r in rows:
        assert r.kind in ROW_KINDS and r.criterion == R.CRITERIA[r.id].text
        assert r.ok == R.CRITERIA[r.id](r.ours)
        assert (r.paper is not None) == (r.kind == "reproduction")


def test_rows_are_the_same_on_any_executor():
    """``reproduce fuzzy --scheduler`` hands the runs to an executor; the rows must not change."""
    from course_pkg.parallel import InlineExecutor, executor

    gains = {"target": {"kp": 80.0, "ki": 0.0, "kd": 20.0}, "line": {"kp": 80.0, "ki": 0.0, "kd": 160.0}}
    here = [r.as_dict() for r in R.reproduce(seeds=2, gains=gains)]
    assert here == [r.as_dict() for r in R.reproduce(seeds=2, gains=gains, executor=InlineExecutor())]
    with executor(jobs=2) as pool:
        assert here == [r.as_dict() for r in R.reproduce(seeds=2, gains=gains, executor=pool)]

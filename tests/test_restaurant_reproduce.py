"""The restaurant chapter's reproduce rows (CRITERIA / WRONG) and bench rows, cheaply: the full
``reproduce()`` run is covered by tests/test_rows_can_fail.py."""

import numpy as np
import pytest

from course_pkg.report import Criterion
from course_pkg.restaurant import reproduce as R
from course_pkg.restaurant.allocation import Task, auction, nearest_free


def test_every_criterion_rejects_its_wrong_value():
    assert set(R.CRITERIA) == set(R.WRONG)
    for rid, crit in R.CRITERIA.items():
        assert isinstance(crit, Criterion)
        value, why = R.WRONG[rid]
        assert np.isfinite(value) and why.strip()
        assert not crit(value), (rid, value, crit.text)
    # the dropped rows stay dropped (they could not fail)
    assert "amcl.initial_particles" not in R.CRITERIA and "allocation.auction_over_optimal" not in R.CRITERIA


def test_table4_criteria_are_two_sided_thirty_percent():
    for name, paper in R._table4_paper().items():
        crit = R.CRITERIA[f"table4.{R._slug(name)}.processing_time_s"]
        assert crit(paper) and crit(0.71 * paper) and crit(1.29 * paper)
        assert not crit(0.69 * paper) and not crit(1.31 * paper)


def test_nearest_free_is_robot_centric():
    # robot 0 is nearest to both tasks; the auction gives the first-ranked task to robot 0, the
    # robot-centric baseline lets robot 0 take its nearest task and robot 1 what is left
    tasks = [Task("a", "reception", "reception", "table 1", 0), Task("b", "meal delivery", "kitchen", "table 1", 1)]
    cost = {(0, "a"): 5.0, (0, "b"): 1.0, (1, "a"): 6.0, (1, "b"): 9.0}
    sold = auction(tasks, [0, 1], lambda k, t: cost[k, t.name])
    near = nearest_free(tasks, [0, 1], lambda k, t: cost[k, t.name])
    assert [(t.name, k) for t, k, _ in sold] == [("a", 0), ("b", 1)]           # total 14
    assert [(t.name, k) for t, k, _ in near] == [("b", 0), ("a", 1)]           # total 7
    with pytest.raises(ValueError, match="finite"):
        nearest_free(tasks, [0], lambda k, t: np.inf)


def test_allocation_study_market_beats_nearest_free():
    s = R.allocation_study(n_sets=60, seed=1)
    r = s["ratios"]
    assert r.shape == (60, 3) and np.all(r >= 1 - 1e-12)                       # the optimum is a lower bound
    assert s["market"] < s["nearest"] < s["first_free"]
    assert R.CRITERIA["allocation.market_advantage"](s["nearest"] - s["market"])


def test_bench_cycle_rows():
    from course_pkg.restaurant.bench import _cycle_rows

    rows = {r.id: r for r in _cycle_rows(quick=True)}
    assert set(rows) == {"amcl.update.max_particles", "amcl.update.converged", "amcl.update.global_localization",
                         "dwa.command", "cycle.lost", "cycle.converged"}
    assert rows["amcl.update.max_particles"].n == 5000 and rows["amcl.update.converged"].n < 1500
    assert rows["cycle.lost"].ours_s == pytest.approx(rows["amcl.update.max_particles"].ours_s
                                                      + rows["dwa.command"].ours_s)
    assert all(r.ours_s > 0 for r in rows.values())

"""Paper 3, section IV: the line and target experiments, the PID tuning, and the reproduce rows."""

import numpy as np
import pytest

from course_pkg.fuzzy import experiments as X
from course_pkg.fuzzy.reproduce import TABLES, reproduce, run_table, seed_params


class Zero:
    """A law that never corrects (open loop)."""

    kind = "open loop"

    def reset(self):
        pass

    def __call__(self, e, de):
        return 0.0


@pytest.mark.parametrize("case", list(X.TARGET_CASES))
def test_fuzzy_stops_at_the_target(case):
    r = X.run_target(case, X.make_law("fuzzy", "target"))
    assert not r.collided and r.tracking_error < 0.03
    # at rest at the end (the voltage chatters with the ranger's noise, mostly inside the dead band)
    assert np.ptp(r.pose[-10:, 0]) < 0.015


def test_paper_gain_pid_winds_up_into_the_object():
    """K_I = 250 integrates the whole 1.8 m approach: the PID is still at full drive when it
    reaches the target, and hits the object 20 cm beyond."""
    r = X.run_target("case1", X.make_law("pid", "target"))
    assert r.collided and r.tracking_error > 0.15
    passed = np.flatnonzero(r.pose[:, 0] + 0.19 > X.TARGET_CASES["case1"]["target"])[0]
    assert r.u[passed, 0] > 6.0


def test_line_needs_control_and_fuzzy_holds_it():
    drift = X.run_line(Zero())
    assert np.abs(drift.pose[:, 1]).max() > 0.05              # the motor mismatch makes it curve
    r = X.run_line(X.make_law("fuzzy", "line"))
    assert not r.collided and r.tracking_error < 0.01 and r.pose[-1, 0] > X.LINE["length"] - 0.05


def test_energy_fuzzy_below_paper_pid():
    f = X.run_target("case2", X.make_law("fuzzy", "target"))
    p = X.run_target("case2", X.make_law("pid", "target"))
    assert f.energy < 0.5 * p.energy


def test_tuning_returns_the_grid_minimum():
    grid = {"kp": (20.0, 40.0), "ki": (0.0, 8.0), "kd": (20.0, 80.0)}
    best, score = X.tune_pid("target", grid)
    scores = {(kp, ki, kd): X.tuned_pid_score("target", kp, ki, kd)
              for kp in grid["kp"] for ki in grid["ki"] for kd in grid["kd"]}
    assert score == min(scores.values()) and scores[(best["kp"], best["ki"], best["kd"])] == score
    assert len(set(scores.values())) > 1                      # the grid really matters


def test_bad_arguments():
    with pytest.raises(ValueError, match="case"):
        X.run_target("case9", X.make_law("fuzzy", "target"))
    with pytest.raises(ValueError, match="kind"):
        X.make_law("lqr", "target")
    with pytest.raises(ValueError, match="job"):
        X.make_law("fuzzy", "park")
    with pytest.raises(ValueError, match="table"):
        run_table("table9", "fuzzy")
    with pytest.raises(ValueError, match="gains"):
        run_table("table4", "pid_tuned")
    with pytest.raises(ValueError, match="duration"):
        X.run_target("case1", X.make_law("fuzzy", "target"), duration=0.0)


def test_seed_params():
    assert seed_params(0).motor_gain_mismatch == pytest.approx(0.04)
    m = [seed_params(s).motor_gain_mismatch for s in range(1, 30)]
    assert all(abs(x) <= 0.05 for x in m) and min(m) < 0 < max(m)
    assert seed_params(3) == seed_params(3)


def test_reproduce_rows_and_verdicts():
    gains = {"target": {"kp": 40.0, "ki": 0.0, "kd": 80.0}, "line": {"kp": 40.0, "ki": 32.0, "kd": 20.0}}
    rows = {r.id: r for r in reproduce(quick=True, seeds=1, gains=gains)}
    for t in TABLES:
        for k in ("fuzzy", "pid", "pid_tuned"):
            assert f"{t}.{k}.tracking_error_cm" in rows
        assert rows[f"{t}.fuzzy.tracking_error_cm"].ok and rows[f"{t}.pid.tracking_error_cm"].ok
        assert rows[f"{t}.energy.fuzzy_over_pid"].ours < 1
        assert rows[f"{t}.fuzzy.tracking_error_cm"].paper is not None
    assert rows["table4.pid.tracking_error_cm"].paper == pytest.approx(6.1984)
    assert {f"montecarlo.{t}.{k}.p95_cm" for t in TABLES for k in ("fuzzy", "pid_tuned")} <= set(rows)
    for rid in ("anticollision.reached_goal_fraction", "anticollision.min_clearance",
                "anticollision.goal_seeking_collides"):
        assert rows[rid].ok, rows[rid]

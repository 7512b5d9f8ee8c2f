"""Paper 3, section IV: the line and target experiments, the PID tuning, and the reproduce rows."""

import numpy as np
import pytest

from course_pkg.fuzzy import experiments as X
from course_pkg.fuzzy.reproduce import TABLES, reproduce, study, summary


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


def test_position_reading_of_the_paper_gains_winds_up_into_the_object():
    """Read as one position-to-voltage PID, K_I = 250 integrates the whole 1.8 m approach: still at
    full drive at the target, it hits the object 20 cm beyond (what main measured)."""
    r = X.run_target("case1", X.make_law("pid_position", "target"))
    assert r.collided and r.tracking_error > 0.15
    passed = np.flatnonzero(r.pose[:, 0] + 0.19 > X.TARGET_CASES["case1"]["target"])[0]
    assert r.u[passed, 0] > 6.0


@pytest.mark.parametrize("case", list(X.TARGET_CASES))
def test_paper_pid_as_speed_loops_reaches_the_target(case):
    """The paper's gains on wheel-speed loops under the outer distance law: no collision, no
    overshoot worth a centimetre, and it stops within a few millimetres."""
    r = X.run_target(case, X.make_law("pid", "target"))
    assert not r.collided and r.tracking_error < 0.01 and r.overshoot < 0.01


def test_outer_gains_follow_the_speed_loop():
    g = X.outer_gains()
    assert 1.0 < g["bandwidth"] < 5.0 and g["ko"] == pytest.approx(g["bandwidth"] / 4)
    assert X.target_speed_reference(-10.0, g) == pytest.approx(g["vmax"])
    assert X.target_speed_reference(0.01, g) == pytest.approx(-0.01 * g["ko"])
    v = X.line_speed_references(0.1, 0.0, g, 0.36)
    assert v[0] < v[1] and v.mean() == pytest.approx(g["v0"])     # left of the line: turn right


def test_line_needs_control_and_fuzzy_holds_it():
    drift = X.run_line(Zero())
    assert np.abs(drift.pose[:, 1]).max() > 0.05              # the motor mismatch makes it curve
    r = X.run_line(X.make_law("fuzzy", "line"))
    assert not r.collided and r.tracking_error < 0.01 and r.pose[-1, 0] > X.LINE["length"] - 0.05


def test_energy_fuzzy_below_position_pid():
    f = X.run_target("case2", X.make_law("fuzzy", "target"))
    p = X.run_target("case2", X.make_law("pid_position", "target"))
    assert f.energy < 0.5 * p.energy


def test_tuning_returns_the_grid_minimum_on_held_out_seeds():
    grid = {"kp": (20.0, 40.0), "ki": (0.0, 8.0), "kd": (20.0, 80.0)}
    seeds = X.TUNING_SEEDS[:1]
    best, score = X.tune_pid("target", grid, seeds)
    scores = {(kp, ki, kd): X.tuned_pid_score("target", kp, ki, kd, seeds)
              for kp in grid["kp"] for ki in grid["ki"] for kd in grid["kd"]}
    assert score == min(scores.values()) and scores[(best["kp"], best["ki"], best["kd"])] == score
    assert len(set(scores.values())) > 1                      # the grid really matters
    assert not set(X.TUNING_SEEDS) & set(range(200))           # never a reporting seed


def test_tuning_score_counts_overshoot_and_collisions():
    """The score is error + overshoot + penalty·collision + weight·energy over the runs."""
    seeds = X.TUNING_SEEDS[:1]
    runs = [X.run_job("target", X.make_law("pid_tuned", "target", kp=5.0, ki=250.0, kd=5.0), seeds[0], c)
            for c in X.TARGET_CASES]
    assert any(r.collided for r in runs) and max(r.overshoot for r in runs) > 0.05
    expect = np.mean([r.tracking_error + r.overshoot + X.COLLISION_PENALTY * r.collided
                      + X.ENERGY_WEIGHT * r.energy for r in runs])
    assert X.tuned_pid_score("target", 5.0, 250.0, 5.0, seeds) == pytest.approx(expect)


def test_bad_arguments():
    with pytest.raises(ValueError, match="case"):
        X.run_target("case9", X.make_law("fuzzy", "target"))
    with pytest.raises(ValueError, match="kind"):
        X.make_law("lqr", "target")
    with pytest.raises(ValueError, match="job"):
        X.make_law("fuzzy", "park")
    with pytest.raises(ValueError, match="pid_gains"):
        X.make_law("pid_tuned", "target")
    with pytest.raises(ValueError, match="job"):
        X.tuned_pid_score("park", 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="duration"):
        X.run_target("case1", X.make_law("fuzzy", "target"), duration=0.0)


def test_seed_params():
    assert X.seed_params(0).motor_gain_mismatch == pytest.approx(0.04)
    m = [X.seed_params(s).motor_gain_mismatch for s in range(1, 30)]
    assert all(abs(x) <= 0.05 for x in m) and min(m) < 0 < max(m)
    assert X.seed_params(3) == X.seed_params(3)


def test_study_rows_and_summary():
    gains = {"target": {"kp": 80.0, "ki": 0.0, "kd": 20.0}, "line": {"kp": 80.0, "ki": 0.0, "kd": 160.0}}
    st = study(seeds=2, gains=gains)
    assert all(len(st["montecarlo"][t][k]) == 2 for t in TABLES for k in ("fuzzy", "pid", "pid_tuned"))
    assert st["montecarlo"]["table4"]["pid"][0] == st["nominal"]["table4"]["pid"]   # seed 0 = nominal
    assert st["nominal"]["table4"]["pid_position"]["collided"]
    table = summary(st)
    assert len(table) == 12 and {"error_p95_cm", "overshoot_p95_cm", "collided", "energy_median"} <= set(table[0])
    rows = {r.id: r for r in reproduce(seeds=1, gains=gains)}
    assert rows["table4.pid.tracking_error_cm"].paper == pytest.approx(6.1984)
    assert rows["table4.pid.tracking_error_cm"].kind == "reproduction"
    assert rows["eq3.turn_rate_ratio"].ok
    for rid in ("anticollision.reached_goal_fraction", "anticollision.min_clearance",
                "anticollision.goal_seeking_collides"):
        assert rows[rid].ok, rows[rid]

"""The fuzzy chapter's simulator exercise, ``fuzzy.avoidance_voltages``: the student's controller
drives the pymunk I90 round an obstacle to a goal (section IV.C), scored on the closed loop's
metrics. The reference meets the bounds with margin on every scenario; a sign slip, a controller
that ignores the rangers and the trivial answers do not; the loop's metrics agree with pymunk's
own geometry; the whole check stays well under 8 s."""

import time

import numpy as np
import pymunk
import pytest

from course_pkg.checker import run_checks, simulate
from course_pkg.fuzzy import exercises
from course_pkg.fuzzy.anticollision import (AVOIDANCE_TIME_LIMIT, GOAL_TOLERANCE, WALL_RADIUS, AvoidanceController,
                                            avoidance_voltages, goal_seeking_rules, run_avoidance)
from course_pkg.fuzzy.robot import RobotParams

EX = {e.id: e for e in exercises.EXERCISES}["fuzzy.avoidance_voltages"]


def test_the_exercise_is_a_simulation_with_the_stated_bounds():
    bounds = {b.metric: (b.op, b.limit) for b in EX.simulation.bounds}
    assert bounds == {"final_distance_m": ("<=", GOAL_TOLERANCE), "collisions": ("<=", 0),
                      "time_s": ("<=", AVOIDANCE_TIME_LIMIT)}
    assert EX.simulation.run is run_avoidance and EX.reference is avoidance_voltages
    labels = [c.label for c in EX.cases(3)]
    assert len(labels) == 3 and labels[0].startswith("edge") and labels[-1].startswith("random")
    assert repr(EX.cases(3)[-1].args) != repr(EX.cases(4)[-1].args)          # the random scenario follows the seed


def test_the_reference_meets_every_bound_with_margin_in_under_8_s():
    t0 = time.perf_counter()
    result = run_checks(EX, lambda v, phi: avoidance_voltages(v, phi))
    elapsed = time.perf_counter() - t0
    assert result.status == "passed" and result.points == EX.points, result.message
    assert elapsed < 8.0, elapsed
    for case in EX.cases(20261213):
        m = run_avoidance(avoidance_voltages, *case.args)
        assert m["collisions"] == 0 and m["final_distance_m"] <= GOAL_TOLERANCE, case.label
        assert m["time_s"] <= 0.7 * AVOIDANCE_TIME_LIMIT, (case.label, m["time_s"])     # 30 % to spare
        assert m["min_clearance_m"] >= 0.05, (case.label, m["min_clearance_m"])          # 5 cm from the wall


def test_the_random_scenario_is_met_by_the_reference_on_many_seeds():
    for seed in range(12):
        case = EX.cases(1000 + seed)[-1]
        m = run_avoidance(avoidance_voltages, *case.args)
        assert m["collisions"] == 0 and m["final_distance_m"] <= GOAL_TOLERANCE, (seed, case.args)
        assert m["time_s"] <= 0.7 * AVOIDANCE_TIME_LIMIT and m["min_clearance_m"] >= 0.05, (seed, m["time_s"])


def test_a_sign_slip_fails():
    """u_R = V − ΔV, u_L = V + ΔV: every turn goes the wrong way."""
    def swapped(ir_voltages, goal_bearing):
        u_r, u_l = avoidance_voltages(ir_voltages, goal_bearing)
        return u_l, u_r

    result = run_checks(EX, swapped)
    assert result.status == "failed" and result.points == 0.0, result.message
    assert "collisions with a wall 1 > 0" in "\n".join(result.failures) or "time to reach the goal" in result.message


def test_a_controller_that_ignores_the_rangers_hits_the_obstacle():
    goal_only = AvoidanceController(rules=goal_seeking_rules())
    result = run_checks(EX, lambda v, phi: avoidance_voltages(v, phi, goal_only))
    assert result.status == "failed" and result.points == 0.0
    assert sum("collisions with a wall 1 > 0" in f for f in result.failures) == 3, result.failures


@pytest.mark.parametrize("answer", [lambda v, phi: (0.0, 0.0), lambda v, phi: (1.0, 1.0), lambda v, phi: (6.0, 6.0),
                                    lambda v, phi: (12.0, 12.0), lambda v, phi: v],
                         ids=["zeros", "ones", "cruise 6 V", "full 12 V", "the input"])
def test_trivial_controllers_fail(answer):
    result = run_checks(EX, answer)
    assert result.status == "failed" and result.points == 0.0, result.message


def test_an_unusable_return_value_stops_the_loop_with_a_message():
    result = run_checks(EX, lambda v, phi: v)
    text = "\n".join(result.failures)
    assert "the loop stopped at call 1: ValueError: step returned an array of shape (7,)" in text
    assert "expected (u_right, u_left)" in text
    with pytest.raises(ValueError, match="two finite voltages"):
        run_avoidance(lambda v, phi: (np.nan, 1.0), *EX.cases(1)[0].args)


def test_the_step_gets_seven_voltages_and_a_wrapped_bearing():
    seen = []

    def spy(ir_voltages, goal_bearing):
        seen.append((np.array(ir_voltages), goal_bearing))
        return avoidance_voltages(ir_voltages, goal_bearing)

    m = run_avoidance(spy, *EX.cases(1)[0].args)
    assert len(seen) == len(m["trace"]["t"]) - 1 <= 2000
    assert all(v.shape == (7,) and np.all((0 <= v) & (v <= 3)) for v, _ in seen)
    assert all(isinstance(phi, float) and -np.pi < phi <= np.pi for _, phi in seen)


def _box_wall_distance(pose, segments, params):
    """Least distance (m) from the body box at ``pose`` to the wall segments, from pymunk's own
    point queries (corners to each wall, wall ends to the box): the independent geometry."""
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.position, body.angle = (float(pose[0]), float(pose[1])), float(pose[2])
    box = pymunk.Poly.create_box(body, (params.length, params.width))
    static = pymunk.Body(body_type=pymunk.Body.STATIC)
    walls = [pymunk.Segment(static, tuple(a), tuple(b), WALL_RADIUS) for a, b in segments]
    space = pymunk.Space()
    space.add(body, box, static, *walls)
    space.step(1e-6)                                     # brings the shapes' bounding boxes up to date
    corners = [body.local_to_world(p) for p in box.get_vertices()]
    d = min(w.point_query(c).distance for w in walls for c in corners)
    d = min(d, min(box.point_query(tuple(e)).distance - WALL_RADIUS for w in segments for e in w))
    return max(d, 0.0)


def test_the_metrics_agree_with_the_trace_and_with_pymunk_geometry():
    params = RobotParams.from_model()
    case = EX.cases(5)[0]
    m = run_avoidance(avoidance_voltages, *case.args)
    trace = m["trace"]
    assert m["final_distance_m"] == pytest.approx(np.hypot(*(trace["pose"][-1, :2] - case.args[1])))
    assert m["time_s"] == pytest.approx(trace["t"][-1])
    ours = min(_box_wall_distance(p, case.args[0], params) for p in trace["pose"])
    assert m["min_clearance_m"] == pytest.approx(ours, abs=2e-3)
    goal_only = AvoidanceController(rules=goal_seeking_rules())
    hit = run_avoidance(lambda v, phi: avoidance_voltages(v, phi, goal_only), *case.args)
    assert hit["collisions"] == 1.0 and hit["final_distance_m"] > 1.0
    assert _box_wall_distance(hit["trace"]["pose"][-1], case.args[0], params) < 0.02   # it stopped at the wall


def test_simulate_returns_the_trace_for_a_plot():
    result = simulate("fuzzy.avoidance_voltages", lambda v, phi: avoidance_voltages(v, phi), 2)
    trace = result["trace"]
    assert trace["pose"].shape[1] == 3 and trace["u"].shape == (len(trace["t"]), 2)
    assert trace["obstacle"].shape[1:] == (2, 2) and trace["goal"].shape == (2,)

"""The restaurant chapter's simulator exercise, ``restaurant.dwa_command``: the student's DWA step
(Table III) drives a pymunk robot along its Dijkstra route across the floor, past a stool, and is
scored on the closed loop's metrics. The reference meets the bounds with margin on every scenario
(the random one on many seeds); an independent DWA written here passes too; a DWA that ignores the
obstacles hits the stool, one that ignores the goal never arrives, and the trivial answers fail; the
reference's rollouts agree with pymunk's motion and its choice with an independent scoring; the
loop is deterministic (the grader replays it) and the whole check stays under 8 s."""

import time

import numpy as np
import pymunk
import pytest

from course_pkg.checker import PUBLIC_SEED, run_checks, simulate
from course_pkg.planar import add_driven_body
from course_pkg.restaurant import exercises
from course_pkg.restaurant.delivery import (ARRIVAL_TOLERANCE, WALL_RADIUS, inside_turn, run_delivery,
                                            stool_segments)
from course_pkg.restaurant.dwa import dwa_evaluate
from course_pkg.restaurant.graph import route
from course_pkg.restaurant.world import load_restaurant

EX = {e.id: e for e in exercises.EXERCISES}["restaurant.dwa_command"]


# --------------------------------------------------------------------------- an independent DWA

def independent_dwa(pose, velocity, path, goal, walls, *, variant=""):
    """Table III written from the text (no package code): the dynamic window, 5 × 11 samples, the
    unicycle's arcs in the (sin, cos) form, point-to-segment distances by projection. ``variant``
    switches one idea off: "blind" (no obstacle at all), "nogoal" (no goal term), "worst" (the
    highest cost), "endonly" (clearance of the end point only)."""
    x, y, th = np.asarray(pose, dtype=float)
    v0, w0 = np.asarray(velocity, dtype=float)
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    goal = np.asarray(goal, dtype=float)
    walls = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
    dt, horizon, h = 0.1, 1.5, 0.1
    v_max, w_max, a_v, a_w = 0.22, 2.84, 2.5, 3.2
    radius, margin = 0.105, 0.05
    v0, w0 = np.clip(v0, 0.0, v_max), np.clip(w0, -w_max, w_max)
    v_lo, v_hi = max(0.0, v0 - a_v * dt), min(v_max, v0 + a_v * dt)
    w_lo, w_hi = max(-w_max, w0 - a_w * dt), min(w_max, w0 + a_w * dt)
    vv, ww = np.meshgrid(np.linspace(v_lo, v_hi, 5), np.linspace(w_lo, w_hi, 11), indexing="ij")
    v, w = vv.reshape(-1, 1), ww.reshape(-1, 1)
    t = np.arange(1, round(horizon / h) + 1) * h
    turning = np.abs(w) > 1e-9
    w_safe = np.where(turning, w, 1.0)
    px = x + np.where(turning, v / w_safe * (np.sin(th + w * t) - np.sin(th)), v * t * np.cos(th))
    py = y + np.where(turning, -v / w_safe * (np.cos(th + w * t) - np.cos(th)), v * t * np.sin(th))
    points = np.stack([px, py], axis=-1)                               # (n, m, 2)
    checked = points[:, -1:] if "endonly" in variant else points

    def distance(p, segments):                                        # p (..., 2), segments (S, 2, 2)
        a, ab = segments[:, 0], segments[:, 1] - segments[:, 0]
        q = p[..., None, :] - a
        u = np.clip((q * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
        return np.sqrt(((q - u[..., None] * ab) ** 2).sum(-1)).min(-1)

    delta = distance(checked, walls).min(axis=1) - WALL_RADIUS - radius
    end = points[:, -1]
    d_path = distance(end, np.stack([path[:-1], path[1:]], axis=1))
    d_goal = np.linalg.norm(end - goal, axis=1)
    c_obs = np.where(delta + radius <= 1.0, 252.0 * np.exp(-3.0 * np.maximum(delta, 0.0)), 0.0)
    cost = 32.0 * d_path + (0.0 if "nogoal" in variant else 24.0) * d_goal + 0.01 * c_obs
    if "blind" not in variant:
        cost = np.where(delta >= margin, cost, np.inf)
    if "worst" in variant:
        cost = np.where(np.isfinite(cost), -cost, np.inf)
    if not np.isfinite(cost).any():
        err = (np.arctan2(goal[1] - y, goal[0] - x) - th + np.pi) % (2 * np.pi) - np.pi
        return 0.0, float(np.clip(err / dt, w_lo, w_hi))
    k = int(np.argmin(cost))
    return float(v[k, 0]), float(w[k, 0])


def _variant(name):
    return lambda *args: independent_dwa(*args, variant=name)


# --------------------------------------------------------------------------- the exercise

def test_the_exercise_is_a_simulation_with_the_stated_bounds():
    bounds = {b.metric: (b.op, b.limit) for b in EX.simulation.bounds}
    assert bounds == {"final_error_m": ("<=", 0.15), "collisions": ("<=", 0), "time_s": ("<=", 75.0)}
    assert EX.simulation.run is run_delivery and EX.reference is exercises.dwa_command
    assert EX.function == "dwa_command" and EX.id == "restaurant." + EX.function
    labels = [c.label for c in EX.cases(3)]
    assert len(labels) == 3 and labels[0].startswith("edge") and labels[-1].startswith("random")
    assert repr(EX.cases(3)[-1].args) != repr(EX.cases(4)[-1].args)          # the random scenario follows the seed


def test_the_reference_meets_every_bound_with_margin_in_under_8_s():
    t0 = time.perf_counter()
    result = run_checks(EX, lambda *a: exercises.dwa_command(*a))
    elapsed = time.perf_counter() - t0
    assert result.status == "passed" and result.points == EX.points, result.message
    assert elapsed < 8.0, elapsed
    for case in EX.cases(PUBLIC_SEED):
        m = run_delivery(exercises.dwa_command, *case.args)
        assert m["collisions"] == 0 and m["final_error_m"] <= ARRIVAL_TOLERANCE + 1e-9, case.label
        assert m["time_s"] <= 0.75 * 75.0, (case.label, m["time_s"])                  # 25 % to spare
        assert m["min_clearance_m"] >= 0.045, (case.label, m["min_clearance_m"])         # its safety margin


def test_the_random_scenario_is_met_by_the_reference_and_an_independent_dwa_on_many_seeds():
    for seed in range(3):
        case = EX.cases(1000 + seed)[-1]
        for step in (exercises.dwa_command, independent_dwa):
            m = run_delivery(step, *case.args)
            assert m["collisions"] == 0 and m["final_error_m"] <= 0.15, (seed, case.args)
            assert m["time_s"] <= 60.0, (seed, step.__name__, m["time_s"])


def test_an_independent_dwa_passes_the_check():
    result = run_checks(EX, independent_dwa, watch=True)
    assert result.status == "passed" and result.points == EX.points, result.message


def test_a_dwa_that_ignores_the_obstacles_hits_the_stool_in_every_scenario():
    result = run_checks(EX, _variant("blind"))
    assert result.status == "failed" and result.points == 0.0, result.message
    assert sum("control periods touching a wall or a stool" in f for f in result.failures) == 3, result.failures
    m = run_delivery(_variant("blind"), *EX.cases(PUBLIC_SEED)[0].args)
    assert m["collisions"] >= 10 and -0.01 < m["min_clearance_m"] < 0.0    # pymunk stops it at the stool


def test_a_dwa_that_ignores_the_goal_or_picks_the_worst_rollout_never_arrives():
    result = run_checks(EX, _variant("nogoal"))
    assert result.status == "failed" and result.points == 0.0, result.message
    assert sum("final distance to the goal" in f and "time to reach the goal 90 s" in f
               for f in result.failures) == 3, result.failures
    m = run_delivery(_variant("worst"), *EX.cases(PUBLIC_SEED)[1].args, max_time=30.0)
    assert m["final_error_m"] > 3.0 and m["time_s"] == 30.0


def test_the_stool_on_the_aisle_needs_the_global_replanning():
    """DWA stops in front of a stool on its path (stepping off costs 32 per m, the progress buys 24);
    move_base's replanning then gives it a way round: the reference replans once, after 3 s."""
    m = run_delivery(exercises.dwa_command, *EX.cases(PUBLIC_SEED)[0].args)
    assert m["replans"] == 1
    path, plan = m["trace"]["route"], m["trace"]["path"]
    stool = EX.cases(PUBLIC_SEED)[0].args[3][0]
    from course_pkg.geometry import distance_to_segments
    assert distance_to_segments(stool[:2], np.stack([path[:-1], path[1:]], 1)) < 1e-9    # right on the route
    assert np.linalg.norm(plan - stool[:2], axis=1).min() >= 0.15 + 0.105 + 0.25 - 1e-6  # the detour clears it


def test_full_speed_ahead_fails():
    """(Zeros, ones, the input, a constant: tests/test_grading_scoring.py.)"""
    result = run_checks(EX, lambda *a: (0.22, 0.0))
    assert result.status == "failed" and result.points == 0.0, result.message
    assert any("control periods touching a wall or a stool" in f for f in result.failures)


def test_an_unusable_return_value_stops_the_loop_with_a_message():
    result = run_checks(EX, lambda pose, *a: pose)
    text = "\n".join(result.failures)
    assert "the loop stopped at call 1: ValueError: step returned" in text and "expected the command (v, ω)" in text
    with pytest.raises(ValueError, match="two finite numbers"):
        run_delivery(lambda *a: (np.nan, 0.0), *EX.cases(1)[0].args)
    with pytest.raises(ZeroDivisionError):                                   # the step's own error is not caught
        run_delivery(lambda *a: 1 / 0, *EX.cases(1)[0].args)


def test_the_step_gets_plain_arrays_and_a_local_goal_on_the_route():
    seen = []

    def spy(pose, velocity, path, goal, walls):
        seen.append((pose, velocity, path, goal, walls))
        return exercises.dwa_command(pose, velocity, path, goal, walls)

    case = EX.cases(1)[1]
    m = run_delivery(spy, *case.args)
    assert len(seen) == len(m["trace"]["t"]) - 1 <= 2000
    pose, velocity, path, goal, walls = seen[0]
    assert pose.shape == (3,) and velocity.tolist() == [0.0, 0.0] and path.shape[1] == 2 and goal.shape == (2,)
    rest = load_restaurant()
    assert walls.shape == (len(rest.walls) + 8, 2, 2)                      # the floor and the stool's octagon
    assert np.allclose(path, route(rest, case.args[0], case.args[1])[0])
    assert all(np.allclose(v, c) for (_, v, _, _, _), c in zip(seen[1:], m["trace"]["command"][1:]))


def test_the_loop_is_deterministic_to_the_last_bit():
    """The grader replays the recorded answers in its own loop and compares every input."""
    case = EX.cases(7)[-1]
    a, b = run_delivery(exercises.dwa_command, *case.args), run_delivery(exercises.dwa_command, *case.args)
    assert {k: v for k, v in a.items() if k != "trace"} == {k: v for k, v in b.items() if k != "trace"}
    assert np.array_equal(a["trace"]["pose"], b["trace"]["pose"])


# --------------------------------------------------------------------------- independent computations

def test_the_rollouts_are_the_pymunk_robots_motion():
    """(U) against pymunk: the driven body held at (v, ω) for the 1.5 s horizon ends where the
    reference's rollout ends (to 5 mm after 1.5 s, the pymunk drive steering every 10 ms), for the samples
    of one window."""
    ev = dwa_evaluate([2.0, 2.0, 0.3], [0.15, 0.4], [[2.0, 2.0], [4.0, 2.0]], [2.6, 2.0], None, None,
                      exercises.DWA_EXERCISE_PARAMS, 0.1)
    for k in range(0, len(ev.samples), 7):
        v, w = ev.samples[k]
        space = pymunk.Space()
        body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, 0.105))
        body.position, body.angle = (2.0, 2.0), 0.3
        body.velocity, body.angular_velocity = (v * np.cos(0.3), v * np.sin(0.3)), w       # moving already
        control = add_driven_body(space, body, pymunk.Circle(body, 0.105), 30.0, 3.0)
        for _ in range(150):
            control.velocity = (v * np.cos(body.angle), v * np.sin(body.angle))
            control.angular_velocity = w
            space.step(0.01)
        assert np.hypot(body.position.x - ev.trajectories[k, -1, 0], body.position.y - ev.trajectories[k, -1, 1]) < 5e-3
        assert body.angle == pytest.approx(ev.trajectories[k, -1, 2], abs=1e-3)


def _pymunk_clearance(points, walls):
    """Clearance (m) of robot discs at ``points`` (N, 2) from pymunk's own point queries on the wall
    segments (their surface, half thickness included)."""
    space = pymunk.Space()
    shapes = [pymunk.Segment(space.static_body, tuple(a), tuple(b), WALL_RADIUS) for a, b in walls]
    space.add(*shapes)
    space.step(1e-6)
    return np.array([min(s.point_query(tuple(p)).distance for s in shapes) for p in points]) - 0.105


def test_the_references_choice_is_the_cheapest_admissible_rollout_by_an_independent_scoring():
    """Along a reference run past the stool: the rollouts it may choose from are those pymunk finds
    0.05 m clear of every wall, and the one it chose costs the least of them by (T3) computed here."""
    case = EX.cases(PUBLIC_SEED)[1]
    m = run_delivery(exercises.dwa_command, *case.args)
    rest = load_restaurant()
    walls = np.concatenate([rest.walls, stool_segments(case.args[3])])
    path = m["trace"]["route"]
    pose, command = m["trace"]["pose"], m["trace"]["command"]
    near = np.flatnonzero(np.linalg.norm(pose[:, :2] - case.args[3][0, :2], axis=1) < 0.8)[::6]
    assert len(near) >= 4
    from course_pkg.restaurant.path import lookahead_goal
    for k in near:
        goal = lookahead_goal(path, pose[k, :2], 0.6)[0]
        ev = dwa_evaluate(pose[k], command[k], path, goal, walls, None, exercises.DWA_EXERCISE_PARAMS, 0.1)
        clear = _pymunk_clearance(ev.trajectories[..., :2].reshape(-1, 2), walls).reshape(len(ev.samples), -1).min(1)
        admissible = clear >= 0.05
        assert np.array_equal(admissible[np.abs(clear - 0.05) > 1e-6], ev.admissible[np.abs(clear - 0.05) > 1e-6])
        end = ev.trajectories[:, -1, :2]
        dense = np.vstack([np.linspace(a, b, 400) for a, b in zip(path[:-1], path[1:])])     # the path, every ≤ 1 cm
        d_path = np.linalg.norm(end[:, None] - dense[None], axis=-1).min(1)
        cost = 32 * d_path + 24 * np.linalg.norm(end - goal, axis=1) + 0.01 * np.where(
            clear + 0.105 <= 1.0, 252 * np.exp(-3 * np.maximum(clear, 0)), 0.0)
        chosen = exercises.dwa_command(pose[k], command[k], path, goal, walls)
        if admissible.any():
            best = int(np.flatnonzero((ev.samples == chosen).all(1))[0])
            assert admissible[best] and cost[best] <= cost[admissible].min() + 0.02     # d_path sampled to 1 cm


def test_stool_outlines_and_the_inside_of_a_turn():
    seg = stool_segments([[1.0, 2.0, 0.15]])
    assert seg.shape == (8, 2, 2)
    corners = seg[:, 0]
    assert np.allclose(np.linalg.norm(corners - [1.0, 2.0], axis=1) + WALL_RADIUS, 0.15)
    assert stool_segments(np.empty((0, 3))).shape == (0, 2, 2)
    with pytest.raises(ValueError, match="radius"):
        stool_segments([[1.0, 2.0, 0.02]])
    p = inside_turn("table 1", "kitchen", 3, 0.5)              # the 90° turn at circle point 6 (5.6, 4.34)
    assert np.allclose(p, [5.6 - 0.5 / np.sqrt(2), 4.34 - 0.5 / np.sqrt(2)])
    with pytest.raises(ValueError, match="straight"):
        inside_turn("table 1", "kitchen", 2, 0.5)


def test_simulate_returns_the_trace_for_a_plot():
    result = simulate("restaurant.dwa_command", independent_dwa, 2)
    trace = result["trace"]
    assert trace["pose"].shape == (len(trace["t"]), 3) and trace["command"].shape == (len(trace["t"]), 2)
    assert trace["walls"].shape[1:] == (2, 2) and trace["route"].shape[1] == 2
    assert result["final_error_m"] <= 0.15 and result["collisions"] == 0

"""Section IV.1, Table III: the Dynamic Window Approach local planner (course_pkg.restaurant.dwa)."""

import time

import numpy as np
import pymunk
import pytest
from scipy.sparse.csgraph import dijkstra

from course_pkg.restaurant import dwa as D
from course_pkg.restaurant.world import load_restaurant

P = D.DWAParams.from_model()
W = load_restaurant()
CORRIDOR = np.array([[[-1.0, -0.6], [10.0, -0.6]], [[-1.0, 0.6], [10.0, 0.6]]])
STRAIGHT = np.array([[0.0, 0.0], [9.0, 0.0]])
BLOCKER = np.array([[4.2, 1.82]])         # a robot standing on the first leg of the route to table 2


def route(start: str, goal: str) -> np.ndarray:
    """The global path (Dijkstra over the circle points, metric weights): start point, circle
    points, goal point."""
    s_at, s_via = W.standby if start == "standby" else W.task_points[start]
    g_at, g_via = W.task_points[goal]
    _, pred = dijkstra(W.metric_weights(), indices=s_via, return_predecessors=True)
    nodes = [g_via]
    while nodes[-1] != s_via:
        nodes.append(pred[nodes[-1]])
    return np.vstack([s_at, W.circle_points[nodes[::-1]], g_at])


PATH_T2 = route("standby", "table 2")
START = np.array([*W.standby[0], 0.0])


def wall_hits(points, radius):
    """Independent of dwa.py: pymunk's own distance query against the restaurant's 5 cm walls."""
    space = W.build_space()
    filt = pymunk.ShapeFilter()
    return [tuple(p) for p in np.asarray(points)[:, :2] if space.point_query_nearest(tuple(p), radius, filt)]


def euler_rollout(pose, v, w, T, n=3000):
    x, y, th = pose
    out = []
    h = T / n
    for _ in range(n):
        x, y, th = x + v * np.cos(th) * h, y + v * np.sin(th) * h, th + w * h
        out.append((x, y, th))
    return np.array(out)


@pytest.fixture(scope="module")
def run_a():
    return D.follow_path(START, PATH_T2, W.walls, params=P, max_time=120)


@pytest.fixture(scope="module")
def runs_b():
    start = np.array([*W.standby[0], np.pi / 2])
    blind = D.follow_path(start, PATH_T2, W.walls, params=P, max_time=120)
    alone = D.follow_path(start, PATH_T2, W.walls, BLOCKER, params=P, max_time=40)
    replanned = D.follow_path(start, PATH_T2, W.walls, BLOCKER, params=P, max_time=120, replan=True)
    return blind, alone, replanned


# --- the dynamic window, the rollouts, the cost --------------------------------------------------

def test_route_is_the_shortest_circle_route():
    # standby (via circle 2) → 3 → 6 → 7 → table 2: through the east doorway of the dining wall
    assert np.allclose(PATH_T2, [[4.2, 0.7], [4.2, 2.66], [5.6, 2.66], [5.6, 4.34], [4.2, 4.34], [4.2, 4.9]])


@pytest.mark.parametrize("vel, params, dt, expected", [
    ((0.1, 0.5), D.DWAParams(accel=0.5, turn_accel=1.0), 0.1, (0.05, 0.15, 0.4, 0.6)),
    ((0.0, 0.0), D.DWAParams(accel=0.5, turn_accel=1.0), 0.2, (0.0, 0.1, -0.2, 0.2)),
    ((0.21, 2.8), D.DWAParams(), 0.1, (0.0, 0.22, 2.48, 2.84)),      # TB3: 0.25 m/s, 0.32 rad/s per period
    ((0.05, -2.84), D.DWAParams(min_speed=-0.1), 0.1, (-0.1, 0.22, -2.84, -2.52)),
])
def test_dynamic_window_respects_accelerations_and_limits(vel, params, dt, expected):
    win = D.dynamic_window(vel, params, dt)
    assert win == pytest.approx(expected, abs=1e-12)
    ev = D.dwa_evaluate([0, 0, 0], vel, STRAIGHT, [1, 0], params=params, dt=dt)
    s = ev.samples
    assert len(s) == params.vx_samples * params.vth_samples
    assert s[:, 0].min() == pytest.approx(win[0]) and s[:, 0].max() == pytest.approx(win[1])
    assert s[:, 1].min() == pytest.approx(win[2]) and s[:, 1].max() == pytest.approx(win[3])
    assert np.all(np.abs(s[:, 0] - vel[0]) <= params.accel * dt + 1e-12)
    assert np.all(np.abs(s[:, 1] - vel[1]) <= params.turn_accel * dt + 1e-12)
    assert np.all((params.min_speed - 1e-12 <= s[:, 0]) & (s[:, 0] <= params.max_speed + 1e-12))
    assert np.all(np.abs(s[:, 1]) <= params.max_turn_rate + 1e-12)


@pytest.mark.parametrize("v, w", [(0.22, 0.0), (0.2, 1.3), (0.1, -2.84), (0.0, 2.0)])
def test_rollout_is_the_exact_unicycle(v, w):
    pose = np.array([1.0, -2.0, 0.7])
    tr = D.rollout(pose, [[v, w]], 1.5, 15)
    assert tr.shape == (1, 15, 3)
    ref = euler_rollout(pose, v, w, 1.5, 15000)[999::1000]
    assert np.allclose(tr[0], ref, atol=2e-5)
    assert np.allclose(np.linalg.norm(tr[0, :, :2] - pose[:2], axis=1)[-1],
                       abs(v / w * 2 * np.sin(w * 1.5 / 2)) if w else v * 1.5)


def test_distance_to_segments_hand_cases():
    seg = [[[0.0, 0.0], [2.0, 0.0]], [[5.0, 5.0], [5.0, 5.0]]]     # a segment and a degenerate one
    pts = [[1.0, 1.0], [-3.0, 4.0], [3.0, 0.0], [5.0, 6.5], [1.5, -0.25]]
    assert D.distance_to_segments(pts, seg) == pytest.approx([1.0, 5.0, 1.0, 1.5, 0.25], abs=1e-12)
    assert D.distance_to_segments(np.zeros((3, 4, 2)), seg).shape == (3, 4)


def test_cost_is_table3_with_ros_units():
    # one sample: the window collapses onto v0 = 0.2, ω0 = 0; end point (0.3, 0)
    params = D.DWAParams(vx_samples=1, vth_samples=1, accel=1e-9, turn_accel=1e-9)
    wall = [[[-5.0, -1.0], [5.0, -1.0]]]
    ev = D.dwa_evaluate([0, 0, 0], [0.2, 0.0], [[0, 0.1], [5, 0.1]], [1.0, 0.1], wall, params=params)
    assert ev.trajectories[0, -1, :2] == pytest.approx([0.3, 0.0], abs=1e-6)
    delta = 1.0 - 0.025 - 0.105                           # parallel wall: the clearance all along
    assert ev.clearance[0] == pytest.approx(delta, abs=1e-9)
    expected = 32 * 0.1 + 24 * np.hypot(0.7, 0.1) + 0.01 * 252 * np.exp(-3.0 * delta)
    assert ev.cost[0] == pytest.approx(expected, rel=1e-6)
    assert (ev.path_cost[0], ev.goal_cost[0]) == pytest.approx((3.2, 24 * np.hypot(0.7, 0.1)), rel=1e-6)
    # beyond the inflation radius (1 m from the centre) the obstacle costs nothing
    far = D.dwa_evaluate([0, 0, 0], [0.2, 0.0], [[0, 0.1], [5, 0.1]], [1.0, 0.1],
                         [[[-5.0, -1.2], [5.0, -1.2]]], params=params)
    assert far.obstacle_cost[0] == 0.0 and np.isfinite(far.cost[0])


def test_straight_free_corridor_full_speed_straight_on():
    for v0 in ((0.22, 0.0), (0.0, 0.0), (0.15, 0.2)):
        v, w = D.dwa_command([0, 0, 0], v0, STRAIGHT, [0.8, 0.0], CORRIDOR, params=P)
        assert v >= 0.21, v0
        assert abs(w) <= 0.05 if v0[1] == 0 else abs(w) < abs(v0[1]), v0


@pytest.mark.parametrize("blocker", ["robot", "wall"])
def test_obstacle_dead_ahead_makes_it_slow_or_turn(blocker):
    others = [[0.5, 0.0]] if blocker == "robot" else None
    walls = CORRIDOR if blocker == "robot" else np.vstack([CORRIDOR, [[[0.4, -0.6], [0.4, 0.6]]]])
    free = D.dwa_evaluate([0, 0, 0], [0.22, 0.0], STRAIGHT, [0.8, 0.0], CORRIDOR, params=P)
    ev = D.dwa_evaluate([0, 0, 0], [0.22, 0.0], STRAIGHT, [0.8, 0.0], walls, others, P, 0.1)
    straight_fast = np.flatnonzero((ev.samples[:, 0] == ev.samples[:, 0].max()) & (np.abs(ev.samples[:, 1]) < 1e-12))
    assert free.admissible[straight_fast].all() and not ev.admissible[straight_fast].any()
    v, w = ev.command
    assert v < 0.2 or abs(w) > 0.1
    # and the command it keeps does not reach the obstacle
    assert ev.clearance[ev.best] >= P.safety_margin


@pytest.mark.parametrize("side", [1, -1])
def test_facing_away_from_the_path_it_turns_in_place_toward_it(side):
    # path and goal 90° to the left (right); every turn in place scores the same (T3), the tie
    # goes to the end heading nearest the goal
    path = [[0.0, 0.0], [0.0, side * 3.0]]
    v, w = D.dwa_command([0, 0, 0], [0.0, 0.0], path, [0.0, side * 0.8], CORRIDOR * 5, params=P)
    assert v == 0.0 and w == pytest.approx(side * 0.32)
    # already facing the goal but stopped: no spinning
    v, w = D.dwa_command([0, 0, side * np.pi / 2], [0.0, 0.0], path, [0.0, side * 0.8], CORRIDOR * 5, params=P)
    assert v > 0.2 and abs(w) < 1e-12


def test_no_admissible_sample_stops_and_turns_toward_the_goal():
    # 3 cm from a wall (inside the 5 cm margin): every rollout starts too close
    wall = [[[-2.0, 0.16], [2.0, 0.16]]]
    for goal, sign in (([0.0, 1.0], 1), ([0.0, -1.0], -1)):
        ev = D.dwa_evaluate([0, 0, 0], [0.0, 0.0], [[0, 0], [0, 1]], goal, wall, params=P)
        assert not ev.admissible.any() and ev.best == -1
        v, w = ev.command
        assert v == 0.0 and np.sign(w) == sign and abs(w) == pytest.approx(0.32)   # 3.2 rad/s² · 0.1 s


def test_returned_commands_never_collide():
    rng = np.random.default_rng(7)
    space = W.build_space()
    filt = pymunk.ShapeFilter()
    checked = 0
    while checked < 60:
        xy = rng.uniform([0.3, 0.3], [8.1, 6.7])
        others = rng.uniform(xy - 0.8, xy + 0.8, size=(rng.integers(0, 4), 2))
        if D.clearance(xy, W.walls, others) < P.safety_margin + 0.02:
            continue
        pose = np.array([*xy, rng.uniform(-np.pi, np.pi)])
        vel = np.array([rng.uniform(0, P.max_speed), rng.uniform(-P.max_turn_rate, P.max_turn_rate)])
        goal = xy + rng.normal(size=2)
        ev = D.dwa_evaluate(pose, vel, np.vstack([xy, goal]), goal, W.walls, others, params=P)
        assert ev.best >= 0                                   # stopping at once is always in the window
        v, w = ev.command
        fine = euler_rollout(pose, v, w, P.sim_time, 1500)
        assert not [p for p in fine if space.point_query_nearest(tuple(p[:2]), P.robot_radius, filt)]
        if len(others):
            d = np.linalg.norm(fine[:, None, :2] - others[None], axis=-1)
            assert d.min() > 2 * P.robot_radius
        assert D.clearance(ev.trajectories[ev.best, :, :2], W.walls, others).min() >= P.safety_margin
        checked += 1


def test_one_command_is_fast():
    walls = np.vstack([W.walls, [[[x, 1.0], [x, 2.0]] for x in (1.0, 2.0, 3.0, 4.0)]])    # 15 segments
    assert len(walls) == 15 and P.vx_samples * P.vth_samples >= 400 and P.n_steps == 15
    args = ([4.2, 1.05, 1.5], [0.2, 0.1], PATH_T2, [4.2, 1.61], walls, [[4.2, 1.82], [4.9, 2.1]], P, 0.1)
    D.dwa_command(*args)
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        D.dwa_command(*args)
        times.append(time.perf_counter() - t0)
    assert np.median(times) < 0.025       # ~2 ms measured; 25 ms only guards against a Python loop


# --- following a path ----------------------------------------------------------------------------

def test_a_standby_to_table2_reaches_without_touching_a_wall(run_a):
    r = run_a
    assert r.reached and r.t_reach < 60.0                  # 10.0 m of path at 0.22 m/s is 45 s
    assert np.linalg.norm(r.pose[-1, :2] - PATH_T2[-1]) <= 0.1
    assert r.min_clearance >= P.safety_margin - 1e-3 and r.fallbacks == 0
    assert not wall_hits(r.pose, P.robot_radius)
    # the executed velocities stay in every period's dynamic window
    dv = np.abs(np.diff(r.v, axis=0))
    assert np.all(dv[:, 0] <= P.accel * 0.1 + 1e-9) and np.all(dv[:, 1] <= P.turn_accel * 0.1 + 1e-9)
    assert np.all(np.abs(r.v[:, 0]) <= P.max_speed + 1e-12) and np.all(np.abs(r.v[:, 1]) <= P.max_turn_rate + 1e-12)
    # it followed the route: every pose is within 0.5 m of the path
    assert D.distance_to_segments(r.pose[:, :2], np.stack([PATH_T2[:-1], PATH_T2[1:]], 1)).max() < 0.5
    # and min_clearance is what the poses say
    assert r.min_clearance <= D.clearance(r.pose[:, :2], W.walls).min() + 1e-12


def test_hairpin_round_a_wall_end_keeps_the_margin():
    # a path 0.2 m either side of a 2 m wall, round its end: 0.07 m of clearance on the path
    # itself, so cutting the corner toward the lookahead goal touches the wall
    wall = np.array([[[0.0, 0.0], [0.0, 2.0]]])
    path = np.array([[-0.2, 0.0], [-0.2, 2.2], [0.2, 2.2], [0.2, 0.0]])
    r = D.follow_path([-0.2, 0.0, np.pi / 2], path, wall, params=P, max_time=60)
    assert r.reached and r.min_clearance >= P.safety_margin - 1e-3
    blind = D.follow_path([-0.2, 0.0, np.pi / 2], path, None, params=P, max_time=60)
    assert blind.reached and D.clearance(blind.pose[:, :2], wall).min() < 0


def test_b_pure_path_following_would_hit_the_robot(runs_b):
    blind, _, _ = runs_b
    assert blind.reached                                 # it does not know the robot is there …
    assert D.clearance(blind.pose[:, :2], others=BLOCKER).min() < 0     # … and drives through it


def test_b_dwa_alone_stops_in_front_without_touching(runs_b):
    # the known DWA local minimum (the path term outweighs the goal term): it waits, it never hits
    _, alone, _ = runs_b
    assert not alone.reached
    assert alone.min_clearance >= P.safety_margin - 1e-3
    assert alone.pose[-1, 1] < BLOCKER[0, 1] - 2 * P.robot_radius
    assert np.abs(alone.v[-20:]).max() < 1e-9               # standing still, not spinning


def test_b_dwa_with_replanned_path_drives_around(runs_b):
    _, _, r = runs_b
    assert r.reached and r.t_reach < 60.0
    assert r.min_clearance > 0 and r.fallbacks == 0
    assert D.clearance(r.pose[:, :2], others=BLOCKER).min() > 0.1
    assert not wall_hits(r.pose, P.robot_radius)
    assert r.path.shape[0] > len(PATH_T2)                   # the detour's arc is in the followed path


def test_detour_goes_around_on_the_free_side():
    path = [[0.0, 0.0], [4.0, 0.0]]
    other = [[2.0, 0.05]]                                   # just above the path: pass below it
    big_r = 0.105 + 0.105 + 0.25
    d = D.detour_path(path, other)
    assert np.linalg.norm(d - other[0], axis=1).min() >= big_r - 1e-9
    assert np.allclose(d[0], path[0]) and np.allclose(d[-1], path[1])
    assert d[:, 1].min() < -0.3
    wall = [[[1.0, -0.5], [3.0, -0.5]]]                     # a wall below: pass above instead
    d2 = D.detour_path(path, other, walls=wall)
    assert d2[:, 1].max() > 0.4 and d2[:, 1].min() > -0.1
    assert np.allclose(D.detour_path(path, [[2.0, 3.0]]), D.path_point(path, np.linspace(0, 4, 81)))


def test_lookahead_goal_advances_along_the_path():
    g, s = D.lookahead_goal(PATH_T2, [4.27, 2.1], 0.56)
    assert s == pytest.approx(1.4) and g == pytest.approx([4.2, 2.66])
    g, s = D.lookahead_goal(PATH_T2, [4.27, 2.1], 0.56, s_min=2.1)         # progress never runs back
    assert s == pytest.approx(2.1) and g == pytest.approx([4.9, 2.66])
    g, _ = D.lookahead_goal(PATH_T2, PATH_T2[-1], 0.8)
    assert g == pytest.approx(PATH_T2[-1])


# --- bad input -----------------------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("max_speed", 0.0), ("max_turn_rate", -1.0), ("accel", float("nan")), ("turn_accel", 0.0),
    ("sim_time", 0.0), ("sim_step", -0.1), ("vx_samples", 0), ("vth_samples", 2.5),
    ("path_distance_bias", -1.0), ("goal_distance_bias", "24"), ("occdist_scale", -0.01),
    ("robot_radius", 0.0), ("safety_margin", -0.01), ("inflation_radius", 0.0),
    ("cost_scaling_factor", -3.0), ("min_speed", 0.3),
])
def test_bad_params_name_the_argument(field, value):
    with pytest.raises(ValueError, match=field):
        D.DWAParams(**{field: value})


def test_sim_step_longer_than_sim_time_is_refused():
    with pytest.raises(ValueError, match="sim_step"):
        D.DWAParams(sim_time=0.5, sim_step=1.0)


GOOD = dict(pose=[0, 0, 0], velocity=[0.1, 0.0], path=STRAIGHT, goal=[1.0, 0.0], walls=CORRIDOR,
            others=[[3.0, 0.0]], params=P, dt=0.1, others_radius=0.105, wall_radius=0.025)


@pytest.mark.parametrize("name, value", [
    ("pose", [0, 0]), ("pose", [0, np.nan, 0]), ("velocity", [0.1]), ("velocity", "fast"),
    ("path", np.zeros((3, 3))), ("path", np.zeros((0, 2))), ("goal", [1, 2, 3]),
    ("walls", np.zeros((2, 2))), ("others", [[1, 2, 3]]), ("others_radius", -0.1), ("dt", 0.0),
    ("wall_radius", -0.01), ("params", {"max_speed": 0.22}),
])
def test_bad_command_input_names_the_argument(name, value):
    with pytest.raises(ValueError, match=name):
        D.dwa_command(**{**GOOD, name: value})
    with pytest.raises(ValueError, match=name):
        D.dwa_evaluate(**{**GOOD, name: value})


@pytest.mark.parametrize("name, value", [
    ("start_pose", [0, 0]), ("path", [[0, 0, 0]]), ("max_time", 0.0), ("lookahead", -1.0),
    ("goal_tolerance", 0.0), ("dt", -0.1), ("start_velocity", [0.0]), ("walls", [[0, 1]]),
])
def test_bad_follow_input_names_the_argument(name, value):
    kw = dict(start_pose=[0, 0, 0], path=STRAIGHT, walls=CORRIDOR, max_time=1.0)
    with pytest.raises(ValueError, match=name):
        D.follow_path(**{**kw, name: value})


def test_empty_obstacles_are_accepted():
    for walls, others in ((None, None), (np.zeros((0, 2, 2)), np.zeros((0, 2))), ([], [])):
        v, w = D.dwa_command([0, 0, 0], [0.22, 0.0], STRAIGHT, [0.8, 0.0], walls, others, params=P)
        assert v == pytest.approx(0.22) and abs(w) < 1e-12


def test_others_radius_defaults_to_the_robots_own():
    args = ([0, 0, 0], [0.2, 0.0], STRAIGHT, [0.8, 0.0], None, [[0.6, 0.3]], P, 0.1)
    same = D.dwa_evaluate(*args)
    explicit = D.dwa_evaluate(*args, others_radius=P.robot_radius)
    big = D.dwa_evaluate(*args, others_radius=0.3)
    assert np.array_equal(same.clearance, explicit.clearance)
    assert np.allclose(same.clearance - big.clearance, 0.3 - P.robot_radius)
    assert same.admissible.sum() > big.admissible.sum()

"""Exercises of the restaurant chapter (notebook ``restaurant``): the global planner's Dijkstra
(Table II) and the path it reads back, the KLD sample size of the adaptive localization (Table I,
line 16), one round of the Boss node's market (section IV.2, Fig. 7), the score of one DWA
trajectory (Table III) and the action protocol's goal states (section IV.2, actionlib), each checked
against the package's reference on edge cases first, then seeded random inputs; and one simulator
exercise, the whole DWA step (Table III), driving a robot across the floor in pymunk
(:func:`~course_pkg.restaurant.delivery.run_delivery`), scored on where it got to.

The student writes plain functions of arrays. Two references are thin wrappers:
:func:`dijkstra_distances` keeps the distances of :func:`~course_pkg.restaurant.graph.dijkstra`
(not its ``previous``), and :func:`auction_winners` builds the package's
:class:`~course_pkg.restaurant.allocation.Task` objects from a cost matrix and a priority vector and
runs :func:`~course_pkg.restaurant.allocation.auction` on them.
"""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.geometry import distance_to_segments
from course_pkg.restaurant import dwa as _dwa
from course_pkg.restaurant.actions import EVENTS, TRANSITIONS, GoalState, next_state
from course_pkg.restaurant.allocation import PRIORITY, Task, auction
from course_pkg.restaurant.delivery import CONTROL_PERIOD, run_delivery
from course_pkg.restaurant.dwa import DWAParams, inflation_cost, rollout
from course_pkg.restaurant.graph import dijkstra, route, shortest_path
from course_pkg.restaurant.kld import kld_sample_size
from course_pkg.restaurant.path import clearance
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import as_float_array

#: Rank → kind of task (the inverse of :data:`~course_pkg.restaurant.allocation.PRIORITY`).
KINDS = {rank: kind for kind, rank in PRIORITY.items()}


def dijkstra_distances(weights, source):
    """Reference: Table II, the distances (V,) from ``source`` over the graph ``weights`` (V, V)
    (``weights[u, v] > 0`` the length of edge u → v, 0 = no edge), ∞ where unreachable:
    ``dijkstra(weights, source)[0]``."""
    return dijkstra(weights, source)[0]


def auction_winners(costs, priorities):
    """Reference: one round of the market of section IV.2 in plain arrays.

    ``costs`` (R, T): the bid (m) of each of R free robots for each of T waiting tasks (finite);
    ``priorities`` (T,): each task's rank, 0 reception, 1 meal delivery, 2 plate retrieval (lower is
    served first; equal ranks first in, first out, i.e. by task index). Returns the winning robot of
    each task (T,) int, −1 for a task left unsold because the robots ran out.

    Wraps :func:`~course_pkg.restaurant.allocation.auction`: task j becomes ``Task("task j",
    KINDS[priorities[j]], order=j)`` and robot r bids ``costs[r, j]``; the auction offers the tasks in
    queue order, each to the robots still free, the lowest bid winning (ties: the lower robot index).
    """
    c = as_float_array("costs", costs)
    if c.ndim != 2:
        raise ValueError(f"costs must be an (R, T) matrix, got shape {c.shape}")
    n_robots, n_tasks = c.shape
    p = as_float_array("priorities", priorities, (n_tasks,))
    bad = ~np.isin(p, list(KINDS))
    if np.any(bad):
        raise ValueError(f"priorities must be 0 (reception), 1 (meal delivery) or 2 (plate retrieval), "
                         f"got {p[bad][0]:g}")
    tasks = [Task(f"task {j}", KINDS[int(p[j])], "", "", order=j) for j in range(n_tasks)]
    winners = np.full(n_tasks, -1, dtype=int)
    for task, robot, _ in auction(tasks, range(n_robots), lambda r, t: c[r, t.order]):
        winners[task.order] = robot
    return winners


def dwa_score(trajectory, path, goal, walls):
    """Reference: Table III's cost (T3) of one DWA rollout, ROS's default weights
    (:class:`~course_pkg.restaurant.dwa.DWAParams`: 32, 24, 0.01; robot radius 0.105 m, walls of
    half thickness 0.025 m, safety margin 0.05 m, inflation radius 1.0 m, scaling 3.0 1/m).

    ``trajectory`` (m, 3) [x, y, θ] (or (m, 2)), the rollout's points after the start (m, rad);
    ``path`` (P, 2) the global path (a polyline, m); ``goal`` (2,) the local goal (m); ``walls``
    (S, 2, 2) segments (m), S may be 0. With δ the smallest clearance of the robot disc along the
    trajectory (:func:`~course_pkg.restaurant.path.clearance`), ``inf`` when δ < safety margin (the
    rollout is discarded), else

        32 · d_path(end) + 24 · |end − goal| + 0.01 · c_obs(δ),   c_obs (C): 252 e^(−3 δ) while
        δ + 0.105 ≤ 1.0, else 0;

    d_path the distance of the last point to the nearest segment of ``path``. The same numbers as
    :func:`~course_pkg.restaurant.dwa.dwa_evaluate`'s ``cost`` for each of its rollouts.
    """
    params = DWAParams()
    traj = as_float_array("trajectory", trajectory)
    if traj.ndim != 2 or traj.shape[1] not in (2, 3) or len(traj) == 0:
        raise ValueError(f"trajectory must have shape (m, 3) or (m, 2) with m >= 1, got {traj.shape}")
    p = as_float_array("path", path, (None, 2))
    if len(p) == 0:
        raise ValueError("path must hold at least one point")
    g = as_float_array("goal", goal, (2,))
    w = as_float_array("walls", walls)
    w = np.empty((0, 2, 2)) if w.size == 0 and w.ndim >= 1 else as_float_array("walls", w, (None, 2, 2))
    delta = float(np.min(clearance(traj[:, :2], w, robot_radius=params.robot_radius)))
    if delta < params.safety_margin:
        return float("inf")
    end = traj[-1, :2]
    segments = np.stack([p[:-1], p[1:]], axis=1) if len(p) > 1 else np.stack([p, p], axis=1)
    d_path = float(distance_to_segments(end, segments))
    d_goal = float(np.linalg.norm(end - g))
    c_obs = float(inflation_cost(delta, params))
    return (params.path_distance_bias * d_path + params.goal_distance_bias * d_goal
            + params.occdist_scale * c_obs)


def action_transition(state, event):
    """Reference: actionlib's server goal state after ``event`` in ``state`` (names as strings,
    e.g. ``action_transition("PENDING", "accept") == "ACTIVE"``): :func:`~course_pkg.restaurant.
    actions.next_state`; ValueError for an unknown state or event or an illegal transition."""
    if not isinstance(state, str):
        raise ValueError(f"state must be a state's name (a str), got {state!r}")
    return next_state(state, event).name


#: The local planner of the simulator exercise: the chapter's :class:`~course_pkg.restaurant.dwa.
#: DWAParams` (a Turtlebot3 Burger, ROS's biases) on a coarser grid of the window, 5 speeds × 11 turn
#: rates (ROS's dwa_local_planner samples 3 × 20 by default), so that one check stays within seconds.
DWA_EXERCISE_PARAMS = DWAParams(vx_samples=5, vth_samples=11)


def dwa_command(pose, velocity, path, goal, walls):
    """Reference: one control period (T = 0.1 s) of Table III's local planner, the command (v, ω)
    (m/s, rad/s) for ``pose`` (3,) [x, y, θ] (m, rad), the current ``velocity`` (2,) [v₀, ω₀], the
    global ``path`` (P, 2), the local ``goal`` (2,) and the obstacles ``walls`` (S, 2, 2) (segments of
    half thickness 0.025 m), with :data:`DWA_EXERCISE_PARAMS`:

    1. the dynamic window v ∈ [max(0, v₀ − 2.5 T), min(0.22, v₀ + 2.5 T)],
       ω ∈ [max(−2.84, ω₀ − 3.2 T), min(2.84, ω₀ + 3.2 T)] (v₀, ω₀ first clipped into the limits),
       5 × 11 samples, end points included;
    2. each sample held for 1.5 s, the unicycle's exact arcs at t = 0.1, 0.2, …, 1.5 s;
    3. a rollout whose robot disc (radius 0.105 m) comes within 0.05 m of a wall is discarded; the
       others cost (T3) 32 d_path + 24 d_goal + 0.01 c_obs, as :func:`dwa_score`; the cheapest wins
       (ties: the end heading nearest the goal's bearing, then the smallest |ω|, then the largest v);
    4. none admissible: (0, ω), turning in place toward the goal, ω = clip(Δθ / T) into the window.

    :func:`~course_pkg.restaurant.dwa.dwa_command` with those parameters."""
    return _dwa.dwa_command(pose, velocity, path, goal, walls, None, DWA_EXERCISE_PARAMS, CONTROL_PERIOD)


# --------------------------------------------------------------------------- case helpers

def _geometric_graph(rng, n: int, k: int) -> np.ndarray:
    """(n, n) weights: n random points in a 10 m square, each joined both ways to its k nearest
    neighbours, weighted by their distance (m)."""
    p = rng.uniform(0.0, 10.0, (n, 2))
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    w = np.zeros((n, n))
    for i in range(n):
        nn = np.argsort(d[i])[1:k + 1]
        w[i, nn] = d[i, nn]
        w[nn, i] = d[i, nn]
    return w


def _directed(rng, w: np.ndarray, drop: float) -> np.ndarray:
    """``w`` with each directed edge u → v removed with probability ``drop``."""
    return np.where(rng.random(w.shape) < drop, 0.0, w)


def _floor():
    r = load_restaurant()
    return r, r.adjacency_matrix().astype(float), r.metric_weights()


# --------------------------------------------------------------------------- cases

def _dijkstra_cases(rng):
    _, unit, metric = _floor()
    isolated = np.zeros((9, 9))
    isolated[:8, :8] = unit
    detour = np.zeros((4, 4))
    for u, v, length in [(0, 3, 10.0), (0, 2, 1.0), (2, 1, 1.0), (1, 3, 1.0)]:
        detour[u, v] = detour[v, u] = length
    one_way = np.zeros((3, 3))
    one_way[0, 1], one_way[1, 2], one_way[2, 0] = 2.0, 3.0, 1.0
    no_edge = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    loop = np.array([[0.0, 1.5, 0.0], [2.5, 3.0, 0.5], [0.0, 4.0, 0.0]])
    cases = [
        Case((unit, 0), "edge: the floor's eq. (1), unit weights, from circle point 0: hop counts "
                        "[0, 1, 2, 3, 4, 2, 4, 3]"),
        Case((metric, 2), "edge: the floor's metric graph (m) from circle point 2, the standby point's"),
        Case((metric, 6), "edge: the floor's metric graph from circle point 6, the dining room's east end"),
        Case((detour, 0), "edge: a long direct edge 0-3 (10) and a detour 0-2-1-3 (1 + 1 + 1): dist[3] = 3; "
                          "a distance is final when its vertex leaves the queue, not when it is first reached"),
        Case((isolated, 0), "edge: the floor plus a 9th vertex with no edge: its distance is inf"),
        Case((one_way, 1), "edge: directed, weights[u, v] is the edge u → v only (a one-way cycle 0 → 1 → 2 → 0, "
                           "lengths 2, 3, 1): from 1, [4, 0, 3] (the transpose gives [2, 0, 3])"),
        Case((np.zeros((1, 1)), 0), "edge: a single vertex: [0]"),
        Case((no_edge, 0), "edge: 0 means no edge: weights[0, 1] = 0 is not a free ride, 0 → 2 → 1 costs 5 + 1"),
        Case((np.zeros((3, 3)), 1), "edge: no edge at all: [inf, 0, inf]"),
        Case((loop, 0), "edge: a self-loop weights[1, 1] = 3 and unequal lengths each way change nothing"),
        Case((np.ones((2, 3)), 0), "bad input: a (2, 3) weights matrix must raise ValueError"),
        Case((np.ones(4), 0), "bad input: 1-D weights must raise ValueError"),
        Case((np.zeros((0, 0)), 0), "bad input: an empty graph must raise ValueError"),
        Case((np.array([[0.0, -1.0], [1.0, 0.0]]), 0), "bad input: a negative weight must raise ValueError"),
        Case((np.array([[0.0, np.nan], [1.0, 0.0]]), 0), "bad input: a NaN weight must raise ValueError"),
        Case((np.array([[0.0, np.inf], [1.0, 0.0]]), 0),
             "bad input: an infinite weight must raise ValueError (0, not inf, means no edge)"),
        Case((unit, 8), "bad input: source 8 on 8 vertices must raise ValueError"),
        Case((unit, -1), "bad input: source -1 must raise ValueError (not the last vertex)"),
        Case((unit, 1.5), "bad input: source 1.5 is not a vertex index, must raise ValueError"),
    ]
    for _ in range(4):
        n = int(rng.integers(5, 31))
        cases.append(Case((_geometric_graph(rng, n, int(rng.integers(2, 5))), int(rng.integers(n))),
                          "random geometric graph (each vertex joined to its nearest neighbours, lengths in m)"))
    for _ in range(2):
        n = int(rng.integers(5, 31))
        w = _directed(rng, _geometric_graph(rng, n, int(rng.integers(2, 5))), 0.35)
        cases.append(Case((w, int(rng.integers(n))), "random directed geometric graph, some vertices unreachable"))
    n = int(rng.integers(4, 12))
    w = np.where(rng.random((n, n)) < 0.4, rng.integers(1, 4, (n, n)), 0).astype(float)
    cases.append(Case((w, int(rng.integers(n))), "random directed graph with integer lengths 1-3 (ties)"))
    return cases


def _shortest_path_cases(rng):
    _, unit, metric = _floor()
    unit_prev = dijkstra(unit, 0)[1]             # [-1, 0, 1, 2, 3, 1, 3, 5]
    metric_prev = dijkstra(metric, 2)[1]         # [1, 2, -1, 2, 3, 1, 3, 6]
    one_way = np.zeros((3, 3))
    one_way[0, 1], one_way[1, 2] = 1.0, 1.0
    cases = [
        Case((unit_prev, 6), "edge: the floor's eq. (1) from circle point 0, to circle point 6: [0, 1, 2, 3, 6]"),
        Case((metric_prev, 7), "edge: the floor's metric graph from circle point 2, to circle point 7"),
        Case((metric_prev, 2), "edge: the target is the source (previous = -1 there): [2]"),
        Case((dijkstra(one_way, 1)[1], 0),
             "edge: an unreachable target (previous = -1 there too): the walk stops at once, [0]; the caller "
             "tells it from the source because the path does not start at the source"),
        Case((np.array([1, 2, 3, 4, 5, -1]), 0),
             "edge: a chain with source 5, to 0: [5, 4, 3, 2, 1, 0], source first (read back, then reversed)"),
        Case((np.array([-1]), 0), "edge: a single vertex: [0]"),
        Case(([-1, 0, 0, 2, 2], 4), "previous as a Python list, a tree from 0: [0, 2, 4]"),
        Case((np.array([-1, 0, 1]), 3), "bad input: target 3 on 3 vertices must raise ValueError"),
        Case((np.array([-1, 0, 1]), -1),
             "bad input: target -1 must raise ValueError (not Python's last element)"),
        Case((np.array([1, 0, 1]), 2), "bad input: previous with a cycle 0 ↔ 1 must raise ValueError "
                                       "(the walk never reaches -1)"),
        Case((np.array([-1, 0, 2]), 2), "bad input: previous[2] = 2, a self-loop, must raise ValueError"),
        Case((np.zeros(0, dtype=int), 0), "bad input: an empty previous must raise ValueError"),
    ]
    for directed in (False, False, True):
        n = int(rng.integers(5, 31))
        w = _geometric_graph(rng, n, int(rng.integers(2, 5)))
        if directed:
            w = _directed(rng, w, 0.35)
        prev = dijkstra(w, int(rng.integers(n)))[1]
        cases.append(Case((prev, int(rng.integers(n))),
                          "random: previous of Dijkstra on a " + ("directed " if directed else "")
                          + "geometric graph, a random target"))
    for _ in range(2):
        n = int(rng.integers(3, 40))
        order = rng.permutation(n)
        prev = np.full(n, -1)
        for i in range(1, n):
            prev[order[i]] = order[rng.integers(i)]  # a random tree rooted at order[0]
        cases.append(Case((prev, int(rng.integers(n))), "random tree of previous pointers, a random target"))
    return cases


def _kld_cases(rng):
    from scipy.stats import norm

    amcl_delta = float(norm.sf(0.99))            # amcl's kld_z = 0.99 used as z itself
    cases = [
        Case((0, 0.05, 0.01), "edge: k = 0, no bin occupied: M_x = 1 (Table I updates M_x only when k > 1)"),
        Case((1, 0.05, 0.01), "edge: k = 1, one bin: M_x = 1, the loop then stops at M_min"),
        Case((2, 0.05, 0.01), "edge: k = 2, the first k the formula applies to: 65.86, the Wilson-Hilferty cube "
                              "(the exact χ² quantile χ²(1, 0.99)/(2ε) gives 66.35)"),
        Case((10, 0.05, 0.01), "the chapter's ε = 0.05, δ = 0.01 (z = 2.326, the upper quantile: "
                               "norm.ppf(δ) gives -2.326)"),
        Case((100, 0.05, 0.01), "k = 100 occupied bins: M_x grows about linearly in k"),
        Case((5000, 0.05, 0.01), "edge: k = 5000: M_x far beyond amcl's max_particles (the cap is the loop's job)"),
        Case((25, 0.1, 0.5), "edge: δ = 0.5: z = 0, only 1 - 2/(9(k-1)) is cubed"),
        Case((40, 0.02, 0.9), "edge: δ = 0.9: z = -1.28 is negative, M_x < (k - 1)/(2ε)"),
        Case((50, 0.01, amcl_delta), "amcl's defaults: kld_err ε = 0.01, kld_z = 0.99 used as z, "
                                     "i.e. δ = 1 - Φ(0.99) = 0.161"),
        Case((-1, 0.05, 0.01), "bad input: k = -1 must raise ValueError"),
        Case((2.5, 0.05, 0.01), "bad input: k = 2.5 (a count of bins) must raise ValueError"),
        Case((10, 0.0, 0.01), "bad input: ε = 0 must raise ValueError"),
        Case((10, -0.05, 0.01), "bad input: a negative ε must raise ValueError"),
        Case((10, np.inf, 0.01), "bad input: ε = inf must raise ValueError"),
        Case((10, 0.05, 0.0), "bad input: δ = 0 must raise ValueError (z would be inf)"),
        Case((10, 0.05, 1.0), "bad input: δ = 1 must raise ValueError"),
        Case((10, 0.05, np.nan), "bad input: δ = NaN must raise ValueError"),
    ]
    for _ in range(5):
        cases.append(Case((int(rng.integers(2, 3000)), float(rng.uniform(0.01, 0.3)), float(rng.uniform(0.001, 0.3))),
                          "random k, ε and δ"))
    cases.append(Case((int(rng.integers(0, 4)), float(rng.uniform(0.01, 0.3)), float(rng.uniform(0.001, 0.3))),
                      "random small k (0 to 3), ε and δ"))
    return cases


def _auction_cases(rng):
    rest, _, metric = _floor()
    robots = [(np.array(p[:2], dtype=float), rest.standby[1]) for p in rest.data["robots"]["start"]]
    table4 = rest.data["tasks"]["table4"]
    floor_costs = np.array([[route(rest, r, t["from"])[1] for t in table4] for r in robots])
    floor_priorities = np.array([PRIORITY[t["kind"]] for t in table4])
    cases = [
        Case((floor_costs, floor_priorities),
             "edge: the floor: R1-R3 at their start poses bid their route lengths (m) for Table IV's six tasks; "
             "R2 wins Reception 1, R1 and R3 tie for Reception 2 (the lower index wins), R3 takes Meal "
             "delivery 1, three tasks stay unsold"),
        Case((np.array([[1.0, 2.0], [2.0, 10.0]]), np.array([0, 1])),
             "edge: greedy by priority is not optimal: robot 0 wins task 0 (bid 1), robot 1 is left to bid 10 for "
             "task 1 (total 11); the least-cost assignment, robot 1 → task 0 and robot 0 → task 1, costs 4"),
        Case((np.array([[1.0, 2.0, 3.0]]), np.array([2, 1, 0])),
             "edge: one robot, three tasks: it goes to task 2, the reception (rank 0), although task 0 came first"),
        Case((np.array([[1.0, 1.0, 1.0], [5.0, 6.0, 7.0]]), np.array([1, 1, 1])),
             "edge: equal ranks, first in first out: task 0 then task 1 are sold, task 2 waits"),
        Case((np.full((3, 2), 4.0), np.array([0, 0])), "edge: equal bids: the lower robot index wins"),
        Case((np.array([[3.0, 1.0], [2.0, 5.0], [0.5, 0.4], [9.0, 9.0]]), np.array([1, 0])),
             "edge: more robots than tasks: task 1 (rank 0) first, robot 2 wins it and leaves the market, "
             "then robot 1 beats robot 0 for task 0; robot 3 stays idle"),
        Case((np.zeros((0, 3)), np.array([0, 1, 2])), "edge: no free robot: nothing is sold, [-1, -1, -1]"),
        Case((np.zeros((2, 0)), np.zeros(0, dtype=int)), "edge: no waiting task: an empty array"),
        Case((np.array([[2.0, 8.0, 1.0], [6.0, 3.0, 4.0], [7.0, 9.0, 2.0]]), np.array([1, 2, 0])),
             "edge: a winner leaves the market: robot 0 wins task 2 (bid 1) and cannot also take task 0, "
             "which goes to robot 1 (6 beats 7), task 1 to robot 2"),
        Case((np.ones(3), np.array([0, 1, 2])), "bad input: 1-D costs must raise ValueError"),
        Case((np.ones((2, 3)), np.array([0, 1])), "bad input: 2 priorities for 3 tasks must raise ValueError"),
        Case((np.ones((2, 2)), np.array([[0, 1]])), "bad input: 2-D priorities must raise ValueError"),
        Case((np.ones((2, 2)), np.array([0, 3])), "bad input: priority 3 (only 0, 1, 2) must raise ValueError"),
        Case((np.ones((2, 2)), np.array([0.5, 1.0])), "bad input: priority 0.5 must raise ValueError"),
        Case((np.array([[1.0, np.nan], [2.0, 3.0]]), np.array([0, 1])), "bad input: a NaN bid must raise ValueError"),
        Case((np.array([[1.0, np.inf], [2.0, 3.0]]), np.array([0, 1])),
             "bad input: an infinite bid must raise ValueError"),
    ]
    for _ in range(4):
        r, t = int(rng.integers(1, 5)), int(rng.integers(1, 8))
        cases.append(Case((rng.uniform(0.5, 15.0, (r, t)), rng.integers(0, 3, t)), "random bids and ranks"))
    for _ in range(2):
        r, t = int(rng.integers(2, 5)), int(rng.integers(2, 8))
        cases.append(Case((rng.integers(1, 4, (r, t)).astype(float), rng.integers(0, 3, t)),
                          "random integer bids 1-3 (ties likely) and ranks"))
    dist = np.array([dijkstra(metric, v)[0] for v in range(len(metric))])   # all-pairs, (8, 8) m
    at = rng.integers(0, len(metric), int(rng.integers(2, 5)))
    via = rng.integers(0, len(metric), int(rng.integers(2, 8)))
    cases.append(Case((dist[np.ix_(at, via)], rng.integers(0, 3, len(via))),
                      "random: robots at random circle points of the floor bid their graph distances (m)"))
    return cases


def _dwa_cases(rng):
    rest = load_restaurant()
    walls = rest.walls
    p = DWAParams()
    corridor = np.array([[0.0, 0.0], [4.0, 0.0]])
    far = np.empty((0, 2, 2))
    straight = np.column_stack([np.linspace(0.022, 0.33, 15), np.zeros(15), np.zeros(15)])
    wall_y = lambda y: np.array([[[-5.0, y], [5.0, y]]])          # noqa: E731
    near_mid = np.array([[0.1, 0.0, 0.0], [0.2, 0.25, 0.0], [0.3, 0.0, 0.0]])   # swerves toward y = 0.6
    route = np.array([rest.standby[0], rest.circle_points[2], rest.circle_points[1], rest.task_points["reception"][0]])
    start = np.array([rest.standby[0][0], rest.standby[0][1], np.pi])
    floor_roll = rollout(start, [[0.22, 0.0], [0.22, 1.0], [0.1, -2.0], [0.0, 2.84]], p.sim_time, p.n_steps)
    cases = [
        Case((straight, corridor, np.array([0.33, 0.0]), far),
             "edge: no walls, the rollout ends on the path at the goal: cost 0"),
        Case((straight, corridor, np.array([0.8, 0.0]), far),
             "edge: no walls, on the path 0.47 m short of the goal: 24 × 0.47 = 11.28"),
        Case((straight + [0.0, 0.1, 0.0], corridor, np.array([0.8, 0.0]), far),
             "edge: 0.1 m beside the path: path term 32 × 0.1 = 3.2 on top of the goal term"),
        Case((straight, corridor, np.array([0.33, 0.0]), wall_y(0.6)),
             "edge: a wall 0.6 m away: clearance 0.6 − 0.025 − 0.105 = 0.47 m, c_obs = 252 e^(−1.41) = 61.5, "
             "× 0.01"),
        Case((straight, corridor, np.array([0.33, 0.0]), wall_y(1.5)),
             "edge: a wall 1.5 m away: clearance + radius beyond the 1.0 m inflation radius, c_obs = 0"),
        Case((straight, corridor, np.array([0.33, 0.0]), wall_y(0.15)),
             "edge: the robot overlaps a wall 0.15 m away (clearance −0.02 m): discarded, inf"),
        Case((straight, corridor, np.array([0.33, 0.0]), wall_y(0.17)),
             "edge: clearance 0.04 m, above 0 but below the 0.05 m safety margin: discarded, inf"),
        Case((near_mid, corridor, np.array([0.3, 0.0]), wall_y(0.6)),
             "edge: the closest approach is in the middle of the rollout, not at its end: c_obs uses the "
             "smallest clearance along it"),
        Case((straight, np.array([[0.0, 1.0]]), np.array([0.33, 0.0]), far),
             "edge: a path of one point: d_path is the distance to that point"),
        Case((straight, np.array([[-2.0, 0.0], [0.0, 0.0]]), np.array([0.33, 0.0]), far),
             "edge: the end lies beyond the path's last point: d_path to that point (0.33 m), not to the "
             "line through it"),
        Case((straight[:, :2], corridor, np.array([0.5, 0.2]), wall_y(0.6)),
             "edge: a trajectory of (x, y) points only, (m, 2)"),
        Case((straight[-1:], corridor, np.array([0.5, 0.2]), wall_y(-0.7)),
             "edge: a one-point trajectory"),
        Case((floor_roll[0], route, route[2], walls),
             "edge: the floor: from the standby point, straight ahead at 0.22 m/s toward the reception"),
        Case((floor_roll[3], route, route[2], walls),
             "edge: the floor: turning in place at 2.84 rad/s (the end point is the start)"),
        Case((np.zeros((4, 4)), corridor, np.array([0.3, 0.0]), far), "bad input: a (4, 4) trajectory must raise ValueError"),
        Case((np.zeros((0, 3)), corridor, np.array([0.3, 0.0]), far), "bad input: an empty trajectory must raise ValueError"),
        Case((np.full((3, 3), np.nan), corridor, np.array([0.3, 0.0]), far),
             "bad input: a NaN trajectory must raise ValueError"),
        Case((straight, np.zeros((0, 2)), np.array([0.3, 0.0]), far), "bad input: an empty path must raise ValueError"),
        Case((straight, corridor, np.array([0.3, 0.0, 0.0]), far), "bad input: a goal of 3 numbers must raise ValueError"),
        Case((straight, corridor, np.array([0.3, 0.0]), np.zeros((2, 3))),
             "bad input: walls of shape (2, 3) must raise ValueError"),
    ]
    for _ in range(5):
        pose = np.array([rng.uniform(0.5, 11.5), rng.uniform(0.5, 4.5), rng.uniform(-np.pi, np.pi)])
        v, w = rng.uniform(0.0, 0.22), rng.uniform(-2.84, 2.84)
        traj = rollout(pose, [[v, w]], p.sim_time, p.n_steps)[0]
        k = rng.choice(len(rest.circle_points), 3, replace=False)
        path = np.vstack([pose[:2], rest.circle_points[k]])
        cases.append(Case((traj, path, path[1], walls),
                          "random: a rollout of a random (v, ω) from a random pose on the floor's lower half, "
                          "its walls, a path through random circle points"))
    return cases


def _action_cases(rng):
    legal = [(s.name, e) for s in GoalState for e in EVENTS if (s, e) in TRANSITIONS]
    illegal = [(s.name, e) for s in GoalState for e in EVENTS if (s, e) not in TRANSITIONS]
    why = {("PENDING", "cancel"): " (a goal no robot has begun is recalled directly)",
           ("RECALLING", "accept"): " (accepted while its cancel is pending: PREEMPTING)",
           ("PREEMPTING", "succeed"): " (the robot got there before it stopped)"}
    cases = [Case((s, e), f"edge: {s} + {e} → {TRANSITIONS[(GoalState[s], e)].name}{why.get((s, e), '')}")
             for s, e in legal]
    for s, e in illegal:
        cases.append(Case((s, e), f"bad input: {e} in {s} is illegal in actionlib, must raise ValueError"))
    cases += [Case(("LOST", "accept"), "bad input: LOST is a client-side state, not the server's: ValueError"),
              Case(("ACTIVE", "preempt"), "bad input: an unknown event must raise ValueError"),
              Case(("active", "accept"), "bad input: state names are upper case: ValueError")]
    for k in rng.choice(len(legal), 4, replace=False):
        cases.append(Case(legal[int(k)], "random: a legal transition"))
    return cases


#: The trips of the random scenario: (start, goal, the start heading (rad): a robot that has just
#: served at a table faces it, at the kitchen it faces the pass, at the reception the door).
TRIPS = (("table 1", "kitchen", np.pi / 2), ("table 3", "kitchen", np.pi / 2), ("table 2", "kitchen", np.pi / 2),
         ("kitchen", "table 1", -np.pi / 2), ("kitchen", "table 3", -np.pi / 2), ("reception", "table 2", np.pi),
         ("reception", "table 3", np.pi), ("table 3", "reception", np.pi / 2))
#: Where a stool may stand: on the legs between these circle points (not the doorways' legs 1-5
#: and 3-6), at a fraction along the leg, up to :data:`STOOL_OFFSET` m to either side; its radius (m).
STOOL_LEGS = ((0, 1), (1, 2), (2, 3), (3, 4), (5, 7), (7, 6))
STOOL_OFFSET = 0.12
STOOL_RADIUS = 0.15


def _random_trip(rng):
    """A random trip of :data:`TRIPS` with one stool on a random leg of its route (see :data:`STOOL_LEGS`)."""
    rest = load_restaurant()
    while True:
        start, goal, heading = TRIPS[int(rng.integers(len(TRIPS)))]
        pts, _ = route(rest, start, goal)
        legs = {frozenset(leg) for leg in STOOL_LEGS}
        via = [int(np.argmin(np.linalg.norm(rest.circle_points - p, axis=1))) for p in pts]
        on_legs = [k for k in range(1, len(pts) - 2) if frozenset((via[k], via[k + 1])) in legs]
        if on_legs:
            break
    k = on_legs[int(rng.integers(len(on_legs)))]
    a, b = pts[k], pts[k + 1]
    along = (b - a) / np.linalg.norm(b - a)
    at = a + float(rng.uniform(0.35, 0.65)) * (b - a) + float(rng.uniform(-STOOL_OFFSET, STOOL_OFFSET)) * np.array(
        [-along[1], along[0]])
    stools = np.array([[round(float(at[0]), 3), round(float(at[1]), 3), STOOL_RADIUS]])
    return Case((start, goal, float(heading), stools),
                f"random: {start} to {goal}, a stool on the route between the circle points at "
                f"({a[0]:g}, {a[1]:g}) and ({b[0]:g}, {b[1]:g}), up to {STOOL_OFFSET:g} m to one side")


def _delivery_scenarios(rng):
    """Scenarios (start, goal, heading, stools (B, 3)) of the simulator exercise."""
    return [
        Case(("table 1", "kitchen", float(np.pi / 2), np.array([[4.9, 4.34, STOOL_RADIUS]])),
             "edge: plates from table 1 to the kitchen, a stool right on the aisle between circle points 7 and 6: "
             "the planner must stop short of it (the global planner then replans around it)"),
        Case(("kitchen", "table 2", float(-np.pi / 2), np.array([[6.35, 2.29, STOOL_RADIUS]])),
             "edge: a meal from the kitchen to table 2, a stool 0.1 m beside the route from circle point 4 to 3"),
        _random_trip(rng),
    ]


#: The simulator exercise's bounds, checked on every scenario.
DELIVERY_BOUNDS = (
    Bound("final_error_m", "<=", 0.15, "m", "final distance to the goal"),
    Bound("collisions", "<=", 0, "", "control periods touching a wall or a stool"),
    Bound("time_s", "<=", 75.0, "s", "time to reach the goal"),
)


EXERCISES = [
    Exercise(id="restaurant.dijkstra_distances", function="dijkstra_distances", reference=dijkstra_distances,
             make_cases=_dijkstra_cases, points=2.0,
             summary="Table II: Dijkstra's distances from a source, inf where unreachable"),
    Exercise(id="restaurant.shortest_path", function="shortest_path", reference=shortest_path,
             make_cases=_shortest_path_cases, points=1.0,
             summary="Table II's previous[]: the vertices from the source to a target"),
    Exercise(id="restaurant.kld_sample_size", function="kld_sample_size", reference=kld_sample_size,
             make_cases=_kld_cases, points=1.0,
             summary="Table I, line 16: the KLD sample size M_x for k occupied bins"),
    Exercise(id="restaurant.auction_winners", function="auction_winners", reference=auction_winners,
             make_cases=_auction_cases, points=2.0,
             summary="Fig. 7, section IV.2: one round of the market, by priority then lowest bid"),
    Exercise(id="restaurant.dwa_score", function="dwa_score", reference=dwa_score,
             make_cases=_dwa_cases, points=2.0,
             summary="Table III: the cost of one DWA rollout (path, goal, obstacle terms)"),
    Exercise(id="restaurant.action_transition", function="action_transition", reference=action_transition,
             make_cases=_action_cases, points=1.0,
             summary="section IV.2, actionlib: a goal's next state, illegal transitions refused"),
    Exercise(id="restaurant.dwa_command", function="dwa_command", reference=dwa_command,
             make_cases=_delivery_scenarios, points=3.0,
             summary="Table III in pymunk: your DWA drives a robot from a table to the kitchen past a stool",
             simulation=Simulation(run=run_delivery, bounds=DELIVERY_BOUNDS)),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"restaurant": [e.id for e in EXERCISES]}


# Grading (issue 12): the package functions behind each reference (calling them is
# ``used_reference``) and the key-idea cases.
from course_pkg.checker import with_grading  # noqa: E402
from course_pkg.restaurant import graph as _graph  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    "restaurant.dijkstra_distances": dict(same_step=(dijkstra, _graph.route),
                                key_cases=("detour", "directed", "0 means no edge", "metric graph", "random")),
    "restaurant.shortest_path": dict(same_step=(_graph.route,)),
    "restaurant.auction_winners": dict(same_step=(auction,), key_cases=("not optimal", "leaves the market", "ranks",
                                                                "more robots", "random")),
    "restaurant.dwa_score": dict(same_step=(_dwa.dwa_evaluate, inflation_cost),
                                 key_cases=("wall 0.6 m", "middle of the rollout", "beside the path",
                                            "safety margin", "the floor", "random")),
    "restaurant.action_transition": dict(same_step=(next_state,), key_cases=("→", "random")),
    "restaurant.dwa_command": dict(same_step=(_dwa.dwa_command, _dwa.dwa_evaluate, _dwa.dynamic_window,
                                              _dwa.sample_window, rollout, _dwa.unicycle_step, inflation_cost,
                                              dwa_score)),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "restaurant.dijkstra_distances": (
        "Dijkstra: repeatedly take the unfinished vertex with the smallest tentative distance, mark "
        "it final, and relax its outgoing edges (a shorter way to a neighbour replaces the old one).",
        "A distance is final when its vertex leaves the queue, not when first reached (a long direct "
        "edge can lose to a detour). weights[u, v] is u → v only, 0 means no edge, ∞ if unreachable.",
    ),
    "restaurant.shortest_path": (
        "previous[v] is the vertex before v on the best path: walk back from the target until the "
        "marker −1, then reverse the list so the source comes first.",
        "−1 marks both the source and unreachable vertices, so an unreachable target gives just "
        "[target]. A target outside the vertices, or a previous[] with a cycle, is bad input.",
    ),
    "restaurant.kld_sample_size": (
        "Table I, line 16: the number of particles that keeps the K-L error below ε with probability "
        "1 − δ, the Wilson-Hilferty approximation of a χ² quantile with k − 1 degrees of freedom.",
        "Use (k − 1) everywhere the formula has it, the cube of the bracket, and the upper quantile "
        "z_{1−δ} of the standard normal (positive for small δ). k ≤ 1 is outside the formula: see the text.",
    ),
    "restaurant.auction_winners": (
        "One round of the market: tasks are sold in order of priority (rank 0 first); for each task "
        "the free robot with the lowest bid wins it.",
        "A robot that wins leaves the market for the rest of the round; ties go to the lower robot "
        "index; with more tasks than robots, some stay unsold. Greedy by priority, not the optimum.",
    ),
    "restaurant.dwa_score": (
        "Table III's cost adds three weighted terms: distance of the rollout's end to the path, to "
        "the goal, and an obstacle cost from the clearance along the rollout.",
        "The obstacle term uses the smallest clearance anywhere along the rollout (not at its end), "
        "less the robot's radius and the wall's half thickness; below the safety margin the cost is infinite.",
    ),
    "restaurant.action_transition": (
        "actionlib's server goal is a state machine: each (state, event) pair has at most one next "
        "state, e.g. PENDING + accept → ACTIVE; look at the transitions of the chapter's figure.",
        "Some events are legal only in some states (a cancel request while RECALLING is pending leads "
        "to PREEMPTING on accept); unknown names or an illegal transition are ValueError.",
    ),
    "restaurant.dwa_command": (
        "One DWA period: the window of speeds reachable in 0.1 s from the current (v, ω), a 5 × 11 grid "
        "of it, each sample rolled out 1.5 s on the unicycle's arcs, scored as in dwa_score; send the cheapest.",
        "Score all 55 rollouts at once (arrays, not a loop over dwa_score) and discard those that come within "
        "the safety margin anywhere along them. Nothing admissible: stop and turn toward the goal.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

"""``python -m course_pkg bench restaurant``: Dijkstra and the assignment against scipy, the local
planner, and the whole service.

* ``dijkstra.vN`` (N = 8, 1000, 3000): single-source shortest paths on a random geometric graph
  of N vertices (each joined to its 6 nearest neighbours), ours (Table II with a binary heap, in
  Python, on a dense matrix as Table II reads it) against ``scipy.sparse.csgraph.dijkstra``
  (compiled, sparse); the distances are checked equal.
* ``allocation.rR_tT``: one auction round, R free robots and T tasks with random costs, against
  the optimal assignment ``scipy.optimize.linear_sum_assignment``.
* ``dijkstra.map_grid``: single-source shortest paths over the map_server map's 8-connected grid
  (``models/restaurant_map.yaml``, cells a robot can stand on; n = vertices with an edge), ours
  on the sparse graph against ``scipy.sparse.csgraph.dijkstra``; the distances are checked equal.
* One robot's control cycle in the service (:class:`~course_pkg.restaurant.simulation.Service`,
  the filter's settings ``TRACKING_PARAMS``: 12 hit beams of the 360, the likelihood field
  precomputed as a log table over the map, as ROS's amcl precomputes its field):
  ``amcl.update.max_particles`` — one AMCL update of a lost robot (M_max = 5000 particles spread
  over the floor; n = particles drawn); ``amcl.update.converged`` — one update of a tracking robot
  (n = particles); ``dwa.command`` — one DWA command among the obstacles of its scan (n = obstacle
  points); ``cycle.lost`` = AMCL at M_max + DWA, ``cycle.converged`` = converged AMCL + DWA (the
  goal: ≤ 20 ms on one core, i.e. 10 Hz with a 5x margin). ``amcl.update.global_localization``:
  the update with the global-localization settings of section III (24 hit beams, and 24 free
  beams checked along their rays: the negative information global localization needs), at M_max.
* ``service.table4``: the whole six-task service of section V with AMCL (n = control steps).
"""

from __future__ import annotations

import time

import numpy as np

from course_pkg.report import BenchRow, best_time
from course_pkg.restaurant.allocation import Task, auction
from course_pkg.restaurant.graph import dijkstra


def geometric_graph(n: int, rng: np.random.Generator, k: int = 6) -> np.ndarray:
    """Dense weights (n, n): n random points in the unit square, each joined (both ways) to its k
    nearest neighbours, weighted by distance."""
    p = rng.random((n, 2))
    w = np.zeros((n, n))
    for i in range(n):
        d = np.linalg.norm(p - p[i], axis=1)
        nn = np.argsort(d)[1:k + 1]
        w[i, nn] = d[nn]
        w[nn, i] = d[nn]
    return w


def run(quick: bool = False) -> list[BenchRow]:
    from scipy.optimize import linear_sum_assignment
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    rng = np.random.default_rng(0)
    rows = []
    for n in ((8, 1000) if quick else (8, 1000, 3000)):      # dense weights: 3000² floats = 72 MB
        w = geometric_graph(n, rng) if n > 8 else _restaurant_weights()
        sparse = csr_matrix(w)
        ours_d = dijkstra(w, 0)[0]
        if not np.allclose(ours_d, scipy_dijkstra(sparse, indices=0, directed=True)):
            raise RuntimeError("ours and scipy disagree: the benchmark would compare different things")
        repeat = 3 if quick else 5
        t_ours = best_time(lambda: dijkstra(w, 0), repeat=repeat)
        t_peer = best_time(lambda: scipy_dijkstra(sparse, indices=0, directed=True), repeat=repeat)
        rows.append(BenchRow(f"dijkstra.v{n}", t_ours, "scipy.sparse.csgraph.dijkstra", t_peer, n))
    for r, t in ((3, 6), (10, 30)):
        cost = rng.random((r, t))
        tasks = [Task(f"t{j}", "meal delivery", "kitchen", "table 1", j) for j in range(t)]
        t_ours = best_time(lambda: auction(tasks, range(r), lambda i, task: cost[i, task.order]), repeat=5)
        t_peer = best_time(lambda: linear_sum_assignment(cost), repeat=5)
        rows.append(BenchRow(f"allocation.r{r}_t{t}", t_ours, "scipy.optimize.linear_sum_assignment", t_peer, r * t))
    rows.append(_grid_row(quick))
    rows += _cycle_rows(quick)
    from course_pkg.restaurant.simulation import run_service

    t0 = time.perf_counter()
    run = run_service("dwa")
    t = time.perf_counter() - t0
    if not quick:
        t = min(t, best_time(lambda: run_service("dwa"), repeat=1))
    rows.append(BenchRow("service.table4", t, None, None, len(run.t)))
    return rows


def _grid_row(quick):
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    from course_pkg.restaurant.map_server import GridPlanner
    from course_pkg.restaurant.world import load_restaurant

    g = GridPlanner()
    s = g.vertex(load_restaurant().task_points["reception"][0])
    ours = dijkstra(g.graph, s)[0]
    ref = scipy_dijkstra(g.graph, directed=False, indices=s)
    if not (np.array_equal(np.isfinite(ours), np.isfinite(ref))
            and np.allclose(ours[np.isfinite(ref)], ref[np.isfinite(ref)])):
        raise RuntimeError("ours and scipy disagree on the map grid")
    t_ours = best_time(lambda: dijkstra(g.graph, s), repeat=1 if quick else 3)
    t_peer = best_time(lambda: scipy_dijkstra(g.graph, directed=False, indices=s), repeat=3 if quick else 10)
    n = int(np.count_nonzero(np.diff(g.graph.indptr)))
    return BenchRow("dijkstra.map_grid", t_ours, "scipy.sparse.csgraph.dijkstra", t_peer, n)


def _cycle_rows(quick):
    """AMCL (lost, converged) and DWA as one robot of the service runs them (module docstring)."""
    from course_pkg.restaurant.dwa import DWAParams, dwa_command
    from course_pkg.restaurant.global_localization import lds_scan
    from course_pkg.restaurant.graph import route
    from course_pkg.restaurant.kld import KLDParams, KLDSamplingMCL
    from course_pkg.restaurant.simulation import OBSTACLE_RANGE, TRACKING_PARAMS
    from course_pkg.restaurant.world import load_restaurant

    rest = load_restaurant()
    space = rest.build_space()
    rng = np.random.default_rng(0)
    truth = np.array([4.2, 2.24, 0.4])                    # in the corridor, near circle point 2
    moved = truth + np.array([0.1, 0.0, 0.0])
    ranges, angles = lds_scan(space, truth, rng)
    repeat = 3 if quick else 10

    def timed_update(mcl, start):
        p0, w0 = start

        def f():
            mcl.particles, mcl.weights = p0, w0
            return mcl.update(truth, moved, ranges, angles)
        info = f()
        return best_time(f, repeat=repeat), info

    lost = KLDSamplingMCL(TRACKING_PARAMS, rng=np.random.default_rng(1), restaurant=rest)
    t_lost, info_lost = timed_update(lost, (lost.particles, lost.weights))
    tracking = KLDSamplingMCL(TRACKING_PARAMS, rng=np.random.default_rng(2), restaurant=rest)
    tracking.initialize_pose(truth, (0.05, 0.05, 0.05))
    tracking.update(truth, truth, ranges, angles)         # converged: the KLD bound's sample size
    t_conv, info_conv = timed_update(tracking, (tracking.particles, tracking.weights))
    glob = KLDSamplingMCL(KLDParams(), rng=np.random.default_rng(3), restaurant=rest)
    t_glob, info_glob = timed_update(glob, (glob.particles, glob.weights))

    near = ranges < OBSTACLE_RANGE
    pts = truth[:2] + ranges[near, None] * np.column_stack([np.cos(truth[2] + angles[near]),
                                                          np.sin(truth[2] + angles[near])])
    pts = pts[np.sort(np.unique(np.floor(pts / 0.05).astype(np.int64), axis=0, return_index=True)[1])]
    path = route(rest, "standby", "table 2")[0]
    params = DWAParams()
    t_dwa = best_time(lambda: dwa_command(truth, np.array([0.1, 0.0]), path, path[2], None, pts, params, 0.1,
                                          others_radius=0.0), repeat=repeat, number=3)
    return [BenchRow("amcl.update.max_particles", t_lost, None, None, info_lost.m),
            BenchRow("amcl.update.converged", t_conv, None, None, info_conv.m),
            BenchRow("amcl.update.global_localization", t_glob, None, None, info_glob.m),
            BenchRow("dwa.command", t_dwa, None, None, len(pts)),
            BenchRow("cycle.lost", t_lost + t_dwa, None, None, info_lost.m),
            BenchRow("cycle.converged", t_conv + t_dwa, None, None, info_conv.m)]


def _restaurant_weights():
    from course_pkg.restaurant.world import load_restaurant

    return load_restaurant().metric_weights()

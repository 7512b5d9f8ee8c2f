"""``python -m course_pkg bench restaurant``: Dijkstra and the assignment against scipy, the local
planner, and the whole service.

* ``dijkstra.vN`` (N = 8, 1000, 3000): single-source shortest paths on a random geometric graph
  of N vertices (each joined to its 6 nearest neighbours), ours (Table II with a binary heap, in
  Python, on a dense matrix as Table II reads it) against ``scipy.sparse.csgraph.dijkstra``
  (compiled, sparse); the distances are checked equal.
* ``allocation.rR_tT``: one auction round, R free robots and T tasks with random costs, against
  the optimal assignment ``scipy.optimize.linear_sum_assignment``.
* ``dwa.command``: one local-planner command in the restaurant with two other robots about;
  ``service.table4``: the whole six-task service of section V (n = control steps).
"""

from __future__ import annotations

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
    rows.append(_dwa_row(quick))
    from course_pkg.restaurant.simulation import run_service

    run = run_service("dwa")
    t = best_time(lambda: run_service("dwa"), repeat=1 if quick else 2)
    rows.append(BenchRow("service.table4", t, None, None, len(run.t)))
    return rows


def _restaurant_weights():
    from course_pkg.restaurant.world import load_restaurant

    return load_restaurant().metric_weights()


def _dwa_row(quick):
    from course_pkg.restaurant.dwa import DWAParams, dwa_command
    from course_pkg.restaurant.graph import route
    from course_pkg.restaurant.world import load_restaurant

    rest = load_restaurant()
    path = route(rest, "standby", "table 2")[0]
    pose = np.array([6.0, 1.2, np.pi / 2])
    others = np.array([[4.2, 2.6], [8.0, 3.8]])
    params = DWAParams()
    t = best_time(lambda: dwa_command(pose, np.array([0.1, 0.0]), path, path[1], rest.walls, others, params, 0.1),
                  repeat=3 if quick else 10, number=5)
    return BenchRow("dwa.command", t, None, None, 1)

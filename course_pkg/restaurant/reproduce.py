"""``python -m course_pkg reproduce restaurant``: Table IV, the allocation, the planners, KLD-sampling.

* ``table4.TASK.processing_time_s`` (TASK = reception_1, reception_2, meal_delivery_1,
  meal_delivery_2, plate_retrieval_1, plate_retrieval_2): time from t = 0 until the task is done,
  three robots with the DWA local planner on our floor (the paper's is not given); criterion:
  served, and within a factor of 2 of the paper's time.
* ``table4.rank_correlation``: Kendall's τ between our six finishing times and the paper's;
  criterion > 0.5 (the same tasks come first and last).
* ``service.min_separation`` (m): the closest two robots' centres came; criterion > 0.21 m (two
  Turtlebot3 radii: they never touch); ``service.collided``: 0 = no robot touched a wall or
  another; criterion = 0.
* ``service.pursuit_unfinished``: tasks left unserved after 600 s when the robots follow their
  routes blind to each other (no local planner); criterion ≥ 1 (the local planner is needed).
* ``allocation.auction_over_optimal``: total bid of the first auction round over the least total
  cost of the same robots and tasks (Hungarian method); criterion ≥ 1 (the auction cannot beat
  the optimum; it pays for priority and speed).
* ``dijkstra.max_difference`` (m): ours against ``scipy.sparse.csgraph.dijkstra`` on the floor's
  graph from every source; criterion < 1e-9.
* ``amcl.initial_particles``, ``amcl.final_particles``: KLD-sampling's sample size at the start of
  a global localization (the cloud covers the floor; criterion: the cap M_max) and at its end
  (criterion < 0.3 M_max: the cloud has converged and KLD-sampling shrank it);
  ``amcl.final_error`` (m): |estimate − truth| at the end; criterion < 0.2 m. Seed 0.
"""

from __future__ import annotations

import numpy as np

from course_pkg.report import ReproRow
from course_pkg.restaurant.allocation import auction, optimal_assignment
from course_pkg.restaurant.graph import dijkstra, route
from course_pkg.restaurant.simulation import run_service, table4_tasks
from course_pkg.restaurant.world import load_restaurant


def _slug(name: str) -> str:
    return name.lower().replace(" ", "_")


def kendall_tau(a, b) -> float:
    """Kendall's τ-a between two equal-length sequences (no ties assumed)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    s = np.sign(a[:, None] - a[None, :]) * np.sign(b[:, None] - b[None, :])
    n = len(a)
    return float(s[np.triu_indices(n, 1)].sum() / (n * (n - 1) / 2))


def table4_rows(run) -> list[ReproRow]:
    rest = load_restaurant()
    paper = {t["name"]: t["paper_s"] for t in rest.data["tasks"]["table4"]}
    ours = run.processing_times()
    rows = []
    for name, p in paper.items():
        t = ours.get(name, float("nan"))
        ok = bool(np.isfinite(t) and p / 2 <= t <= 2 * p)
        robot = next((r.robot for r in run.records if r.task.name == name), None)
        rows.append(ReproRow(f"table4.{_slug(name)}.processing_time_s",
                             f"time until {name} is done (robot R{'?' if robot is None else robot + 1}), DWA", "s",
                             p, float(t), "served, within a factor of 2 of the paper's", ok))
    names = list(paper)
    tau = kendall_tau([paper[n] for n in names], [ours.get(n, np.inf) for n in names])
    rows.append(ReproRow("table4.rank_correlation", "Kendall's tau, our finishing times against the paper's", "1",
                         None, tau, "> 0.5", tau > 0.5))
    return rows


def reproduce(quick: bool = False) -> list[ReproRow]:
    """Every row (module docstring); ``quick`` changes nothing here (one service run is seconds)."""
    rest = load_restaurant()
    run = run_service("dwa")
    rows = table4_rows(run)
    radius = rest.data["robots"]["radius"]
    rows += [
        ReproRow("service.min_separation", "closest approach of two robots' centres, DWA", "m", None,
                 run.min_separation, f"> {2 * radius:.2f} m", run.min_separation > 2 * radius),
        ReproRow("service.collided", "1 if a robot touched a wall or another robot, DWA", "1", None,
                 float(run.collided), "= 0", not run.collided),
    ]
    blind = run_service("pursuit")
    unfinished = sum(not np.isfinite(t) for t in blind.processing_times().values()) + len(blind.extra["unserved"])
    rows.append(ReproRow("service.pursuit_unfinished", "tasks not done in 600 s when the robots ignore each other",
                         "1", None, float(unfinished), ">= 1", unfinished >= 1))
    tasks = table4_tasks(rest)
    starts = [(np.array(p[:2]), rest.standby[1]) for p in rest.data["robots"]["start"]]
    cost = np.array([[route(rest, s, t.start)[1] for t in tasks] for s in starts])
    sold = auction(tasks, range(len(starts)), lambda k, t: cost[k, tasks.index(t)])
    chosen = [tasks.index(t) for t, _, _ in sold]
    _, _, best = optimal_assignment(cost[:, chosen])
    ratio = sum(b for _, _, b in sold) / best
    rows.append(ReproRow("allocation.auction_over_optimal",
                         "first round: total bid of the auction over the optimal assignment of the same tasks", "1",
                         None, ratio, ">= 1", ratio >= 1 - 1e-12))
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    w = rest.metric_weights()
    diff = max(float(np.max(np.abs(dijkstra(w, s)[0] - scipy_dijkstra(w, indices=s, directed=False))))
               for s in range(len(w)))
    rows.append(ReproRow("dijkstra.max_difference", "ours against scipy, every source of the floor's graph", "m",
                         None, diff, "< 1e-9", diff < 1e-9))
    return rows + amcl_rows()


def amcl_rows(seed: int = 0) -> list[ReproRow]:
    """The three ``amcl.*`` rows (module docstring)."""
    from course_pkg.restaurant.global_localization import run_global_localization

    g = run_global_localization(seed)
    m_max = g.params.max_particles
    m0, m1, err = float(g.n_particles[0]), float(g.n_particles[-1]), float(g.error[-1])
    return [
        ReproRow("amcl.initial_particles", "KLD-sampling's sample size at the first update (global localization)",
                 "1", None, m0, f"= M_max = {m_max}", m0 == m_max),
        ReproRow("amcl.final_particles", "KLD-sampling's sample size at the last update", "1", None, m1,
                 f"< {0.3 * m_max:g}", m1 < 0.3 * m_max),
        ReproRow("amcl.final_error", "|estimate - truth| at the last update", "m", None, err, "< 0.2 m", err < 0.2),
    ]

"""``python -m course_pkg reproduce restaurant``: Table IV, the allocation, the planners, AMCL.

Every row is built by :func:`course_pkg.report.make_row` with its criterion from :data:`CRITERIA`;
:data:`WRONG` holds, per row, what a wrong implementation gives (``tests/test_rows_can_fail.py``
proves each criterion rejects it).

* ``table4.TASK.processing_time_s`` (reproduction; TASK = reception_1, reception_2,
  meal_delivery_1, meal_delivery_2, plate_retrieval_1, plate_retrieval_2): time from t = 0 until
  the task is done, three robots, each localising with its own AMCL and planning with DWA from that
  estimate, on our reconstructed floor; within ±30 % of the paper's (the floor is a
  reconstruction: ``book/restaurant/results`` says how its distances were chosen).
* ``table4.rank_correlation`` (check): Kendall's τ between our six finishing times and the
  paper's, > 0.5 (the same tasks come first and last).
* ``amcl.position_error_p95_m`` (check): the 95th percentile over the service (every robot, every
  control period while not idle) of |AMCL's estimate − the true position|, < 0.2 m.
* ``service.min_separation`` (m, check): the closest two robots' centres came, > 0.21 m (two
  Turtlebot3 radii: they never touch); ``service.collided`` (check): 1 if a robot touched a wall or
  another, = 0; ``service.pursuit_min_separation`` (m, check): the same closest approach when the
  robots follow their routes blind to each other (planner "pursuit"), < 0.21 m: they touch, so the
  lanes of Fig. 8 alone do not keep them apart and the local planner is needed.
* ``allocation.market_over_optimal_mean``, ``allocation.nearest_over_optimal_mean`` (checks): over
  :data:`ALLOCATION_SETS` random order sets (3 robots at random points of the floor, 3 random
  orders), the total route length of the market's assignment (:func:`allocation.auction`) and of the
  nearest-free baseline (:func:`allocation.nearest_free`: each free robot takes the task nearest to
  it), over the optimum (Hungarian method), averaged; ``allocation.market_advantage`` (check):
  nearest-free's mean minus the market's, > 0 (the market beats nearest-free).
* ``service.orders_lost``, ``service.orders_served_twice`` (checks, both = 0): the Boss node as
  an HTTP service with the simulated robots (:func:`course_pkg.restaurant.boss.kill_restart_run`):
  the six section V orders posted, the server killed with SIGKILL while one order has succeeded
  and another is being served, started again on the same SQLite file, every device posting its
  order again with the same key; accepted orders missing afterwards, and orders given to a robot
  twice (or duplicated by the retry).
* ``dijkstra.max_difference`` (m, check): ours against ``scipy.sparse.csgraph.dijkstra`` on the
  circle-point graph from every source, < 1e-9; ``dijkstra.map_grid_max_difference`` (m, check):
  the same on the map_server map's 8-connected grid (43 000 vertices), < 1e-9.
* ``amcl.final_particles`` (check): KLD-sampling's sample size at the end of a global
  localization (seed 0), < 0.3 M_max (the cloud converged and KLD-sampling shrank it);
  ``amcl.final_error`` (m, check): |estimate − truth| then, < 0.2 m.
"""

from __future__ import annotations

import numpy as np

from course_pkg.report import Criterion, at_least, at_most, between, equals, make_row, within
from course_pkg.restaurant.allocation import Task, auction, nearest_free, optimal_assignment
from course_pkg.restaurant.graph import dijkstra, route
from course_pkg.restaurant.simulation import run_service
from course_pkg.restaurant.world import load_restaurant

#: Random order sets of the allocation rows (the issue asks for at least 50).
ALLOCATION_SETS = 200
#: Table IV's tolerance: the paper's floor plan is lost (Fig. 8), ours is a reconstruction.
TABLE4_TOLERANCE = 0.30


def _slug(name: str) -> str:
    return name.lower().replace(" ", "_")


def _table4_paper() -> dict:
    return {t["name"]: t["paper_s"] for t in load_restaurant().data["tasks"]["table4"]}


def _straight_line_times() -> dict:
    """What a robot that drives straight through the walls at full speed, never waits and never
    stops at a task point would take, each task started from the standby point at t = 0 (the
    wrong value the Table IV criteria must reject)."""
    rest = load_restaurant()
    v = rest.data["robots"]["max_speed"]
    pts = dict(rest.task_points)
    out = {}
    for t in rest.data["tasks"]["table4"]:
        a, b = pts[t["from"]][0], pts[t["to"]][0]
        out[t["name"]] = float((np.hypot(*(a - rest.standby[0])) + np.hypot(*(b - a))) / v)
    return out


CRITERIA = {f"table4.{_slug(n)}.processing_time_s": within(p, rel=TABLE4_TOLERANCE) for n, p in _table4_paper().items()}
CRITERIA.update({
    "table4.rank_correlation": at_least(0.5, "(Kendall's tau)"),
    "amcl.position_error_p95_m": at_most(0.2, "m"),
    "service.min_separation": at_least(0.21, "m (two radii: no contact)"),
    "service.collided": equals(0),
    "service.pursuit_min_separation": Criterion("< 0.21 m (two radii: the blind robots touch)", lambda v: v < 0.21),
    "allocation.market_over_optimal_mean": between(1.0, 1.10),
    "allocation.nearest_over_optimal_mean": between(1.0, 1.5),
    "allocation.market_advantage": at_least(1e-3, "(nearest-free's mean minus the market's)"),
    "service.orders_lost": equals(0),
    "service.orders_served_twice": equals(0),
    "dijkstra.max_difference": at_most(1e-9, "m"),
    "dijkstra.map_grid_max_difference": at_most(1e-9, "m"),
    "amcl.final_particles": at_most(1500, "(0.3 M_max)"),
    "amcl.final_error": at_most(0.2, "m"),
})

WRONG = {f"table4.{_slug(n)}.processing_time_s": (t, "straight through the walls at full speed from the standby "
                                                    "point, no waiting, no stops at the task points")
         for n, t in _straight_line_times().items()}
WRONG.update({
    "table4.rank_correlation": (0.0, "finishing times unrelated to the paper's order"),
    "amcl.position_error_p95_m": (0.45, "a filter that loses the robot by half a metre (e.g. odometry alone "
                                        "drifting, or a likelihood field misaligned by one doorway's width)"),
    "service.min_separation": (0.0, "robots blind to each other (planner 'pursuit') drive into one another"),
    "service.collided": (1.0, "robots blind to each other (planner 'pursuit')"),
    "service.pursuit_min_separation": (0.3, "blind robots that never meet: the lanes alone would keep them apart "
                                            "(the paper's claim), and DWA would be doing nothing"),
    "allocation.market_over_optimal_mean": (1.37, "no bidding: the tasks, in queue order, to the free robots in "
                                                  "index order (first-free), over the same sets"),
    "allocation.nearest_over_optimal_mean": (0.97, "an 'optimum' that is not one (any assignment below it)"),
    "allocation.market_advantage": (-0.01, "a market no better than robots picking their nearest task"),
    "service.orders_lost": (1.0, "an order stored only after its 201 was sent (or not in WAL mode): the kill "
                                 "loses it"),
    "service.orders_served_twice": (1.0, "a retried POST with the same key made a second order, or the goal that "
                                         "was ACTIVE at the kill was sent to a robot again after the restart"),
    "dijkstra.max_difference": (0.5, "a Dijkstra that keeps the first distance found (no relaxation)"),
    "dijkstra.map_grid_max_difference": (0.05, "a Dijkstra that skips the diagonal edges (one cell off, or more)"),
    "amcl.final_particles": (5000.0, "no KLD adaptation: M stays at M_max = 5000"),
    "amcl.final_error": (3.5, "converged on a look-alike place of the dining room, 3.5 m along the tables"),
})


def kendall_tau(a, b) -> float:
    """Kendall's τ-a between two equal-length sequences (no ties assumed)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    s = np.sign(a[:, None] - a[None, :]) * np.sign(b[:, None] - b[None, :])
    n = len(a)
    return float(s[np.triu_indices(n, 1)].sum() / (n * (n - 1) / 2))


def _row(rid, kind, quantity, unit, paper, ours):
    return make_row(rid, kind, quantity, unit, paper, ours, CRITERIA[rid])


def table4_rows(run) -> list:
    """The six Table IV rows and the rank correlation, from a :class:`~simulation.ServiceRun`."""
    paper = _table4_paper()
    ours = run.processing_times()
    rows = []
    for name, p in paper.items():
        t = ours.get(name, float("nan"))
        robot = next((r.robot for r in run.records if r.task.name == name), None)
        rows.append(_row(f"table4.{_slug(name)}.processing_time_s", "reproduction",
                         f"time until {name} is done (R{'?' if robot is None else robot + 1}), AMCL + DWA", "s", p,
                         float(t)))
    names = list(paper)
    tau = kendall_tau([paper[n] for n in names], [ours.get(n, np.inf) for n in names])
    rows.append(_row("table4.rank_correlation", "check", "Kendall's tau, our finishing times against the paper's",
                     "1", None, tau))
    return rows


def allocation_study(n_sets: int = ALLOCATION_SETS, seed: int = 0) -> dict:
    """Market, nearest-free and first-free against the optimum over ``n_sets`` random order sets.

    Each set: 3 robots at distinct random points of the floor (task points, the standby point and
    the circle points) and 3 orders of random kind and table; cost = route length (Dijkstra on the
    circle-point graph) from a robot to a task's first point. Returns the (n_sets, 3) ratios
    ``ratios`` (market, nearest-free, first-free over the optimum) and their means."""
    rest = load_restaurant()
    names = list(rest.task_points)
    spots = [rest.task_points[n] for n in names] + [rest.standby] + [(c, k) for k, c in enumerate(rest.circle_points)]
    tables = [n for n in names if n.startswith("table")]
    ends = {"reception": ("reception", None), "meal delivery": ("kitchen", None), "plate retrieval": (None, "kitchen")}
    kinds = list(ends)
    rng = np.random.default_rng(seed)
    ratios = np.empty((n_sets, 3))
    for i in range(n_sets):
        robots = [spots[j] for j in rng.choice(len(spots), 3, replace=False)]
        tasks = []
        for j in range(3):
            kind, table = kinds[rng.integers(3)], tables[rng.integers(len(tables))]
            a, b = ends[kind]
            tasks.append(Task(f"t{j}", kind, a or table, b or table, j))
        cost = np.array([[route(rest, r, t.start)[1] for t in tasks] for r in robots])

        def bid(k, t):
            return cost[k, tasks.index(t)]

        market = sum(b for _, _, b in auction(tasks, range(3), bid))
        nearest = sum(d for _, _, d in nearest_free(tasks, range(3), bid))
        first = sum(cost[k, tasks.index(t)] for k, t in enumerate(sorted(tasks, key=lambda t: t.rank)))
        ratios[i] = np.array([market, nearest, first]) / optimal_assignment(cost)[2]
    return {"ratios": ratios, "market": float(ratios[:, 0].mean()), "nearest": float(ratios[:, 1].mean()),
            "first_free": float(ratios[:, 2].mean())}


#: The runs the last :func:`reproduce` made ("service", "pursuit", "allocation"), for the results
#: page's figures (so that it shows the same runs as its table without running them twice).
LAST_RUNS: dict = {}


def reproduce(quick: bool = False) -> list:
    """Every row (module docstring); ``quick`` changes nothing here (the service runs are seconds)."""
    rest = load_restaurant()
    run = run_service("dwa", localize=True, seed=0)
    LAST_RUNS["service"] = run
    rows = table4_rows(run)
    err = run.extra["localization_error"]
    rows.append(_row("amcl.position_error_p95_m", "check",
                     "95th percentile of |AMCL estimate - truth| over the service, all robots", "m", None,
                     float(np.percentile(err, 95))))
    rows += [
        _row("service.min_separation", "check", "closest approach of two robots' centres", "m", None,
             run.min_separation),
        _row("service.collided", "check", "1 if a robot touched a wall or another robot", "1", None,
             float(run.collided)),
    ]
    blind = run_service("pursuit", localize=False)
    LAST_RUNS["pursuit"] = blind
    rows.append(_row("service.pursuit_min_separation", "check",
                     "closest approach of two robots' centres when they ignore each other", "m", None,
                     blind.min_separation))
    study = allocation_study()
    LAST_RUNS["allocation"] = study
    rows += [
        _row("allocation.market_over_optimal_mean", "check",
             f"market's total route over the optimum, mean of {ALLOCATION_SETS} order sets", "1", None, study["market"]),
        _row("allocation.nearest_over_optimal_mean", "check",
             f"nearest-free's total route over the optimum, mean of {ALLOCATION_SETS} sets", "1", None,
             study["nearest"]),
        _row("allocation.market_advantage", "check", "nearest-free's mean ratio minus the market's", "1", None,
             study["nearest"] - study["market"]),
    ]
    from course_pkg.restaurant.boss import kill_restart_run

    http = kill_restart_run()
    LAST_RUNS["http"] = http
    rows += [
        _row("service.orders_lost", "check",
             f"HTTP Boss node killed (SIGKILL) mid-service and restarted: of {http['accepted']} accepted orders, "
             "lost", "1", None, float(http["lost"])),
        _row("service.orders_served_twice", "check", "the same run: orders a robot was given twice, or duplicated "
             "by a retry", "1", None, float(http["served_twice"])),
    ]
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    w = rest.metric_weights()
    diff = max(float(np.max(np.abs(dijkstra(w, s)[0] - scipy_dijkstra(w, indices=s, directed=False))))
               for s in range(len(w)))
    rows.append(_row("dijkstra.max_difference", "check", "ours against scipy, every source of the circle-point graph",
                     "m", None, diff))
    rows.append(_row("dijkstra.map_grid_max_difference", "check",
                     "ours against scipy on the map grid, from the reception", "m", None, _grid_difference()))
    return rows + amcl_rows()


def _grid_difference() -> float:
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    from course_pkg.restaurant.map_server import GridPlanner

    g = GridPlanner()
    s = g.vertex(load_restaurant().task_points["reception"][0])
    ours = dijkstra(g.graph, s)[0]
    ref = scipy_dijkstra(g.graph, directed=False, indices=s)
    if not np.array_equal(np.isfinite(ours), np.isfinite(ref)):
        return float("inf")
    fin = np.isfinite(ref)
    return float(np.max(np.abs(ours[fin] - ref[fin])))


def amcl_rows(seed: int = 0) -> list:
    """The two global-localization rows (module docstring)."""
    from course_pkg.restaurant.global_localization import run_global_localization

    g = run_global_localization(seed)
    return [
        _row("amcl.final_particles", "check", "KLD-sampling's sample size at the last update (global localization)",
             "1", None, float(g.n_particles[-1])),
        _row("amcl.final_error", "check", "|estimate - truth| at the last update (global localization)", "m", None,
             float(g.error[-1])),
    ]

"""``python -m course_pkg reproduce localization``: Table I and what the paper could not afford.

* ``table1.METHOD.{x,y}_error`` (m), ``table1.METHOD.theta_error_deg``: |true return pose − start pose|
  after one drive of the ~80 m route with the filter in the loop (seed 0), beside the paper's
  Table I; criterion: the paper's bound, 0.1 m and 5°.
* ``montecarlo.METHOD.position_error_p95``: the 95th percentile of the return position error over
  ≥ 20 seeds per scheme (quick: 2); criterion 0.1 m.
* ``odometry_only.position_error``: the median return position error when dead reckoning alone
  steers the robot, same seeds; criterion: above 0.1 m (odometry alone does not meet the bound).
* ``routes.unfinished``: how many filter drives did not get back in time (a drive that does not
  finish has no return pose; its rows report the error where it stopped).
* ``table2.used_les``, ``table2.used_pct``: Table II's logic-element count summed from the paper's
  printed parts, and its share of the EP3C16's 15,408 LEs (``paper_arithmetic``: the erratum).

Every row is ``make_row(id, kind, ..., CRITERIA[id])``; the Table I and Monte Carlo rows are
``check`` rows against the paper's bound (a simulated floor cannot reproduce one lab run's numbers;
the results page says why). A drive that does not finish reports the error where it stopped.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from course_pkg.localization.resampling import METHODS
from course_pkg.report import Criterion, ReproRow, at_most, equals, make_row, within

#: Table I of the paper (experiments): |x| (m), |y| (m), |θ| (deg) of the return pose.
PAPER_TABLE1 = {"multinomial": (0.09, 0.03, 4.1), "stratified": (0.11, 0.01, 4.6),
                "systematic": (0.08, 0.05, 2.9), "residual": (0.08, 0.05, 2.0), "rsr": (0.06, 0.05, 1.9)}
#: The paper's bound on the return error (abstract, section 5.2).
BOUND_POSITION = 0.1
BOUND_HEADING_DEG = 5.0
FULL_SEEDS = 20
QUICK_SEEDS = 2
#: Table II of the paper: logic elements of the hardware blocks and of the software (Nios II).
PAPER_TABLE2_HARDWARE = {"motor motion control": 191, "motor encoder capture": 218, "other": 1456}
PAPER_TABLE2_SOFTWARE = 6073
#: The Cyclone III EP3C16's logic elements (section 5.2), and Table II's printed total and share.
DEVICE_LES = 15408
PAPER_TABLE2_TOTAL = 7938
PAPER_TABLE2_PCT = 51.5


def table2_usage() -> tuple[int, float]:
    """(used LEs, % of the device) summed from Table II's printed parts (the erratum: the header's
    "7938 LEs" is what the design uses, not the device's capacity)."""
    used = sum(PAPER_TABLE2_HARDWARE.values()) + PAPER_TABLE2_SOFTWARE
    return used, 100.0 * used / DEVICE_LES


def _route_drift_m() -> float:
    """What dead reckoning alone drifts over the route (m): its length times the robot model's
    1-sigma wheel-radius error. The wrong value the position criteria must reject."""
    from course_pkg.localization.robot import TriOmniParams
    from course_pkg.localization.world import load_world
    return float(load_world().route_length() * TriOmniParams.from_model().wheel_radius_error_std)


@dataclass(frozen=True)
class RunSummary:
    """The few numbers of one drive that a sweep keeps (small enough to send between processes)."""

    method: str
    seed: int
    return_error: tuple          # (x m, y m, θ rad)
    finished: bool
    distance: float
    max_estimate_error: float    # max |estimate − truth| in the plane along the route (m)
    fallbacks: int

    @property
    def position_error(self) -> float:
        return float(np.hypot(self.return_error[0], self.return_error[1]))


def summarize(result) -> RunSummary:
    """The :class:`RunSummary` of a :class:`~course_pkg.localization.simulate.RouteResult`."""
    e = result.estimate_error
    return RunSummary(result.method, int(result.seed), tuple(float(v) for v in result.return_error),
                      bool(result.finished), float(result.distance),
                      float(np.max(np.hypot(e[:, 0], e[:, 1]))) if len(e) else 0.0, int(result.fallbacks))


def _one(args) -> RunSummary:
    from course_pkg.localization.simulate import run_route

    method, seed, max_time = args
    return summarize(run_route(method, seed, max_time=max_time))


def sweep(methods=METHODS + ("odometry",), seeds=range(QUICK_SEEDS), processes: int | None = 1,
          max_time: float = 400.0, progress: bool = False, executor=None) -> list[RunSummary]:
    """Drive the route for every (method, seed); ``processes`` > 1 runs them in parallel, or
    ``executor`` (a :class:`concurrent.futures.Executor`, e.g. :func:`course_pkg.parallel.executor`
    on a Dask cluster) does.

    Results are the same whatever ``processes`` is (every run is seeded on its own).
    """
    jobs = [(m, int(s), float(max_time)) for s in seeds for m in methods]
    bar = None
    if progress:
        from course_pkg.progress import progress
        bar = progress(total=len(jobs), desc="route runs")
    out = []
    if executor is not None:
        for res in executor.map(_one, jobs):
            out.append(res)
            bar is not None and bar.update(1)
    elif processes is None or processes > 1:
        with ProcessPoolExecutor(max_workers=processes) as pool:
            for res in pool.map(_one, jobs):
                out.append(res)
                bar is not None and bar.update(1)
    else:
        for job in jobs:
            out.append(_one(job))
            bar is not None and bar.update(1)
    if bar is not None:
        bar.close()
    return out


def reproduce(quick: bool = False, *, seeds: int | None = None, processes: int | None = None,
              max_time: float = 400.0, executor=None) -> list[ReproRow]:
    """The chapter's rows (ids fixed by issue 4). ``quick``: 2 seeds per scheme instead of 20.

    ``seeds``, ``processes``, ``max_time`` override the defaults (the tests use a tiny version).
    """
    n = seeds if seeds is not None else (QUICK_SEEDS if quick else FULL_SEEDS)
    if processes is None:
        processes = max(1, min(os.cpu_count() or 1, 8))
    runs = sweep(METHODS + ("odometry",), range(n), processes=processes, max_time=max_time, executor=executor)
    return rows_from_runs(runs)


_POSITION = at_most(BOUND_POSITION, "m (the paper's bound)")
_HEADING = at_most(BOUND_HEADING_DEG, "deg (the paper's bound)")

#: Row id -> the criterion its number must meet (the results page explains each).
CRITERIA: dict[str, Criterion] = {
    **{f"table1.{m}.{q}": (_HEADING if q == "theta_error_deg" else _POSITION)
       for m in METHODS for q in ("x_error", "y_error", "theta_error_deg")},
    **{f"montecarlo.{m}.position_error_p95": _POSITION for m in METHODS},
    "odometry_only.position_error": Criterion(f"> {BOUND_POSITION:g} m (odometry alone misses the bound)",
                                              lambda v: v > BOUND_POSITION),
    "routes.unfinished": equals(0),
    "table2.used_les": equals(PAPER_TABLE2_TOTAL),
    "table2.used_pct": within(PAPER_TABLE2_PCT, abs_tol=0.05),
}

_DRIFT = _route_drift_m()
#: Row id -> (value, the wrong implementation that gives it): every criterion must reject it.
WRONG: dict[str, tuple[float, str]] = {
    **{f"table1.{m}.{q}": ((360.0, "heading error not wrapped after the closed loop (a full turn)")
                           if q == "theta_error_deg" else
                           (_DRIFT, "no correction step: dead reckoning's 1 % wheel-radius drift over the route"))
       for m in METHODS for q in ("x_error", "y_error", "theta_error_deg")},
    **{f"montecarlo.{m}.position_error_p95":
       (_DRIFT, "no correction step: dead reckoning's 1 % wheel-radius drift over the route") for m in METHODS},
    "odometry_only.position_error": (0.0, "dead reckoning fed the simulator's true pose"),
    "routes.unfinished": (1, "one filter drive that times out before it is back at the start"),
    "table2.used_les": (15408, "the total row's first column (the device's capacity) read as used"),
    "table2.used_pct": (100.0, "the header's 7938 LEs taken as the device's capacity"),
}


def table2_rows() -> list[ReproRow]:
    """Table II, from the paper's printed numbers alone (``paper_arithmetic``)."""
    used, pct = table2_usage()
    return [make_row("table2.used_les", "paper_arithmetic", "LEs used: hardware blocks + software (Table II)",
                     "LE", PAPER_TABLE2_TOTAL, used, CRITERIA["table2.used_les"]),
            make_row("table2.used_pct", "paper_arithmetic", f"share of the EP3C16's {DEVICE_LES} LEs (Table II)",
                     "%", PAPER_TABLE2_PCT, pct, CRITERIA["table2.used_pct"])]


def rows_from_runs(runs: list[RunSummary]) -> list[ReproRow]:
    """The reproduce rows computed from a :func:`sweep` (seed 0 is the Table I run), then Table II."""
    by = {}
    for r in runs:
        by.setdefault(r.method, []).append(r)
    rows = []

    def add(id_, kind, quantity, unit, paper, ours):
        rows.append(make_row(id_, kind, quantity, unit, paper, ours, CRITERIA[id_]))

    for m in METHODS:
        first = min(by[m], key=lambda r: r.seed)
        ex, ey, eth = abs(first.return_error[0]), abs(first.return_error[1]), abs(np.degrees(first.return_error[2]))
        px, py, pth = PAPER_TABLE1[m]
        note = "" if first.finished else " (route not finished in time: error where it stopped)"
        add(f"table1.{m}.x_error", "check", f"|x| of the return pose error, {m}, seed {first.seed}{note}", "m", px, ex)
        add(f"table1.{m}.y_error", "check", f"|y| of the return pose error, {m}, seed {first.seed}{note}", "m", py, ey)
        add(f"table1.{m}.theta_error_deg", "check", f"|theta| of the return pose error, {m}, seed {first.seed}{note}",
            "deg", pth, eth)
    for m in METHODS:
        pos = np.array([r.position_error for r in by[m]])
        unfinished = sum(not r.finished for r in by[m])
        note = f" ({unfinished} not finished in time)" if unfinished else ""
        add(f"montecarlo.{m}.position_error_p95", "check",
            f"95th percentile of the return position error over {len(pos)} seeds, {m}{note}", "m", None,
            float(np.percentile(pos, 95)))
    odo = np.array([r.position_error for r in by["odometry"]])
    add("odometry_only.position_error", "check",
        f"median return position error, dead reckoning alone, over {len(odo)} seeds", "m", None, float(np.median(odo)))
    filter_runs = [r for m in METHODS for r in by[m]]
    add("routes.unfinished", "check", f"filter drives not back at the start in time (of {len(filter_runs)})", "1",
        None, sum(not r.finished for r in filter_runs))
    return rows + table2_rows()

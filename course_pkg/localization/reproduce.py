"""``python -m course_pkg reproduce localization``: Table I and what the paper could not afford.

* ``table1.METHOD.{x,y}_error`` (m), ``table1.METHOD.theta_error_deg``: |true return pose − start pose|
  after one drive of the ~80 m route with the filter in the loop (seed 0), beside the paper's
  Table I; criterion: the paper's bound, 0.1 m and 5°.
* ``montecarlo.METHOD.position_error_p95``: the 95th percentile of the return position error over
  ≥ 20 seeds per scheme (quick: 2); criterion 0.1 m.
* ``odometry_only.position_error``: the median return position error when dead reckoning alone
  steers the robot, same seeds; criterion: above 0.1 m (odometry alone does not meet the bound).
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from course_pkg.localization.resampling import METHODS
from course_pkg.report import ReproRow

#: Table I of the paper (experiments): |x| (m), |y| (m), |θ| (deg) of the return pose.
PAPER_TABLE1 = {"multinomial": (0.09, 0.03, 4.1), "stratified": (0.11, 0.01, 4.6),
                "systematic": (0.08, 0.05, 2.9), "residual": (0.08, 0.05, 2.0), "rsr": (0.06, 0.05, 1.9)}
#: The paper's bound on the return error (abstract, section 5.2).
BOUND_POSITION = 0.1
BOUND_HEADING_DEG = 5.0
FULL_SEEDS = 20
QUICK_SEEDS = 2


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


def rows_from_runs(runs: list[RunSummary]) -> list[ReproRow]:
    """The reproduce rows computed from a :func:`sweep` (seed 0 is the Table I run)."""
    by = {}
    for r in runs:
        by.setdefault(r.method, []).append(r)
    rows = []
    for m in METHODS:
        first = min(by[m], key=lambda r: r.seed)
        ex, ey, eth = abs(first.return_error[0]), abs(first.return_error[1]), abs(np.degrees(first.return_error[2]))
        px, py, pth = PAPER_TABLE1[m]
        note = "" if first.finished else " (route not finished in time)"
        rows += [
            ReproRow(f"table1.{m}.x_error", f"|x| of the return pose error, {m}, seed {first.seed}{note}", "m",
                     px, float(ex), f"<= {BOUND_POSITION} m", bool(ex <= BOUND_POSITION and first.finished)),
            ReproRow(f"table1.{m}.y_error", f"|y| of the return pose error, {m}, seed {first.seed}{note}", "m",
                     py, float(ey), f"<= {BOUND_POSITION} m", bool(ey <= BOUND_POSITION and first.finished)),
            ReproRow(f"table1.{m}.theta_error_deg", f"|theta| of the return pose error, {m}, seed {first.seed}{note}",
                     "deg", pth, float(eth), f"<= {BOUND_HEADING_DEG} deg", bool(eth <= BOUND_HEADING_DEG and first.finished)),
        ]
    for m in METHODS:
        pos = np.array([r.position_error for r in by[m]])
        done = all(r.finished for r in by[m])
        p95 = float(np.percentile(pos, 95))
        rows.append(ReproRow(f"montecarlo.{m}.position_error_p95",
                             f"95th percentile of the return position error over {len(pos)} seeds, {m}", "m",
                             None, p95, f"<= {BOUND_POSITION} m", bool(p95 <= BOUND_POSITION and done)))
    odo = np.array([r.position_error for r in by["odometry"]])
    med = float(np.median(odo))
    rows.append(ReproRow("odometry_only.position_error",
                         f"median return position error, dead reckoning alone, over {len(odo)} seeds", "m",
                         None, med, f"> {BOUND_POSITION} m (odometry alone misses the bound)", bool(med > BOUND_POSITION)))
    return rows

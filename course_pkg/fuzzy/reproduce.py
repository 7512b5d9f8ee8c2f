"""``python -m course_pkg reproduce fuzzy``: Tables III-VI, control energy, a fair PID, a Monte Carlo.

Three controllers (``course_pkg.fuzzy.experiments``): the fuzzy one; the paper's PID, read as
section III.B describes it (two wheel-speed loops, K_P 5, K_I 250, K_D 5 on a command in percent
of 12 V, under an outer distance or path law); and a PID tuned for our robot (displacement error
to voltage, anti-windup), tuned on held-out seeds and scored on tracking error + overshoot +
collisions. For TABLE in table3 (the straight line), table4, table5, table6 (target cases 1-3):

* ``TABLE.fuzzy.tracking_error_cm``, ``TABLE.pid.tracking_error_cm`` (reproduction) — the nominal
  robot (seed 0) beside the paper's number; criterion: within a factor of 2 of it, either way
  (:data:`BAND`; why on the results page).
* ``TABLE.claim.pid_over_fuzzy`` (check) — our PID's error over the fuzzy one's; the paper's
  claim is > 1 (the fuzzy controller is the more accurate).
* ``TABLE.energy.fuzzy_over_pid`` (check) — Σu²T, fuzzy over the paper's PID; the paper's claim
  is < 1 ("the PID consumes more control energy").
* ``montecarlo.TABLE.KIND.collided_seeds`` (check), KIND fuzzy, pid, pid_tuned — in how many of
  the Monte Carlo seeds (20; quick: 5) the robot touches the object or the wall; criterion 0.
* ``eq3.turn_rate_ratio`` (check) — the turn rate pymunk finds for a body driven only through its
  two wheel contacts, over eq. (3)'s with b; within 2 % of 1 (``h`` = the 30 cm height: 0.83).
* ``anticollision.*`` (check) — section IV.C over 10 seeds (quick: 3), see
  :func:`anticollision_rows`.

Seeds 0..N−1 are the reporting seeds (0 the nominal robot, ``models/fuzzy_robot.json``);
:data:`~course_pkg.fuzzy.experiments.TUNING_SEEDS` are held out for the tuning.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from course_pkg.fuzzy.anticollision import AvoidanceController, goal_seeking_rules, run_anticollision
from course_pkg.fuzzy.experiments import (LINE, QUICK_TUNING_GRID, TARGET_CASES, TUNING_GRID, TUNING_SEEDS,
                                          make_law, run_job, tune_pid)
from course_pkg.fuzzy.robot import RobotParams, kinematics_step, wheel_contact_turn_rate
from course_pkg.progress import progress
from course_pkg.report import Criterion, ReproRow, between, equals, make_row, within

FULL_SEEDS = 20
QUICK_SEEDS = 5
AVOID_SEEDS = 10
QUICK_AVOID_SEEDS = 3
#: The controllers of the Monte Carlo table.
MC_KINDS = ("fuzzy", "pid", "pid_tuned")
#: Reproduction band: ours within a factor BAND of the paper's value, either way.
BAND = 2.0
#: The robot's height (m, section II.A): the "h" of eq. (3) as printed, if read literally.
HEIGHT = 0.30

TABLES = {"table3": ("line", None), "table4": ("target", "case1"), "table5": ("target", "case2"),
          "table6": ("target", "case3")}


def paper_errors(table: str) -> tuple[float, float]:
    """The paper's (fuzzy, PID) tracking errors (cm) of ``table``."""
    if table not in TABLES:
        raise ValueError(f"table must be one of {', '.join(TABLES)}, got {table!r}")
    job, case = TABLES[table]
    return LINE["paper"] if job == "line" else TARGET_CASES[case]["paper"]


def _band(paper: float) -> Criterion:
    c = between(paper / BAND, paper * BAND)
    return Criterion(f"within a factor {BAND:g} of the paper's {paper:g} ({c.text})", c.test)


def _build_criteria() -> dict:
    crit = {}
    for t in TABLES:
        pf, pp = paper_errors(t)
        crit[f"{t}.fuzzy.tracking_error_cm"] = _band(pf)
        crit[f"{t}.pid.tracking_error_cm"] = _band(pp)
        crit[f"{t}.claim.pid_over_fuzzy"] = Criterion("> 1 (the paper: fuzzy more accurate)", lambda v: v > 1)
        crit[f"{t}.energy.fuzzy_over_pid"] = Criterion("< 1 (the paper: the PID uses more energy)", lambda v: v < 1)
        for k in MC_KINDS:
            crit[f"montecarlo.{t}.{k}.collided_seeds"] = equals(0)
    crit["eq3.turn_rate_ratio"] = Criterion("within ±2 % of 1 (eq. 3 with b)", within(1.0, rel=0.02).test)
    crit["anticollision.reached_goal_fraction"] = equals(1)
    crit["anticollision.min_clearance"] = Criterion("> 0.05 m", lambda v: v > 0.05)
    crit["anticollision.goal_seeking_collides"] = equals(1)
    return crit


#: Every row's criterion, by row id.
CRITERIA = _build_criteria()

_POSITION_READING = "the paper's gains read as one position-to-voltage PID (main before issue 14)"
_FLIPPED = "the controller's output sign flipped: the robot drives away from its target"
#: What a wrong implementation gives, per row: (value, which implementation).
WRONG = {
    "table3.fuzzy.tracking_error_cm": (33.2, _FLIPPED + " (steers into the wall)"),
    "table4.fuzzy.tracking_error_cm": (1027.0, _FLIPPED),
    "table5.fuzzy.tracking_error_cm": (942.0, _FLIPPED),
    "table6.fuzzy.tracking_error_cm": (1045.0, _FLIPPED),
    "table3.pid.tracking_error_cm": (20.9, _POSITION_READING + ": hits the wall"),
    "table4.pid.tracking_error_cm": (19.9, _POSITION_READING + ": hits the object"),
    "table5.pid.tracking_error_cm": (32.8, _POSITION_READING + ": overshoots 1.4 m"),
    "table6.pid.tracking_error_cm": (0.0, "the error scored on the ranger's target reading, not the true pose"),
    "eq3.turn_rate_ratio": (HEIGHT / 0.36, "eq. (3) as printed, h read as the robot's 30 cm height"),
    "anticollision.reached_goal_fraction": (0.0, "the IR rules removed (goal seeking only)"),
    "anticollision.min_clearance": (0.0, "a run that touches the L"),
    "anticollision.goal_seeking_collides": (0.0, "the L out of the goal-seeking robot's way"),
}
for _t in TABLES:
    WRONG[f"{_t}.claim.pid_over_fuzzy"] = (1.2715 / 8.8298, "the ratio taken upside down (fuzzy over PID)")
    WRONG[f"{_t}.energy.fuzzy_over_pid"] = (1.2, "the ratio taken upside down (PID over fuzzy)")
    for _k in MC_KINDS:
        WRONG[f"montecarlo.{_t}.{_k}.collided_seeds"] = (
            5.0, "a PID tuned on its reporting seed, as on main (5 of 20 case-3 seeds touched)")


def turn_rate_ratio(v_right: float = 0.5, v_left: float = 0.3, params: RobotParams | None = None,
                    wheel_base: float | None = None) -> float:
    """pymunk's measured turn rate of a body driven through its wheel contacts
    (:func:`~course_pkg.fuzzy.robot.wheel_contact_turn_rate`, wheels b apart) over eq. (3)'s with
    ``wheel_base`` (default b; :data:`HEIGHT` gives the printed ``h`` read literally)."""
    p = params or RobotParams.from_model()
    measured = wheel_contact_turn_rate(v_right, v_left, p.wheel_base, p.mass, (p.length, p.width))
    predicted = kinematics_step([0.0, 0.0, 0.0], v_right, v_left, 1.0, wheel_base or p.wheel_base)[2]
    return float(measured / predicted)


def _one(args):
    table, kind, seed, gains = args
    job, case = TABLES[table]
    law = make_law(kind, job, **(gains or {}))
    r = run_job(job, law, seed, case)
    # distance of the front bumper from the target *point* (x and y); the rows use the error
    # along the axis (experiments' definition); this is shown beside it, never scored
    dist = (float(np.hypot(r.extra["final_front"][0] - TARGET_CASES[case]["target"], r.extra["final_front"][1]))
            if job == "target" else r.tracking_error)
    return {"error_cm": 100 * r.tracking_error, "overshoot_cm": 100 * r.overshoot, "collided": bool(r.collided),
            "energy": r.energy, "distance_cm": 100 * dist}


def study(quick: bool = False, *, seeds: int | None = None, gains: dict | None = None,
          executor=None, show_progress: bool = False) -> dict:
    """Every run behind the rows: ``{"gains", "nominal", "montecarlo", "seeds", "eq3"}``.

    ``gains`` ({"target": {...}, "line": {...}}) skips the tuning (tests); otherwise the PID is
    tuned on :data:`TUNING_SEEDS` (quick: the first, on the small grid). ``nominal[table][kind]``
    and ``montecarlo[table][kind]`` (lists over seeds 0..N−1) hold error_cm, overshoot_cm,
    collided, energy, distance_cm; ``nominal`` also has kind "pid_position". ``executor``
    spreads the work; without one, the full run makes a process pool of every core.
    ``show_progress``: a progress bar over the runs (in-process runs only).
    """
    n = seeds if seeds is not None else (QUICK_SEEDS if quick else FULL_SEEDS)
    own = None
    if executor is None and not quick:
        executor = own = ProcessPoolExecutor(max_workers=os.cpu_count() or 1)
    try:
        if gains is None:
            grid = QUICK_TUNING_GRID if quick else TUNING_GRID
            tseeds = TUNING_SEEDS[:1] if quick else TUNING_SEEDS
            gains = {job: tune_pid(job, grid[job], tseeds, executor)[0] for job in ("target", "line")}
        tasks = [(t, k, 0, gains[TABLES[t][0]] if k == "pid_tuned" else None)
                 for t in TABLES for k in MC_KINDS + ("pid_position",)]
        tasks += [(t, k, s, gains[TABLES[t][0]] if k == "pid_tuned" else None)
                  for t in TABLES for k in MC_KINDS for s in range(1, n)]
        if executor is not None:
            results = list(executor.map(_one, tasks))
        else:
            results = [_one(a) for a in progress(tasks, desc="fuzzy runs", disable=not show_progress)]
    finally:
        if own is not None:
            own.shutdown()
    nominal = {t: {} for t in TABLES}
    mc = {t: {k: [] for k in MC_KINDS} for t in TABLES}
    for (t, k, s, _), res in zip(tasks, results):
        if s == 0 and k not in nominal[t]:
            nominal[t][k] = res
        else:
            mc[t][k].append(res)
    for t in TABLES:                       # seed 0 is both the nominal run and the first MC seed
        for k in MC_KINDS:
            mc[t][k].insert(0, nominal[t][k])
    return {"gains": gains, "nominal": nominal, "montecarlo": mc, "seeds": n,
            "eq3": {"b": turn_rate_ratio(), "h": turn_rate_ratio(wheel_base=HEIGHT)}}


def rows_from_study(st: dict, avoid_seeds: int) -> list[ReproRow]:
    """The rows (module docstring) of a :func:`study`, then :func:`anticollision_rows`."""
    rows = []
    n = st["seeds"]
    for t, (job, _) in TABLES.items():
        pf, pp = paper_errors(t)
        nom = st["nominal"][t]
        e_f, e_p = nom["fuzzy"]["error_cm"], nom["pid"]["error_cm"]
        rid = f"{t}.fuzzy.tracking_error_cm"
        rows.append(make_row(rid, "reproduction", f"tracking error, fuzzy controller, {job}", "cm", pf, e_f,
                             CRITERIA[rid]))
        rid = f"{t}.pid.tracking_error_cm"
        rows.append(make_row(rid, "reproduction", f"tracking error, the paper's PID (wheel-speed loops), {job}",
                             "cm", pp, e_p, CRITERIA[rid]))
        rid = f"{t}.claim.pid_over_fuzzy"
        rows.append(make_row(rid, "check", "tracking error, paper's PID over fuzzy", "1", None,
                             e_p / max(e_f, 1e-9), CRITERIA[rid]))
        rid = f"{t}.energy.fuzzy_over_pid"
        rows.append(make_row(rid, "check", "control energy Σu²T, fuzzy over the paper's PID", "1", None,
                             nom["fuzzy"]["energy"] / nom["pid"]["energy"], CRITERIA[rid]))
    for t in TABLES:
        for k in MC_KINDS:
            rid = f"montecarlo.{t}.{k}.collided_seeds"
            hits = sum(r["collided"] for r in st["montecarlo"][t][k])
            rows.append(make_row(rid, "check", f"seeds of {n} touching the object or wall, {k}", "1", None, hits,
                                 CRITERIA[rid]))
    rows.append(make_row("eq3.turn_rate_ratio", "check",
                         "turn rate of pymunk's wheel-driven body over eq. (3)'s with b", "1", None, st["eq3"]["b"],
                         CRITERIA["eq3.turn_rate_ratio"]))
    return rows + anticollision_rows(avoid_seeds)


def reproduce(quick: bool = False, *, seeds: int | None = None, gains: dict | None = None,
              executor=None) -> list[ReproRow]:
    """Every row (module docstring). ``quick``: 5 Monte Carlo seeds and the small tuning grid.
    ``seeds`` and ``gains`` (skipping the tuning) are for the tests. ``executor`` (e.g.
    :func:`course_pkg.parallel.executor` on a Dask scheduler: ``reproduce fuzzy --scheduler``)
    runs the tuning and the Monte Carlo; the rows do not depend on it."""
    st = study(quick, seeds=seeds, gains=gains, executor=executor)
    return rows_from_study(st, QUICK_AVOID_SEEDS if quick or seeds is not None else AVOID_SEEDS)


def summary(st: dict) -> list[dict]:
    """The Monte Carlo table: per table and controller, the median and 95th percentile of the
    tracking error (cm), the 95th percentiles of the overshoot and of the distance from the target
    point (cm), the collided seeds and the median energy (V² s)."""
    out = []
    for t in TABLES:
        for k in MC_KINDS:
            runs = st["montecarlo"][t][k]
            err = np.array([r["error_cm"] for r in runs])
            out.append({"table": t, "controller": k, "error_median_cm": float(np.median(err)),
                        "error_p95_cm": float(np.percentile(err, 95)),
                        "overshoot_p95_cm": float(np.percentile([r["overshoot_cm"] for r in runs], 95)),
                        "distance_p95_cm": float(np.percentile([r["distance_cm"] for r in runs], 95)),
                        "collided": int(sum(r["collided"] for r in runs)),
                        "energy_median": float(np.median([r["energy"] for r in runs]))})
    return out


def anticollision_rows(n: int) -> list[ReproRow]:
    """The three ``anticollision.*`` rows over seeds 0..n−1: the share reaching the goal round the
    L untouched (= 1, the paper's photos), the least body-to-wall distance (> 5 cm), and the share
    hitting the L when steered to the goal with the IR rules removed (= 1: the L is in the way)."""
    runs = [run_anticollision(s) for s in range(n)]
    naive = AvoidanceController(rules=goal_seeking_rules())
    blocked = [run_anticollision(s, controller=naive).collided for s in range(n)]
    ok = float(np.mean([r.reached_goal and not r.collided for r in runs]))
    clear = float(min(r.min_clearance for r in runs))
    hit = float(np.mean(blocked))
    return [
        make_row("anticollision.reached_goal_fraction", "check",
                 f"share of {n} seeds reaching the goal round the L untouched", "1", None, ok,
                 CRITERIA["anticollision.reached_goal_fraction"]),
        make_row("anticollision.min_clearance", "check", f"least body-to-wall distance over {n} runs", "m", None,
                 clear, CRITERIA["anticollision.min_clearance"]),
        make_row("anticollision.goal_seeking_collides", "check",
                 f"share of {n} seeds hitting the L when steered to the goal without the IR rules", "1", None, hit,
                 CRITERIA["anticollision.goal_seeking_collides"]),
    ]

"""``python -m course_pkg reproduce fuzzy``: Tables III-VI, control energy, a fair PID, a Monte Carlo.

For TABLE in table3 (the straight line) and table4, table5, table6 (target cases 1-3):

* ``TABLE.fuzzy.tracking_error_cm`` — the fuzzy controller; criterion: below the PID's, the
  paper's ordering.
* ``TABLE.pid.tracking_error_cm`` — the PID with the paper's gains (K_P 5, K_I 250, K_D 5, read as
  V/m, V/(m s), V s/m); criterion: above the fuzzy controller's.
* ``TABLE.pid_tuned.tracking_error_cm`` — what the paper could not show: a PID tuned on a grid for
  the same runs, with anti-windup (the fair baseline); criterion: it beats the paper-gain PID.
* ``TABLE.energy.fuzzy_over_pid`` — Σu²T of the fuzzy run over the paper-gain PID's; criterion
  < 1 ("the PID consumes more control energy").
* ``montecarlo.TABLE.fuzzy.p95_cm`` and ``montecarlo.TABLE.pid_tuned.p95_cm`` — 95th percentile of
  the tracking error over 20 seeds (quick: 3), each seed with its own sensor noise and its own
  left/right motor mismatch drawn from U(−5 %, 5 %); criterion: within the paper's fuzzy error
  for that table (as accurate as the paper's controller on the paper's robot).
* ``anticollision.reached_goal_fraction`` — the share of seeds (10; quick: 3) in which the robot
  goes round the L of section IV.C to the goal without touching it; criterion = 1 (the paper's
  photos: "doesn't hit the wall").
* ``anticollision.min_clearance`` (m) — the least body-to-wall distance over those runs; > 0.05 m.
* ``anticollision.goal_seeking_collides`` — the share of seeds in which the same robot, steered
  to the goal with the IR rules removed, hits the L; criterion = 1 (the obstacle is in the way).

Seed 0 is the nominal robot (``models/fuzzy_robot.json``), used for the table rows.
"""

from __future__ import annotations

import numpy as np

from course_pkg.fuzzy.anticollision import AvoidanceController, goal_seeking_rules, run_anticollision
from course_pkg.fuzzy.experiments import LINE, TARGET_CASES, make_law, run_line, run_target, tune_pid
from course_pkg.fuzzy.robot import RobotParams
from course_pkg.report import ReproRow

FULL_SEEDS = 20
QUICK_SEEDS = 3
AVOID_SEEDS = 10
#: Range of the drawn left/right motor mismatch in the Monte Carlo.
MISMATCH_RANGE = 0.05

TABLES = {"table3": ("line", None), "table4": ("target", "case1"), "table5": ("target", "case2"),
          "table6": ("target", "case3")}


def paper_errors(table: str) -> tuple[float, float]:
    """The paper's (fuzzy, PID) tracking errors (cm) of ``table``."""
    job, case = TABLES[table]
    return LINE["paper"] if job == "line" else TARGET_CASES[case]["paper"]


def run_table(table: str, kind: str, seed: int = 0, params: RobotParams | None = None, gains: dict | None = None):
    """One run of ``table`` with controller ``kind`` ("fuzzy", "pid": the paper's gains, or
    "pid_tuned": ``gains`` with anti-windup)."""
    if table not in TABLES:
        raise ValueError(f"table must be one of {', '.join(TABLES)}, got {table!r}")
    job, case = TABLES[table]
    if kind == "pid_tuned":
        if gains is None:
            raise ValueError("gains are needed for kind 'pid_tuned'")
        law = make_law("pid", job, **gains)
        law.anti_windup = True
    else:
        law = make_law(kind, job)
    if job == "line":
        return run_line(law, seed, params)
    return run_target(case, law, seed, params=params)


def seed_params(seed: int) -> RobotParams:
    """The robot of Monte Carlo seed ``seed``: seed 0 nominal, others with a drawn motor mismatch."""
    if seed == 0:
        return RobotParams.from_model()
    m = np.random.default_rng([seed, 7]).uniform(-MISMATCH_RANGE, MISMATCH_RANGE)
    return RobotParams.from_model(motor_gain_mismatch=float(m))


def reproduce(quick: bool = False, *, seeds: int | None = None, gains: dict | None = None) -> list[ReproRow]:
    """Every row (module docstring). ``quick``: 3 Monte Carlo seeds instead of 20. ``seeds`` and
    ``gains`` ({"target": {...}, "line": {...}}, skipping the tuning) are for the tests."""
    n = seeds if seeds is not None else (QUICK_SEEDS if quick else FULL_SEEDS)
    gains = gains or {job: tune_pid(job)[0] for job in ("target", "line")}
    rows = []
    for table, (job, _) in TABLES.items():
        pf, pp = paper_errors(table)
        fz = run_table(table, "fuzzy")
        pid = run_table(table, "pid")
        tuned = run_table(table, "pid_tuned", gains=gains[job])
        e_f, e_p, e_t = (100 * r.tracking_error for r in (fz, pid, tuned))
        crash = (" (hit the wall)" if job == "line" else " (hit the object)") if pid.collided else ""
        g = gains[job]
        rows += [
            ReproRow(f"{table}.fuzzy.tracking_error_cm", f"tracking error, fuzzy controller, {job}", "cm", pf, e_f,
                     "< the paper-gain PID's", bool(e_f < e_p and not fz.collided)),
            ReproRow(f"{table}.pid.tracking_error_cm", f"tracking error, PID with the paper's gains{crash}", "cm", pp,
                     e_p, "> the fuzzy controller's", bool(e_p > e_f)),
            ReproRow(f"{table}.pid_tuned.tracking_error_cm",
                     f"tracking error, grid-tuned PID (K_P {g['kp']:g}, K_I {g['ki']:g}, K_D {g['kd']:g}, anti-windup)",
                     "cm", None, e_t, "< the paper-gain PID's", bool(e_t < e_p and not tuned.collided)),
            ReproRow(f"{table}.energy.fuzzy_over_pid", "control energy Σu²T, fuzzy over paper-gain PID", "1", None,
                     fz.energy / pid.energy, "< 1", bool(fz.energy < pid.energy)),
        ]
    for table, (job, _) in TABLES.items():
        bound = paper_errors(table)[0]
        for kind in ("fuzzy", "pid_tuned"):
            errs = []
            collided = False
            for s in range(n):
                r = run_table(table, kind, s, seed_params(s), gains=gains[job])
                errs.append(100 * r.tracking_error)
                collided |= r.collided
            p95 = float(np.percentile(errs, 95))
            rows.append(ReproRow(f"montecarlo.{table}.{kind}.p95_cm",
                                 f"95th percentile of the tracking error over {n} seeds (noise, motor mismatch), {kind}",
                                 "cm", None, p95, f"<= {bound} cm (the paper's fuzzy error), no collision",
                                 bool(p95 <= bound and not collided)))
    return rows + anticollision_rows(QUICK_SEEDS if quick else AVOID_SEEDS)


def anticollision_rows(n: int) -> list[ReproRow]:
    """The three ``anticollision.*`` rows over seeds 0..n−1 (module docstring)."""
    runs = [run_anticollision(s) for s in range(n)]
    naive = AvoidanceController(rules=goal_seeking_rules())
    blocked = [run_anticollision(s, controller=naive).collided for s in range(n)]
    ok = float(np.mean([r.reached_goal and not r.collided for r in runs]))
    clear = float(min(r.min_clearance for r in runs))
    hit = float(np.mean(blocked))
    return [
        ReproRow("anticollision.reached_goal_fraction", f"share of {n} seeds reaching the goal round the L untouched",
                 "1", None, ok, "= 1", ok == 1.0),
        ReproRow("anticollision.min_clearance", f"least body-to-wall distance over {n} runs", "m", None, clear,
                 "> 0.05 m", clear > 0.05),
        ReproRow("anticollision.goal_seeking_collides",
                 f"share of {n} seeds hitting the L when steered to the goal without the IR rules", "1", None, hit,
                 "= 1", hit == 1.0),
    ]

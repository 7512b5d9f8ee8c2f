"""Exercises of the fuzzy chapter (notebook ``fuzzy``): the robot's kinematics, the Sugeno
controller's pieces, the PID it is compared with, the infrared ranger's calibration, the
anti-collision system's sums and decision, each checked against the package's reference on edge
cases first, then seeded random inputs.

The controllers are stateful objects in the package (:class:`~course_pkg.fuzzy.pid.PID`,
:class:`~course_pkg.fuzzy.sugeno.SugenoController`); the student writes plain functions, so the
references here are thin wrappers that build the package's object and call it.
"""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.fuzzy.anticollision import (AVOIDANCE_TIME_LIMIT, GOAL, GOAL_TOLERANCE, MIRRORED_OBSTACLE, OBSTACLE,
                                            AvoidanceController, avoidance_voltages, run_avoidance, side_sums)
from course_pkg.fuzzy.pid import PID
from course_pkg.fuzzy.robot import Infrared, calibrate_infrared, kinematics_step
from course_pkg.fuzzy.sugeno import SugenoController, triangle_memberships
from course_pkg.validation import as_float_array

B = 0.36                        # the chapter's wheel base b (m), models/fuzzy_robot.json
DT = 0.1                        # the control period T (s): the I90 streams its sensors at 10 Hz
Z = (-12.0, -6.0, 0.0, 6.0, 12.0)          # the target controller's singletons (V)
Z_SKEW = (-10.0, -4.0, 0.0, 3.0, 9.0)      # unequal steps: a misplaced table entry shows
U = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])  # the set centres as fractions of the range
_INFRARED = Infrared()


def sugeno_output(e, de, e_range, de_range, outputs):
    """Reference: V (V) of the 25-rule zero-order Sugeno controller (product AND, Table II) with set
    centres (−1, −½, 0, ½, 1) × ``e_range`` (m) and × ``de_range`` (m/s) and singletons ``outputs``
    (5,) z_NB..z_PB (V)."""
    return SugenoController(e_range=e_range, de_range=de_range, outputs=tuple(outputs))(e, de)


def pid_voltages(errors, kp, ki, kd, period, limit):
    """Reference: the voltages (N,) of the discrete PID of eq. (6) (:class:`PID`, no anti-windup),
    started fresh and fed the displacement errors ``errors`` (N,) (m) one per period (s)."""
    e = as_float_array("errors", errors, (None,))
    pid = PID(kp=kp, ki=ki, kd=kd, period=period, limit=limit, anti_windup=False)
    return np.array([pid(float(x)) for x in e], dtype=float)


def ir_distance(voltage, calibration_distances, calibration_voltages):
    """Reference: Fig. 7 from a calibration, the distance (m) each ``voltage`` (V) stands for on the
    curve V = k / (d + d0) fitted to the samples (``calibration_distances`` (N,) m,
    ``calibration_voltages`` (N,) V) by least squares of 1/V on d, clipped to the calibrated range
    (:func:`~course_pkg.fuzzy.robot.calibrate_infrared`)."""
    return calibrate_infrared(calibration_distances, calibration_voltages).distance(voltage)


_AVOIDANCE = AvoidanceController()


def anticollision(distances, heading):
    """Reference: eqs. (7)-(9) and the reconstructed Fig. 8 decision. The seven IR distances
    ``distances`` (7,) or (N, 7) (m, C..I) give LS, FS, RS; the 15-rule Sugeno steerer
    (:class:`~course_pkg.fuzzy.anticollision.AvoidanceController`) on (FS, LS − RS, ``heading``
    φ (rad)) gives (V, ΔV). Returns (LS, FS, RS, V, ΔV), floats or arrays (N,)."""
    ls, fs, rs = side_sums(distances)
    v, dv = _AVOIDANCE(fs, ls - rs, as_float_array("heading", heading))
    return ls, fs, rs, v, dv


def _kinematics_cases(rng):
    cases = [
        Case((np.zeros(3), 0.2, 0.2, DT, B), "edge: straight ahead along x, V_R = V_L: θ stays, x grows by V Δt"),
        Case((np.array([1.0, 2.0, np.pi / 2]), 0.3, 0.3, DT, B), "edge: heading π/2, straight: only y moves"),
        Case((np.array([0.5, -0.5, 0.3]), 0.0, 0.0, DT, B), "edge: both wheels stopped: the pose does not change"),
        Case((np.zeros(3), 0.1, -0.1, 1.0, B),
             "spin in place, V_R = −V_L = 0.1 m/s, b = 0.36 m, Δt = 1 s: θ turns by Δt (V_R − V_L)/b = 0.556 rad "
             "(dividing by b/2 gives 1.11, by 2b 0.278)"),
        Case((np.array([0.0, 0.0, 0.2]), 0.4, 0.2, DT, 0.5),
             "a left turn, V_R > V_L, on another wheel base b = 0.5 m (θ grows by Δt f2 / b)"),
        Case((np.array([0.0, 0.0, 3.0]), 0.25, 0.05, 0.5, B), "edge: θ passes π: do not wrap it"),
        Case((np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.pi], [2.0, -1.0, -1.0]]),
              np.array([0.2, 0.1, -0.3]), np.array([0.2, 0.3, 0.1]), DT, B),
             "a batch: poses (3, 3) with one (V_R, V_L) pair per pose"),
        Case((np.zeros(3), 0.2, 0.2, 0.0, B), "bad input: Δt = 0 must raise ValueError"),
        Case((np.zeros(3), 0.2, 0.2, DT, -0.36), "bad input: a negative wheel base must raise ValueError"),
        Case((np.zeros(2), 0.2, 0.2, DT, B), "bad input: a pose of 2 numbers must raise ValueError"),
    ]
    for _ in range(3):
        cases.append(Case((np.array([*rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)]),
                           float(rng.uniform(-0.75, 0.75)), float(rng.uniform(-0.75, 0.75)),
                           float(rng.uniform(0.01, 0.5)), float(rng.uniform(0.2, 0.6))),
                          "random pose, wheel speeds, Δt and b"))
    for _ in range(2):
        m = int(rng.integers(2, 8))
        poses = np.column_stack([rng.uniform(-2, 2, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
        cases.append(Case((poses, rng.uniform(-0.75, 0.75, m), rng.uniform(-0.75, 0.75, m), DT, B),
                          "random batch of poses and wheel speeds"))
    return cases


def _membership_cases(rng):
    c5 = 0.1 * U
    cases = [
        Case((0.0, c5), "edge: x on the ZE centre: membership 1 in ZE only"),
        Case((c5, c5), "edge: x on every centre in turn: the rows are the identity"),
        Case((0.025, c5), "halfway between ZE (0) and PS (0.05): 0.5 and 0.5"),
        Case((np.array([-0.3, 0.1, 7.0]), c5), "edge: beyond the end centres the shoulders NB and PB hold 1"),
        Case((np.array([[-0.06, -0.01], [0.01, 0.08]]), c5), "a 2-D array of x: the result has shape (2, 2, 5)"),
        Case((np.array([0.0, 0.5, 1.0, 2.5]), np.array([0.0, 1.0])), "edge: two sets only (K = 2)"),
        Case((np.array([-1.0, 0.4, 1.5, 3.0]), np.array([-2.0, 0.0, 1.0, 4.0])), "unevenly spaced centres"),
        Case((np.zeros(0), c5), "edge: no x: shape (0, 5)"),
        Case((0.0, np.array([0.0, 1.0, 1.0, 2.0])), "bad input: repeated centres must raise ValueError"),
        Case((0.0, np.array([1.0, 0.0, -1.0])), "bad input: decreasing centres must raise ValueError"),
        Case((0.0, np.array([0.0])), "bad input: a single centre must raise ValueError"),
        Case((0.0, np.array([0.0, np.nan, 1.0])), "bad input: a NaN centre must raise ValueError"),
    ]
    for _ in range(5):
        k = int(rng.integers(2, 8))
        c = np.cumsum(rng.uniform(0.1, 1.0, k)) - rng.uniform(0, 3)
        x = rng.uniform(c[0] - 0.5, c[-1] + 0.5, size=int(rng.integers(1, 10)))
        cases.append(Case((x, c), "random increasing centres, x inside and beyond"))
    return cases


def _sugeno_cases(rng):
    er, dr = 0.2, 0.4                        # the target-tracking controller's ranges
    E, D = np.meshgrid(U * er, U * dr)       # E[j, i] = centre i of e, D[j, i] = centre j of de
    cases = [
        Case((0.0, 0.0, er, dr, Z), "edge: e = ZE, de = ZE: the rule's singleton z_ZE = 0"),
        Case((-er, -dr, er, dr, Z_SKEW), "edge: e = NB, de = NB (rule 1): V = z_PB"),
        Case((er, dr, er, dr, Z_SKEW), "edge: e = PB, de = PB (rule 25): V = z_NB"),
        Case((0.0, -dr, er, dr, Z_SKEW), "edge: e = ZE, de = NB: row NB, column ZE of Table II, PB "
                                         "(the transposed table gives PS)"),
        Case((-er, 0.0, er, dr, Z_SKEW), "edge: e = NB, de = ZE: row ZE, column NB, PS (transposed: PB)"),
        Case((E, D, er, dr, Z_SKEW), "edge: all 25 pairs of set centres (5, 5): Table II itself"),
        Case((np.array([0.5, -3.0, 10.0]), np.array([-2.0, 0.1, 5.0]), er, dr, Z_SKEW),
             "edge: beyond the ranges the inputs saturate at NB/PB"),
        Case((0.07, -0.15, er, dr, Z_SKEW), "between centres: μ_ZE(e) = 0.3, μ_PS(e) = 0.7, μ_NS(de) = 0.75, "
                                            "μ_ZE(de) = 0.25 (the product gives −0.025, the minimum −0.067)"),
        Case((np.array([0.13, -0.03]), np.array([0.07, 0.33]), er, dr, Z_SKEW),
             "between centres, four rules firing at each point"),
        Case((np.array([0.03, -0.07, 0.15]), np.array([0.25, -0.05, -0.33]), 0.1, 0.3, (-3.0, -1.5, 0.0, 1.5, 3.0)),
             "the line controller's singletons ±3 V, other ranges"),
        Case((0.01, 0.0, 0.0, dr, Z), "bad input: e_range = 0 must raise ValueError"),
        Case((0.01, 0.0, er, -dr, Z), "bad input: a negative de_range must raise ValueError"),
        Case((0.01, 0.0, er, dr, (-12.0, -6.0, 6.0, 12.0)), "bad input: 4 singletons must raise ValueError"),
        Case((0.01, 0.0, er, dr, (12.0, 6.0, 0.0, -6.0, -12.0)),
             "bad input: singletons decreasing from NB to PB must raise ValueError"),
        Case((np.nan, 0.0, er, dr, Z), "bad input: e = NaN must raise ValueError"),
    ]
    for _ in range(5):
        e_range, de_range = float(rng.uniform(0.02, 0.5)), float(rng.uniform(0.05, 1.0))
        n = int(rng.integers(1, 12))
        z = tuple(float(v) for v in np.sort(rng.uniform(-12, 12, 5)))
        cases.append(Case((rng.uniform(-1.3, 1.3, n) * e_range, rng.uniform(-1.3, 1.3, n) * de_range,
                           e_range, de_range, z), "random points, ranges and singletons"))
    return cases


def _pid_cases(rng):
    step = np.full(6, 0.01)
    cases = [
        Case((np.zeros(0), 5.0, 250.0, 5.0, DT, 12.0), "edge: no error, no voltage: an empty array"),
        Case((np.array([0.02]), 5.0, 0.0, 5.0, DT, 12.0),
             "edge: one sample: no derivative kick (de = 0 on the first sample), u = −K_P e"),
        Case((step, 5.0, 0.0, 0.0, DT, 12.0), "edge: P only on a constant error: u = −K_P e every sample"),
        Case((step, 0.0, 10.0, 0.0, DT, 12.0), "I only on a constant error: the integral includes the current sample"),
        Case((np.array([0.0, 0.01, 0.03, 0.03, 0.0]), 0.0, 0.0, 2.0, DT, 12.0),
             "D only: backward differences (e_k − e_(k−1)) / T"),
        Case((step, 5.0, 250.0, 5.0, DT, 12.0), "the paper's gains K_P = 5, K_I = 250, K_D = 5 on a 1 cm error"),
        Case((np.array([-0.5, 0.8, 0.0]), 5.0, 0.0, 5.0, DT, 12.0), "edge: large errors: clipped at ±limit"),
        Case((np.array([0.2] * 4 + [-0.1] * 6), 5.0, 250.0, 5.0, DT, 12.0),
             "edge: saturated, then the error reverses: no anti-windup, the wound-up integral stays"),
        Case((np.array([0.01, -0.02]), 5.0, 250.0, 5.0, 0.05, 3.0), "another period and limit"),
        Case((step, -5.0, 250.0, 5.0, DT, 12.0), "bad input: a negative K_P must raise ValueError"),
        Case((step, 5.0, 250.0, 5.0, 0.0, 12.0), "bad input: period 0 must raise ValueError"),
        Case((step, 5.0, 250.0, 5.0, DT, 0.0), "bad input: limit 0 must raise ValueError"),
        Case((np.array([0.01, np.nan]), 5.0, 250.0, 5.0, DT, 12.0), "bad input: a NaN error must raise ValueError"),
        Case((np.zeros((2, 3)), 5.0, 250.0, 5.0, DT, 12.0), "bad input: a 2-D error array must raise ValueError"),
    ]
    for _ in range(5):
        n = int(rng.integers(3, 40))
        errors = np.cumsum(rng.normal(0, 0.01, n))
        cases.append(Case((errors, float(rng.uniform(0, 20)), float(rng.uniform(0, 300)), float(rng.uniform(0, 10)),
                           float(rng.uniform(0.02, 0.2)), float(rng.uniform(3, 12))),
                          "random error sequence and gains"))
    return cases


#: Calibration distances (m) of the edge cases: 10 cm to 80 cm in 10 cm steps.
CAL_D = np.round(np.arange(0.1, 0.81, 0.1), 2)


def _noisy_calibration():
    """Fixed noisy samples (10-80 cm, 15 points, 30 mV of noise) of the chapter's curve."""
    d = np.linspace(0.1, 0.8, 15)
    v = _INFRARED.voltage_k / (d + _INFRARED.voltage_d0) + 0.03 * np.random.default_rng(7).standard_normal(15)
    return np.round(d, 4), np.round(v, 4)


def _ir_cases(rng):
    k, d0 = _INFRARED.voltage_k, _INFRARED.voltage_d0
    cal_v = k / (CAL_D + d0)
    nd, nv = _noisy_calibration()
    probe = np.array([0.45, 0.8, 1.2, 2.0])
    cases = [
        Case((k / (0.3 + d0), CAL_D, cal_v),
             "edge: noiseless samples of the chapter's curve, an object at 30 cm: the fit gives k = 0.3309 V m, "
             "d0 = 0.02727 m back"),
        Case((probe, np.array([0.2, 0.6]), k / (np.array([0.2, 0.6]) + d0)),
             "edge: two samples only: the line through them (d clipped to 20-60 cm)"),
        Case((probe, nd, nv), "noisy samples: the least-squares line of 1/V on d (not of d on 1/V)"),
        Case((np.array([0.3, 1.0, 3.0]), nd[::-1], nv[::-1]),
             "noisy samples listed far to near: the same fit, whatever the order"),
        Case((np.array([0.2, 2.8, 5.0]), np.array([0.15, 0.3, 0.45, 0.6]), k / (np.array([0.15, 0.3, 0.45, 0.6]) + d0)),
             "edge: beyond the calibrated range 15-60 cm: clipped to the nearest and the farthest sample"),
        Case((np.array([0.0, -0.3, 1.0]), CAL_D, cal_v),
             "edge: 0 V and a negative voltage read as the farthest calibrated distance (nothing in sight)"),
        Case((np.array([[0.5, 1.0], [1.5, 2.0]]), nd, nv), "a 2-D array of voltages keeps its shape"),
        Case((np.array([0.6, 1.4]), np.array([0.12, 0.5, 0.25, 0.7, 0.35]),
              0.5 / (np.array([0.12, 0.5, 0.25, 0.7, 0.35]) + 0.05)),
             "another sensor (k = 0.5 V m, d0 = 0.05 m), samples unsorted"),
        Case((1.0, np.array([0.3, 0.3, 0.3]), np.array([1.0, 1.01, 0.99])),
             "bad input: one distinct distance only must raise ValueError"),
        Case((1.0, CAL_D, cal_v[:-1]), "bad input: fewer voltages than distances must raise ValueError"),
        Case((1.0, CAL_D, np.where(CAL_D > 0.75, 0.0, cal_v)),
             "bad input: a calibration voltage of 0 must raise ValueError"),
        Case((1.0, CAL_D, cal_v[::-1]), "bad input: voltages rising with distance must raise ValueError"),
        Case((1.0, -CAL_D, cal_v), "bad input: negative distances must raise ValueError"),
        Case((np.nan, CAL_D, cal_v), "bad input: a NaN voltage must raise ValueError"),
        Case((np.array([1.0, np.inf]), CAL_D, cal_v), "bad input: an infinite voltage must raise ValueError"),
    ]
    for _ in range(4):
        kk, dd0 = float(rng.uniform(0.2, 0.6)), float(rng.uniform(0.0, 0.08))
        n = int(rng.integers(4, 20))
        d = np.sort(rng.uniform(0.08, 1.0, n))
        v = kk / (d + dd0) * (1 + 0.03 * rng.standard_normal(n))
        cases.append(Case((rng.uniform(0.0, 3.0, size=int(rng.integers(1, 10))), d, v),
                          "random sensor curve, noisy samples and voltages in 0-3 V"))
    return cases


def _anticollision_cases(rng):
    far = np.full(7, 0.8)
    near = np.full(7, 0.3)
    only_e = far.copy()
    only_e[2] = 0.3
    left_wall = np.array([0.2, 0.25, 0.8, 0.8, 0.8, 0.8, 0.8])
    front_right = np.array([0.8, 0.8, 0.8, 0.3, 0.3, 0.2, 0.15])         # wall ahead and to the right
    between = np.array([0.8, 0.7, 0.5, 0.6, 0.6, 0.75, 0.8])             # FS 1.7, B = −0.15: 2 sets each
    batch = np.array([far, near, left_wall, front_right])
    cases = [
        Case((far, 0.0), "edge: nothing in sight (every ranger 0.8 m), goal ahead: FAR, EVEN, AHEAD: "
                         "V = FAST 6 V, ΔV = 0 (rule 13)"),
        Case((near, 0.0), "edge: a wall dead ahead at 0.3 m, sides even, goal ahead: NEAR, EVEN: back off, "
                          "hard right, the else branch (rule 3)"),
        Case((near, np.pi / 8), "edge: the same wall, the goal 22.5° to the left: back off, hard left (rule 4)"),
        Case((front_right, -np.pi / 8), "edge: wall ahead and to the right, the left freer: hard left "
                                       "whatever the goal's side (rules 5 and 10, ANY heading)"),
        Case((only_e, 0.0), "E and G are counted twice: only E sees a wall, and both LS and FS drop"),
        Case((left_wall, 0.0), "front clear, a wall close on the left: cruise on and veer hard right (rule 11)"),
        Case((far, 2 * np.pi - 0.2), "edge: heading 2π − 0.2 rad wraps to −0.2 rad, the goal to the right"),
        Case((between, 0.1), "between the sets: FS, balance and heading each between two centres (8 rules fire)"),
        Case((np.full(7, 0.1), -3.0), "edge: every ranger at its 10 cm minimum: FS = 0.3 m, below NEAR's centre, "
                                      "saturates"),
        Case((batch, np.array([0.0, 0.3, -0.5, 1.0])), "a batch (4, 7) of readings with one heading each: arrays (4,)"),
        Case((np.full(6, 0.8), 0.0), "bad input: 6 distances must raise ValueError"),
        Case((np.array([0.8, 0.8, -0.1, 0.8, 0.8, 0.8, 0.8]), 0.0),
             "bad input: a negative distance must raise ValueError"),
        Case((far, np.nan), "bad input: a NaN heading must raise ValueError"),
        Case((np.array([0.8, np.nan, 0.8, 0.8, 0.8, 0.8, 0.8]), 0.0), "bad input: a NaN distance must raise ValueError"),
    ]
    for _ in range(3):
        cases.append(Case((rng.uniform(0.1, 0.8, 7), float(rng.uniform(-np.pi, np.pi))),
                          "random readings in 10-80 cm and goal bearing"))
    n = int(rng.integers(2, 9))
    cases.append(Case((rng.uniform(0.1, 0.8, (n, 7)), rng.uniform(-np.pi, np.pi, n)),
                      "random batch of readings and goal bearings"))
    return cases


def _avoidance_scenarios(rng):
    """Scenarios (obstacle (S, 2, 2) m, goal (2,) m, seed) of the simulator exercise."""
    x, c = float(rng.uniform(1.8, 2.3)), float(rng.uniform(-0.25, 0.25))
    bar = np.array([[[x, c - 0.5], [x, c + 0.5]]])
    goal = np.array([4.0, float(rng.uniform(-0.3, 0.3))])
    return [
        Case((OBSTACLE.copy(), np.array(GOAL), 0),
             "edge: the paper's L (IV.C), the way round to the right"),
        Case((MIRRORED_OBSTACLE.copy(), np.array(GOAL), 1),
             "edge: the mirrored L, the way round to the left"),
        Case((bar, goal, int(rng.integers(0, 2**31 - 1))),
             "random: a bar across the path, shifted; the goal off the axis"),
    ]


#: The simulator exercise's bounds (checked on every scenario).
AVOIDANCE_BOUNDS = (
    Bound("final_distance_m", "<=", GOAL_TOLERANCE, "m", "final distance to the goal"),
    Bound("collisions", "<=", 0, "", "collisions with a wall"),
    Bound("time_s", "<=", AVOIDANCE_TIME_LIMIT, "s", "time to reach the goal"),
)

EXERCISES = [
    Exercise(id="fuzzy.kinematics_step", function="kinematics_step", reference=kinematics_step,
             make_cases=_kinematics_cases, points=1.0,
             summary="eqs. (1)-(5), corrected: one step of the pose [x, y, θ] from the wheel speeds"),
    Exercise(id="fuzzy.triangle_memberships", function="triangle_memberships", reference=triangle_memberships,
             make_cases=_membership_cases, points=1.0,
             summary="Figs. 3-4: triangular memberships with shoulders, a fuzzy partition"),
    Exercise(id="fuzzy.sugeno_output", function="sugeno_output", reference=sugeno_output, make_cases=_sugeno_cases,
             points=2.0, summary="Table II: the 25-rule zero-order Sugeno output, product AND"),
    Exercise(id="fuzzy.pid_voltages", function="pid_voltages", reference=pid_voltages, make_cases=_pid_cases,
             points=2.0, summary="eq. (6), discretised: the PID's voltages over an error sequence"),
    Exercise(id="fuzzy.ir_distance", function="ir_distance", reference=ir_distance, make_cases=_ir_cases,
             points=2.0, summary="Fig. 7: calibrate the IR curve V = k/(d + d0) by least squares, convert, clip"),
    Exercise(id="fuzzy.anticollision", function="anticollision", reference=anticollision,
             make_cases=_anticollision_cases, points=2.0,
             summary="eqs. (7)-(9) and Fig. 8: the side sums LS, FS, RS and the 15-rule steering decision"),
    Exercise(id="fuzzy.avoidance_voltages", function="avoidance_voltages", reference=avoidance_voltages,
             make_cases=_avoidance_scenarios, points=3.0,
             summary="IV.C in pymunk: your controller drives the I90 round the obstacle to the goal",
             simulation=Simulation(run=run_avoidance, bounds=AVOIDANCE_BOUNDS)),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"fuzzy": [e.id for e in EXERCISES]}


# Grading (issue 12): the package code behind each reference (calling it is ``used_reference``)
# and the key-idea cases.
from course_pkg.checker import with_grading  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    "fuzzy.kinematics_step": dict(key_cases=("spin in place", "left turn", "batch", "random")),
    "fuzzy.triangle_memberships": dict(key_cases=("halfway", "unevenly", "2-D", "random")),
    "fuzzy.sugeno_output": dict(same_step=(SugenoController,), key_cases=("Table II", "between centres", "row ")),
    "fuzzy.pid_voltages": dict(same_step=(PID,), key_cases=("I only", "D only", "paper's gains", "anti-windup")),
    "fuzzy.ir_distance": dict(same_step=(calibrate_infrared, Infrared), key_cases=("noisy", "beyond", "another sensor",
                                                                                     "random")),
    "fuzzy.avoidance_voltages": dict(same_step=(side_sums, AvoidanceController, Infrared, calibrate_infrared)),
    "fuzzy.anticollision": dict(same_step=(side_sums, AvoidanceController),
                                key_cases=("counted twice", "else branch", "ANY", "wraps", "between the sets", "batch",
                                           "random")),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "fuzzy.kinematics_step": (
        "A differential-drive robot moves forward at the mean of its rim speeds and turns at their "
        "difference over the wheel base b; integrate that over dt from the current heading.",
        "The corrected eq. (3) divides by b, not b/2 or 2b: spinning at V_R = −V_L = 0.1 m/s with "
        "b = 0.36 m turns 0.556 rad in 1 s. Do not wrap θ, and accept (M, 3) poses too.",
    ),
    "fuzzy.triangle_memberships": (
        "Each triangle peaks (1) at its centre and falls linearly to 0 at the neighbouring centres, "
        "so at any x only two neighbouring sets are non-zero and they sum to 1.",
        "The first and last sets are shoulders: they stay 1 beyond their centre instead of falling. "
        "The output gains a last axis of length K, whatever the shape of x.",
    ),
    "fuzzy.sugeno_output": (
        "Zero-order Sugeno: each of the 25 rules fires with the product of its e and de memberships "
        "and votes its singleton from Table II; the output is the firing-weighted mean of the votes.",
        "Read Table II the right way round (row: de, column: e) and use the product, not the "
        "minimum, for AND: at the set centres both agree, between them they do not.",
    ),
    "fuzzy.pid_voltages": (
        "Discretise eq. (6) per period: proportional on the error, the integral as a running sum of "
        "error × period, the derivative as the change of error over one period.",
        "Start fresh (zero integral, no previous error: no derivative kick on the first sample), "
        "clip the output to ±limit but keep integrating: this PID has no anti-windup.",
    ),
    "fuzzy.ir_distance": (
        "The curve V = k/(d + d0) is a straight line in the reciprocal voltage: 1/V = d/k + d0/k. Fit "
        "that line to the samples by least squares, read k and d0 off its slope and intercept, invert.",
        "Regress 1/V on d (not d on 1/V: with noise they differ), clip the distance to the smallest and "
        "largest calibration distance, and read a voltage ≤ 0 as the farthest one.",
    ),
    "fuzzy.anticollision": (
        "First the sums of eqs. (7)-(9): E and G belong to two sums each. Then the same zero-order Sugeno "
        "inference as Table II, over three inputs: FS, the balance LS − RS, and the goal bearing.",
        "Each rule fires with the product of its three memberships; a rule whose heading is ANY takes "
        "membership 1 there. Wrap the bearing to (−π, π] before fuzzifying it.",
    ),
    "fuzzy.avoidance_voltages": (
        "Chain what you wrote: the seven voltages become distances (your ir_distance, calibrated on the "
        "data sheet's samples), then sums and a decision (your anticollision), then wheel voltages.",
        "The wheels get u_R = V + ΔV and u_L = V − ΔV: ΔV > 0 turns left. A sign slip turns the robot "
        "toward the crowded side; simulate(...) returns the run's trace to plot where it went.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

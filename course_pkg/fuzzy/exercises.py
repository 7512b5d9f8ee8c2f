"""Exercises of the fuzzy chapter (notebook ``fuzzy``): the robot's kinematics, the Sugeno
controller's pieces, the PID it is compared with, and the infrared ranger's conversion, each checked
against the package's reference on edge cases first, then seeded random inputs.

The controllers are stateful objects in the package (:class:`~course_pkg.fuzzy.pid.PID`,
:class:`~course_pkg.fuzzy.sugeno.SugenoController`); the student writes plain functions, so the
references here are thin wrappers that build the package's object and call it.
"""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.fuzzy.pid import PID
from course_pkg.fuzzy.robot import Infrared, kinematics_step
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


def ir_distance(voltage):
    """Reference: Fig. 7, the infrared ranger's voltage (V) → distance (m) with the chapter's
    sensor (k = 0.3309 V m, d0 = 0.02727 m, 10-80 cm)."""
    return _INFRARED.distance(voltage)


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


def _ir_cases(rng):
    k, d0 = _INFRARED.voltage_k, _INFRARED.voltage_d0
    cases = [
        Case((k / (0.3 + d0),), "edge: the voltage of an object at 30 cm"),
        Case((k / (0.10 + d0),), "edge: the voltage at 10 cm (2.6 V), the near end"),
        Case((np.array([2.8, 3.0, 5.0]),), "edge: above 2.6 V, nearer than 10 cm: clipped to 0.10 m"),
        Case((np.array([0.39, 0.2, 0.05]),), "edge: below 0.4 V, farther than 80 cm: clipped to 0.80 m"),
        Case((0.0,), "edge: 0 V reads as 0.80 m (nothing in sight), not a division by zero"),
        Case((np.array([-0.3, 0.0, 1.0]),), "edge: a voltage ≤ 0 reads as 0.80 m"),
        Case((np.array([[0.5, 1.0], [1.5, 2.0]]),), "a 2-D array of voltages keeps its shape"),
        Case((np.nan,), "bad input: NaN must raise ValueError"),
        Case((np.array([1.0, np.inf]),), "bad input: an infinite voltage must raise ValueError"),
    ]
    for _ in range(4):
        cases.append(Case((rng.uniform(0.0, 3.0, size=int(rng.integers(1, 10))),), "random voltages in 0-3 V"))
    return cases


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
             points=1.0, summary="Fig. 7: infrared voltage → distance, clipped to 10-80 cm"),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"fuzzy": [e.id for e in EXERCISES]}


# Grading (issue 12): the package code behind each reference (calling it is ``used_reference``),
# the key-idea cases, and all-or-nothing for the one-line sensor curve.
from course_pkg.checker import with_grading  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    "fuzzy.kinematics_step": dict(key_cases=("spin in place", "left turn", "batch", "random")),
    "fuzzy.triangle_memberships": dict(key_cases=("halfway", "unevenly", "2-D", "random")),
    "fuzzy.sugeno_output": dict(same_step=(SugenoController,), key_cases=("Table II", "between centres", "row ")),
    "fuzzy.pid_voltages": dict(same_step=(PID,), key_cases=("I only", "D only", "paper's gains", "anti-windup")),
    "fuzzy.ir_distance": dict(same_step=(Infrared,), partial_credit=False),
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
        "Fig. 7's curve is a hyperbola: the distance is the sensor constant divided by the voltage, "
        "minus an offset (k = 0.3309 V m, d0 = 0.02727 m).",
        "The ranger only measures 10-80 cm: clip the distance to that range (a voltage ≤ 0 reads as "
        "the far end), keep the input's shape, and reject NaN or infinite voltages with ValueError.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

"""Exercises of the tools chapter (notebook ``tools``): two-link arm kinematics, checked against
the package's reference (itself tested against DART)."""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.tools import L1, L2, two_link_forward_kinematics, two_link_jacobian


def _kinematics_cases(rng: np.random.Generator) -> list[Case]:
    cases = [
        Case((np.array([0.0, 0.0]), L1, L2), "edge: arm stretched along x"),
        Case((np.array([0.0, np.pi]), L1, L2), "edge: forearm folded back, θ2 = π"),
        Case((np.array([np.pi / 2, -np.pi / 2]), L1, L2), "edge: upper arm up, forearm level"),
        Case((np.array([-2.5, 4.0]), 0.3, 0.7), "angles beyond ±π"),
        Case((np.array([0.3, 0.2]), -0.5, 0.4), "bad input: negative l1 must raise ValueError"),
    ]
    for _ in range(6):
        theta = rng.uniform(-np.pi, np.pi, size=2)
        l1, l2 = rng.uniform(0.1, 1.0, size=2)
        cases.append(Case((theta, float(l1), float(l2)), "random angles and lengths"))
    return cases


EXERCISES = [
    Exercise(id="tools.forward_kinematics", function="forward_kinematics",
             reference=two_link_forward_kinematics, make_cases=_kinematics_cases, points=2.0,
             summary="hand position [x, y] of the planar two-link arm"),
    Exercise(id="tools.jacobian", function="jacobian", reference=two_link_jacobian,
             make_cases=_kinematics_cases, points=2.0,
             summary="the 2x2 Jacobian of the hand position"),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"tools": [e.id for e in EXERCISES]}

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "tools.forward_kinematics": (
        "The hand is the tip of two links laid end to end: the first at angle θ1 from the x axis, "
        "the second at θ1 + θ2 (θ2 is measured from the first link, not from x).",
        "Check your answer on the stretched arm (θ = 0 gives [l1 + l2, 0]) and the folded one "
        "(θ2 = π gives [l1 − l2, 0]); lengths that are not positive are bad input (ValueError).",
    ),
    "tools.jacobian": (
        "Column j of the Jacobian is how [x, y] changes when θj alone changes: differentiate each "
        "coordinate of the forward kinematics with respect to θ1, then θ2.",
        "θ1 moves both links, θ2 only the second: the second column contains l2 terms only. "
        "Compare with finite differences of your forward_kinematics at a few angles.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402  (after EXERCISES, as the table names them)

EXERCISES = with_hints(EXERCISES, HINTS)

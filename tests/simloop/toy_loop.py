"""A toy closed loop for the tests of simulator exercises: a 1-D unit mass pushed by the
student's ``push(position, velocity, target)`` force (N), Euler-integrated at 100 Hz for 3 s."""

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation


def pd_push(position, velocity, target):
    """The answer: F = 20 (target − x) − 8 v (N)."""
    return 20.0 * (target - position) - 8.0 * velocity


def drive_mass(step, start, target, dt=0.01, n=300):
    """x'' = F, with F = step(x, v, target) each period; metrics: final error (m), overshoot (m)."""
    x, v = float(start), 0.0
    xs = np.empty(n)
    for k in range(n):
        f = step(x, v, float(target))
        f = float(f)  # a value the loop cannot use raises here
        if not np.isfinite(f):
            raise ValueError(f"push returned {f}: expected a finite force (N)")
        v += f * dt
        x += v * dt
        xs[k] = x
    sign = np.sign(target - start) or 1.0
    overshoot = max(0.0, float(np.max(sign * (xs - target))))
    return {"final_error_m": abs(x - target), "overshoot_m": overshoot, "trace": {"x": xs}}


def _scenarios(rng):
    return [Case((0.0, 1.0), "edge: from rest to 1 m"), Case((2.0, -0.5), "edge: backwards"),
            Case((float(rng.uniform(-1, 1)), float(rng.uniform(1.5, 2.5))), "random start and target")]


EXERCISE = Exercise(id="toy.push", function="push", reference=pd_push, make_cases=_scenarios, points=3.0,
                    simulation=Simulation(run=drive_mass, bounds=(
                        Bound("final_error_m", "<=", 0.01, "m", "final error"),
                        Bound("overshoot_m", "<=", 0.05, "m", "overshoot"))))

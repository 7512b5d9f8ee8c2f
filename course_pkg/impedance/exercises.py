"""Exercises of the impedance chapter (notebook ``impedance``), checked against the package's
references (themselves tested against DART in ``tests/test_impedance_*.py``)."""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.impedance import contact_force as _cf
from course_pkg.impedance import identification as _id
from course_pkg.impedance import load_design as _ld
from course_pkg.impedance import observer as _ob
from course_pkg.impedance.dynamics import L1, L2, PHI_PAPER


def regressor_reference(theta, dtheta, ddtheta):
    """Λ(θ, θ̇, θ̈), shape (2, 9), of one state (errata fixed)."""
    for name, v in (("theta", theta), ("dtheta", dtheta), ("ddtheta", ddtheta)):
        if np.shape(v) != (2,):
            raise ValueError(f"{name} must have shape (2,), got {np.shape(v)}")
    return _id.regressor(theta, dtheta, ddtheta)


def _regressor_cases(rng):
    z = np.zeros(2)
    cases = [
        Case((z, z, z), "edge: at rest, hanging down (sgn 0 = 0)"),
        Case((np.array([0.4, 0.0]), np.array([1.0, -2.0]), np.array([0.5, 3.0])), "edge: straight arm, θ2 = 0"),
        Case((np.array([1.0, 2.0]), np.array([-0.5, 0.0]), np.array([2.0, 1.0])), "edge: elbow at rest (sgn θ̇2 = 0)"),
        Case((np.array([0.3, 0.2, 0.1]), z, z), "bad input: theta of shape (3,) must raise ValueError"),
        Case((np.array([0.3, np.nan]), z, z), "bad input: NaN angle must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case(tuple(rng.uniform(-3, 3, 2) for _ in range(3)), "random state"))
    return cases


def least_squares_reference(A, b):
    """φ̂ = (AᵀA)⁻¹Aᵀb (eq. 5), shape (9,); ValueError for a rank-deficient A or mismatched b."""
    return _id.least_squares(A, b)


def _ls_cases(rng):
    def data(n, noise):
        t, w, a = rng.uniform(-2, 2, (n, 2)), rng.uniform(-2, 2, (n, 2)), rng.uniform(-5, 5, (n, 2))
        A = _id.regressor(t, w, a).reshape(-1, 9)
        return A, A @ PHI_PAPER + noise * rng.standard_normal(2 * n)
    A, b = data(30, 0.0)
    A2 = A.copy()
    A2[:, 5] = 0.0
    cases = [
        Case((A, b), "edge: exact data (φ̂ must equal the paper's φ)"),
        Case((A2, b), "bad input: a column of zeros (Coulomb never excited) must raise ValueError"),
        Case((A, b[:-1]), "bad input: b shorter than A must raise ValueError"),
    ]
    for _ in range(4):
        cases.append(Case(data(int(rng.integers(10, 60)), 0.3), "random noisy data"))
    return cases


def observer_step_reference(state, theta, dtheta, tau_m, phi, Ko, dt):
    """One sample of the integration-by-parts observer: (τ̂d, new state)."""
    return _ob.ibp_observer_step(state, theta, dtheta, tau_m, phi, Ko, dt)


def _observer_cases(rng):
    phi = PHI_PAPER.copy()
    ko = np.array([30.0, 30.0])
    z4, z2 = np.zeros(4), np.zeros(2)
    cases = [
        Case((z4, z2, z2, z2, phi, ko, 1e-3), "edge: everything at zero, hanging down"),
        Case((np.array([0.1, -0.2, 0.5, -0.3]), np.array([0.5, 0.0]), np.array([1.0, 2.0]),
              np.array([3.0, -1.0]), phi, ko, 1e-3), "edge: straight arm, θ2 = 0 (Ṁ = 0)"),
        Case((z4, np.array([0.5, 1.0]), np.array([1.0, -1.0]), np.array([2.0, 1.0]), phi, np.array([30.0, -1.0]), 1e-3),
             "bad input: negative gain must raise ValueError"),
        Case((z4, np.array([0.5, 1.0]), z2, z2, phi, ko, 0.0), "bad input: dt = 0 must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case((rng.uniform(-1, 1, 4), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-10, 10, 2),
                           phi * rng.uniform(0.8, 1.2, 9), rng.uniform(5, 50, 2), float(rng.choice([1e-3, 5e-4, 2e-3]))),
                          "random state, gains and model"))
    return cases


def contact_force_reference(tau_d, theta, l1, l2):
    """F̂ of eq. (9) with the straight-arm branch for |sin θ2| < 0.05; ValueError when folded."""
    return _cf.contact_force(tau_d, theta, l1, l2, singular_tol=0.05)


def _force_cases(rng):
    cases = [
        Case((np.array([4.0, 1.5]), np.array([0.3, 0.0]), L1, L2), "edge: straight arm θ2 = 0 (eq. 9, second branch)"),
        Case((np.array([4.0, 1.5]), np.array([0.3, 0.03]), L1, L2), "edge: nearly straight, |sin θ2| < 0.05"),
        Case((np.array([4.0, 1.5]), np.array([0.3, 0.06]), L1, L2), "edge: just outside the straight band"),
        Case((np.array([1.0, 2.0]), np.array([0.2, np.pi]), L1, L2), "bad input: folded arm θ2 = π must raise ValueError"),
        Case((np.array([np.nan, 2.0]), np.array([0.2, 1.0]), L1, L2), "bad input: NaN torque must raise ValueError"),
        Case((np.array([1.0, 2.0]), np.array([0.2, 1.0]), -0.3, L2), "bad input: negative l1 must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case((rng.uniform(-10, 10, 2), np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.1, 2.8)]),
                           float(rng.uniform(0.2, 0.6)), float(rng.uniform(0.2, 0.6))), "random torque and pose"))
    return cases


def _weight_cases(rng):
    cases = [
        Case((40.0, 10.0, 0.3, 10.0), "edge: the paper's biceps numbers (Ê/F̂ = 0.25 <= ĥ)"),
        Case((40.0, 20.0, 0.3, 10.0), "edge: the height limit binds (the 'otherwise' branch)"),
        Case((40.0, 12.0, 0.3, 10.0), "edge: Ê/F̂ = ĥ exactly"),
        Case((-40.0, 10.0, 0.3, 10.0), "bad input: negative force limit must raise ValueError"),
        Case((40.0, 10.0, 0.0, 10.0), "bad input: zero height limit must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case((float(rng.uniform(10, 100)), float(rng.uniform(2, 40)), float(rng.uniform(0.1, 0.6)), 9.81),
                          "random limits"))
    return cases


def _spring_cases(rng):
    cases = [
        Case((40.0, 10.0, 0.6), "edge: the paper's shoulder numbers (2Ê/F̂ = 0.5 <= Δx̂)"),
        Case((40.0, 10.0, 0.3), "edge: the stroke limit binds (the 'otherwise' branch)"),
        Case((40.0, 10.0, 0.5), "edge: 2Ê/F̂ = Δx̂ exactly"),
        Case((40.0, -1.0, 0.5), "bad input: negative energy must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case((float(rng.uniform(10, 100)), float(rng.uniform(2, 40)), float(rng.uniform(0.1, 0.8))),
                          "random limits"))
    return cases


EXERCISES = [
    Exercise(id="impedance.regressor", function="regressor", reference=regressor_reference,
             make_cases=_regressor_cases, points=2.0, summary="the identification regressor Λ (eq. 3), shape (2, 9)"),
    Exercise(id="impedance.least_squares", function="least_squares", reference=least_squares_reference,
             make_cases=_ls_cases, points=1.0, rtol=1e-6, atol=1e-8, summary="φ̂ by least squares (eq. 5)"),
    Exercise(id="impedance.observer_step", function="observer_step", reference=observer_step_reference,
             make_cases=_observer_cases, points=2.0, summary="one step of the integration-by-parts observer (eqs. 8, 10-12)"),
    Exercise(id="impedance.contact_force", function="contact_force", reference=contact_force_reference,
             make_cases=_force_cases, points=2.0, summary="joint torque to handle force, eq. (9), with θ2 = 0"),
    Exercise(id="impedance.weight_training_load", function="weight_training_load",
             reference=_ld.weight_training_load, make_cases=_weight_cases, points=1.0,
             summary="mass and lift height from the user's limits (§V-A, corrected 'otherwise')"),
    Exercise(id="impedance.spring_load", function="spring_load", reference=_ld.spring_load,
             make_cases=_spring_cases, points=1.0, summary="spring stiffness and stroke from the user's limits (§V-A)"),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"impedance": [e.id for e in EXERCISES]}


# Grading (issue 12): the package functions behind each reference (calling them is
# ``used_reference``), the key-idea cases, all-or-nothing for the one-line rules, and the
# printed regressor (Λ2 with θ̈1 + θ̈1, Λ6 with sin θ̇1: at most 25 %).
from course_pkg.checker import with_grading  # noqa: E402


def regressor_as_printed(theta, dtheta, ddtheta):
    """Eq. (3) as printed: Λ2's second row θ̈1 + θ̈1 and Λ6 = [sin θ̇1, 0] (the errata kept)."""
    L = regressor_reference(theta, dtheta, ddtheta).copy()
    L[1, 1] = 2 * np.asarray(ddtheta, dtype=float)[0]
    L[0, 5] = np.sin(np.asarray(dtheta, dtype=float)[0])
    return L


EXERCISES = with_grading(EXERCISES, {
    "impedance.regressor": dict(same_step=(_id.regressor,), erratum=regressor_as_printed),
    "impedance.least_squares": dict(same_step=(_id.least_squares, _id.identify)),
    "impedance.observer_step": dict(same_step=(_ob.ibp_observer_step, _ob.IBPObserver)),
    "impedance.contact_force": dict(same_step=(_cf.contact_force,)),
    "impedance.weight_training_load": dict(partial_credit=False),
    "impedance.spring_load": dict(partial_credit=False),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "impedance.regressor": (
        "Eq. (3) writes the arm's torque as Λ φ: each column of Λ is what multiplies one parameter "
        "of φ. Derive each column from the two-link dynamics rather than copying the printed matrix.",
        "The paper prints two errata here: Λ2's second row has θ̈1 + θ̈1 where θ̈1 + θ̈2 belongs, "
        "and Λ6 uses sin θ̇1 where the friction term is sign-like in θ̇1. Check your columns at θ2 = 0.",
    ),
    "impedance.least_squares": (
        "Stack the regressor rows of every sample into A and the torques into b; φ̂ minimises "
        "‖A φ − b‖², the normal equations of eq. (5).",
        "A that does not have full column rank (too few or too similar samples) has no unique "
        "answer: raise ValueError, and also when b does not have one entry per row of A.",
    ),
    "impedance.observer_step": (
        "Integration by parts moves the derivative off θ̈: the observer integrates the momentum's "
        "known terms and compares with the measured momentum, so no acceleration is needed (eqs. 8, 10-12).",
        "One step advances the state by dt with the terms evaluated at the current sample; the "
        "estimate is Ko times the momentum mismatch. At θ2 = 0 the inertia's time derivative vanishes.",
    ),
    "impedance.contact_force": (
        "The disturbance torque and the handle force are related by τ = Jᵀ F (the static duality), "
        "so eq. (9) solves that 2 x 2 system for F.",
        "Near θ2 = 0 (|sin θ2| < 0.05) Jᵀ is singular: only the force across the straight arm is seen, "
        "from τ1 over the arm's full length. A folded arm (θ2 near π) is a ValueError.",
    ),
    "impedance.weight_training_load": (
        "The mass is set by the force limit (its weight M g is F̂); the height by the energy limit "
        "(lifting M g by h stores M g h), unless the user's range ĥ is smaller.",
        "The printed 'otherwise' branch is corrected: h is the smaller of Ê/F̂ and ĥ. "
        "Non-positive limits are bad input (ValueError).",
    ),
    "impedance.spring_load": (
        "A spring k compressed by Δx pushes back with k Δx and stores k Δx² / 2: set both to the "
        "user's limits F̂ and Ê and solve for k and Δx.",
        "If the stroke that solves both, 2Ê/F̂, exceeds the range Δx̂, the range binds: stroke Δx̂, "
        "stiffness from the force limit alone.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

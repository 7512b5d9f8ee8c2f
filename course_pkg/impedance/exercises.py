"""Exercises of the impedance chapter (notebook ``impedance``), checked against the package's
references (themselves tested against DART in ``tests/test_impedance_*.py``)."""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.impedance import computed_torque as _ct
from course_pkg.impedance import contact_force as _cf
from course_pkg.impedance import force_loop as _fl
from course_pkg.impedance import identification as _id
from course_pkg.impedance import impedance_control as _ic
from course_pkg.impedance import load_design as _ld
from course_pkg.impedance import observer as _ob
from course_pkg.impedance.dynamics import L1, L2, PHI_PAPER, inverse_kinematics
from course_pkg.validation import as_float_array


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


def computed_torque_reference(ref, theta, dtheta, phi, Kp, Kd, tau_d_hat):
    """τm of eq. (6), shape (2,) (N m): M̂(θ)[θ̈r + Kp(θr - θ) + Kd(θ̇r - θ̇)] + Ĥθ̇ + Ĝ + B̂ - τ̂d.
    ref = [θr, θ̇r, θ̈r], shape (3, 2)."""
    r = as_float_array("ref", ref, (3, 2))
    return _ct.computed_torque(r[0], r[1], r[2], theta, dtheta, phi, Kp, Kd, tau_d_hat)


def _ct_cases(rng):
    phi, kp, kd, z = PHI_PAPER.copy(), np.array([400.0, 400.0]), np.array([40.0, 40.0]), np.zeros(2)
    bent = np.array([0.7, 1.1])
    rest = np.array([bent, z, z])
    cases = [
        Case((np.zeros((3, 2)), z, z, phi, kp, kd, z), "edge: hanging at rest on the reference (τm = 0)"),
        Case((rest, bent, z, phi, kp, kd, z), "edge: holding a bent pose at rest (τm = G)"),
        Case((np.array([[0.5, 0.0], [1.0, -0.5], [2.0, 1.0]]), np.array([0.45, 0.0]), np.array([0.8, -0.6]), phi, kp,
              kd, np.array([1.0, -2.0])), "edge: straight arm θ2 = 0, moving"),
        Case((np.array([bent, [1.5, 0.0], z]), bent + 0.05, np.array([1.2, 0.0]), phi, kp, kd, z),
             "edge: elbow at rest (sgn θ̇2 = 0), shoulder swinging (Coriolis key case)"),
        Case((np.array([bent, [0.8, 2.0], [-1.0, 3.0]]), bent - 0.1, np.array([2.0, -1.0]), phi, kp, kd,
              np.array([3.0, 1.5])), "edge: θ̇1 ≠ θ̇2 (Coriolis key case), with a disturbance estimate"),
        Case((rest, bent, z, phi, np.array([-1.0, 400.0]), kd, z), "bad input: negative Kp must raise ValueError"),
        Case((rest, np.array([np.nan, 1.0]), z, phi, kp, kd, z), "bad input: NaN angle must raise ValueError"),
        Case((rest[:2], bent, z, phi, kp, kd, z), "bad input: ref of shape (2, 2) must raise ValueError"),
        Case((rest, bent, z, np.array([0.49, -0.1, 0.16, 13.6, 4.4, 3.0, 1.0, 1.5, 0.5]), kp, kd, z),
             "bad input: phi whose mass matrix is not positive definite must raise ValueError"),
    ]
    for _ in range(6):
        ref = np.array([rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)])
        cases.append(Case((ref, rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), phi * rng.uniform(0.8, 1.2, 9),
                           rng.uniform(50, 500, 2), rng.uniform(5, 50, 2), rng.uniform(-5, 5, 2)),
                          "random state, reference, gains and model"))
    return cases


def computed_torque_printed_h21(ref, theta, dtheta, phi, Kp, Kd, tau_d_hat):
    """Eq. (6) with the first printed H21 = m2 l1 k2 sin θ2 θ̇2 (the erratum kept)."""
    tau = computed_torque_reference(ref, theta, dtheta, phi, Kp, Kd, tau_d_hat).copy()
    w = np.asarray(dtheta, dtype=float)
    h = float(np.asarray(phi, dtype=float)[2]) * np.sin(float(np.asarray(theta, dtype=float)[1]))
    tau[1] += h * w[1] * w[0] - h * w[0] * w[0]
    return tau


def impedance_force_reference(F, p, dp, x0, dx0, Mz, Bz, Kz, gz, dt):
    """One period of eqs. (14)-(16) driven by the force F: (p̈r, ṗr next, pr next), each shape (2,)."""
    return _ic.impedance_step(F, p, dp, x0, dx0, Mz, Bz, Kz, gz, dt)


def _impedance_cases(rng):
    z = np.zeros(2)
    m, b, k, g = np.array([4.0, 4.0]), np.array([50.0, 50.0]), np.array([80.0, 80.0]), np.array([10.0, 0.0])
    x0 = np.array([0.2, 0.2])
    cases = [
        Case((z, x0, z, x0, z, m, b, k, z, 1e-3), "edge: at rest at x0, no force, no gravity (nothing moves)"),
        Case((np.array([-40.0, 0.0]), np.array([0.45, 0.4]), z, x0, z, m, b, np.zeros(2), g, 1e-3),
             "edge: the user holds the 4 kg virtual weight (F = -Mz g_z: no acceleration)"),
        Case((np.array([5.0, -3.0]), np.array([0.3, 0.5]), np.array([0.1, -0.2]), x0, np.array([0.05, 0.0]), m, b,
              np.zeros(2), z, 2e-3), "edge: a pure damper (Kz = 0), moving rest point"),
        Case((np.array([10.0, 10.0]), np.array([0.2, 0.6]), z, x0, z, m, b, k, z, 1e-3),
             "edge: the stretched spring at rest (the semi-implicit update moves pr already)"),
        Case((z, x0, z, x0, z, np.array([0.0, 4.0]), b, k, z, 1e-3), "bad input: Mz = 0 must raise ValueError"),
        Case((z, x0, z, x0, z, m, np.array([0.0, 50.0]), np.array([0.0, 80.0]), z, 1e-3),
             "bad input: Bz = Kz = 0 on an axis must raise ValueError"),
        Case((z, x0, z, x0, z, m, b, k, z, 0.0), "bad input: dt = 0 must raise ValueError"),
        Case((np.array([np.nan, 0.0]), x0, z, x0, z, m, b, k, z, 1e-3), "bad input: NaN force must raise ValueError"),
    ]
    for _ in range(6):
        cases.append(Case((rng.uniform(-40, 40, 2), rng.uniform(0.1, 0.6, 2), rng.uniform(-0.5, 0.5, 2),
                           rng.uniform(0.1, 0.6, 2), rng.uniform(-0.3, 0.3, 2), rng.uniform(0.5, 8, 2),
                           rng.uniform(0, 80, 2), rng.uniform(1, 200, 2), rng.uniform(-10, 10, 2),
                           float(rng.choice([1e-3, 2e-3, 5e-4]))), "random force, state and impedance"))
    return cases


def load_torques_reference(theta, load, F_max, E_max, range_max, x0, l1, l2):
    """(design [M, h] or [k, Δx], τ = Jᵀ(θ) F_load shape (n, 2)) of §V-A's loads over a trajectory."""
    return _ld.load_torques(theta, load, F_max, E_max, range_max, x0, l1, l2)


def _load_cases(rng):
    x0 = np.array([0.2, 0.2])
    lift = np.column_stack([np.full(5, 0.5), np.linspace(0.3, 1.5, 5)])
    at_rest = np.array([inverse_kinematics(x0), inverse_kinematics([0.2, 0.45])])
    cases = [
        Case((np.zeros((3, 2)), "mass", 40.0, 10.0, 0.3, x0, L1, L2),
             "edge: mass, arm hanging straight down (the weight pulls along the arm: τ = 0)"),
        Case((lift, "mass", 40.0, 10.0, 0.3, x0, L1, L2), "edge: the paper's biceps numbers (Ê/F̂ = 0.25 <= ĥ)"),
        Case((lift, "mass", 40.0, 20.0, 0.3, x0, L1, L2), "edge: the height limit binds (the corrected 'otherwise')"),
        Case((at_rest, "spring", 40.0, 10.0, 0.6, x0, L1, L2), "edge: spring, first pose at the rest point (τ = 0 there)"),
        Case((lift, "spring", 40.0, 10.0, 0.3, x0, L1, L2), "edge: the spring's stroke limit binds ('otherwise')"),
        Case((lift, "damper", 40.0, 10.0, 0.3, x0, L1, L2), "bad input: unknown load 'damper' must raise ValueError"),
        Case((np.array([0.5, 1.0]), "mass", 40.0, 10.0, 0.3, x0, L1, L2),
             "bad input: theta of shape (2,) instead of (n, 2) must raise ValueError"),
        Case((lift, "spring", -40.0, 10.0, 0.3, x0, L1, L2), "bad input: negative force limit must raise ValueError"),
    ]
    for _ in range(6):
        n = int(rng.integers(4, 30))
        th = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(0.2, 2.6, n)])
        cases.append(Case((th, str(rng.choice(["mass", "spring"])), float(rng.uniform(10, 100)),
                           float(rng.uniform(2, 40)), float(rng.uniform(0.1, 0.8)), rng.uniform(0.1, 0.5, 2),
                           float(rng.uniform(0.3, 0.6)), float(rng.uniform(0.3, 0.6))), "random trajectory and limits"))
    return cases


def _force_scenarios(rng):
    """The three loops of :data:`course_pkg.impedance.force_loop.SCENARIOS` (deterministic: rng unused)."""
    return [Case((name,), _fl.SCENARIOS[name]["label"]) for name in _fl.SCENARIOS]


#: The simulator exercise's bound: RMS force error after the observer's start-up (N).
FORCE_RMSE_BOUND_N = 2.0

EXERCISES = [
    Exercise(id="impedance.regressor", function="regressor", reference=regressor_reference,
             make_cases=_regressor_cases, points=2.0, summary="the identification regressor Λ (eq. 3), shape (2, 9)"),
    Exercise(id="impedance.least_squares", function="least_squares", reference=least_squares_reference,
             make_cases=_ls_cases, points=1.0, rtol=1e-6, atol=1e-8, summary="φ̂ by least squares (eq. 5)"),
    Exercise(id="impedance.observer_step", function="observer_step", reference=observer_step_reference,
             make_cases=_observer_cases, points=2.0, summary="one step of the integration-by-parts observer (eqs. 8, 10-12)"),
    Exercise(id="impedance.contact_force", function="contact_force", reference=contact_force_reference,
             make_cases=_force_cases, points=2.0, summary="joint torque to handle force, eq. (9), with θ2 = 0"),
    Exercise(id="impedance.computed_torque", function="computed_torque", reference=computed_torque_reference,
             make_cases=_ct_cases, points=2.0, summary="the computed-torque law with disturbance compensation (eq. 6)"),
    Exercise(id="impedance.impedance_force", function="impedance_force", reference=impedance_force_reference,
             make_cases=_impedance_cases, points=2.0,
             summary="one period of the impedance law driven by the force (eqs. 13-16)"),
    Exercise(id="impedance.load_torques", function="load_torques", reference=load_torques_reference,
             make_cases=_load_cases, points=2.0,
             summary="§V-A's mass or spring from the user's limits, rendered as joint torques Jᵀ F over a trajectory"),
    Exercise(id="impedance.force_estimate", function="force_estimate", reference=_fl.force_estimate,
             make_cases=_force_scenarios, points=3.0,
             summary="the sensorless force sensor (observer + eq. 9) in the DART loop of §VI-C",
             simulation=Simulation(run=_fl.run_force_estimate, bounds=(
                 Bound("force_rmse_N", "<=", FORCE_RMSE_BOUND_N, "N", "RMS force-estimate error"),))),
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
    "impedance.computed_torque": dict(same_step=(_ct.computed_torque, _ct.computed_torque_fast),
                                      key_cases=("Coriolis key case",), erratum=computed_torque_printed_h21),
    "impedance.impedance_force": dict(same_step=(_ic.impedance_step, _ic.impedance_acceleration,
                                                 _ic.ImpedanceController)),
    "impedance.load_torques": dict(same_step=(_ld.load_torques, _ld.weight_training_load, _ld.spring_load)),
    "impedance.force_estimate": dict(same_step=(_ob.ibp_observer_step, _ob.IBPObserver, _cf.contact_force)),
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
    "impedance.computed_torque": (
        "Eq. (6) cancels the model's dynamics and replaces them by a PD law on the tracking error: "
        "the bracket is the acceleration you want, M̂ turns it into torque, and Ĥθ̇ + Ĝ + B̂ - τ̂d "
        "adds what the arm needs at zero acceleration (all evaluated at the measured θ, θ̇).",
        "Ĥθ̇ + Ĝ + B̂ is Λ(θ, θ̇, 0) φ. The paper prints H21 twice: the one with θ̇1 is right "
        "(Ĥθ̇'s second entry is m2 l1 k2 sin θ2 θ̇1²). Gains must be positive.",
    ),
    "impedance.impedance_force": (
        "Eq. (14) is Newton's law of the virtual mass-spring-damper: the force F, minus the damper's "
        "and the spring's reaction relative to the rest point x0, divided by Mz, plus the virtual gravity g_z.",
        "Integrate (15)-(16) by semi-implicit Euler: first the velocity with the new acceleration, "
        "then the position with the new velocity. Mz must be positive; Bz and Kz not both zero on an axis.",
    ),
    "impedance.load_torques": (
        "First design the load from the user's limits (§V-A): the mass from F̂ = M g and the height "
        "from Ê = M g h, or the spring from F̂ = k Δx and Ê = k Δx²/2; a range limit can bind ('otherwise').",
        "A force F at the handle loads the joints with τ = Jᵀ(θ) F (the dual of eq. 9): the weight is "
        "[M g, 0] with x down (g = 10 m/s²), the spring -k (p(θ) - x0). Do it for every row of θ at once.",
    ),
    "impedance.force_estimate": (
        "The loop calls you once per control period with what the device measures (θ, θ̇ from the "
        "encoders, the motor torque τm): run one sample of your observer (exercise 3, the paper's φ and "
        "Ko = 30 1/s, the period dt you are given), then turn τ̂d into the handle force with eq. (9) (exercise 4).",
        "Return (F̂, state) and keep everything the observer needs in state: the loop hands it back "
        "unchanged next period (it starts as four zeros). Eq. (2) prints τd = [τd1 τd1]: each joint has its own.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)

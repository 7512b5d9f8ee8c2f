"""§V-A..C: choosing the virtual load (mass, spring, damper) from the user's limits.

Weight training with a mass (§V-A): lifting M by h costs the force F = M g and the energy
E = M g h. Given the user's limits F̂ (N), Ê (J) and ĥ (m)::

    if Ê / F̂ <= ĥ:  M = F̂ / g,  h = Ê / F̂       (energy binds before height)
    otherwise:      M = F̂ / g,  h = ĥ           (height binds)

The paper's "otherwise" line is garbled ("M = F̂/g and h is designed as M = Ĥ/g"); the right form
is h = ĥ with the same M. (The tempting M = Ê/(g ĥ) would need the force Ê/ĥ > F̂ in exactly
that branch: ``tests/test_impedance_control.py::test_weight_training_rule_otherwise_branch`` checks both limits
hold for our rule and fail
for that one.) The spring rule (§V-A) has the same structure, and prints correctly::

    if 2Ê / F̂ <= Δx̂:  k = F̂² / (2Ê),  Δx = 2Ê / F̂
    otherwise:        k = F̂ / Δx̂,     Δx = Δx̂

Aerobic exercise with a damper (§V-B): with the Hill-type line F = F0 - b0 |ẋ| pushing a damper b,
the speed is F0 / (b + b0) and the power P(b) = b F0² / (b + b0)², largest at b = b0 (maximum power
transfer), where P = F0² / (4 b0) and |ẋ| = F0 / (2 b0).

Early rehabilitation with a spring (§V-C): k = F̂ / x keeps the assistance k Δx below F̂ while the
patient lags the prescribed motion by less than the stroke x.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array, positive

#: The gravity of the virtual mass in the biceps experiment (g_z = [10 0]ᵀ m/s²).
G_VIRTUAL = 10.0


def weight_training_load(F_max, E_max, h_max, g=G_VIRTUAL) -> tuple[float, float]:
    """(M, h): the mass (kg) and lift height (m) for limits F̂ (N), Ê (J), ĥ (m) and gravity g (m/s²)."""
    F, E, h, gg = positive("F_max", F_max), positive("E_max", E_max), positive("h_max", h_max), positive("g", g)
    if E / F <= h:
        return F / gg, E / F
    return F / gg, h


def spring_load(F_max, E_max, dx_max) -> tuple[float, float]:
    """(k, Δx): spring stiffness (N/m) and stroke (m) for limits F̂ (N), Ê (J), Δx̂ (m)."""
    F, E, dx = positive("F_max", F_max), positive("E_max", E_max), positive("dx_max", dx_max)
    if 2 * E / F <= dx:
        return F * F / (2 * E), 2 * E / F
    return F / dx, dx


def damper_power(b, F0, b0) -> float:
    """Steady power (W) a user with Hill line F = F0 - b0|ẋ| puts into a damper b (N s/m)."""
    bb = positive("b", b)
    F, c = positive("F0", F0), positive("b0", b0)
    return bb * F * F / (bb + c) ** 2


def damper_load(F0, b0) -> tuple[float, float, float]:
    """(b, P, v): the best damper b = b0 (N s/m), its power F0²/(4 b0) (W) and speed F0/(2 b0) (m/s)."""
    F, c = positive("F0", F0), positive("b0", b0)
    return c, F * F / (4 * c), F / (2 * c)


def hill_b0(F0, v_free) -> float:
    """b0 (N s/m) from the open-circuit test (force F0 against a fixed load, N) and the
    short-circuit test (free speed v_free with no load, m/s): b0 = F0 / v_free."""
    return positive("F0", F0) / positive("v_free", v_free)


def rehabilitation_spring(F_assist_max, distance) -> float:
    """k = F̂ / x (N/m): the spring whose assistance stays below F̂ (N) over a stroke x (m)."""
    return positive("F_assist_max", F_assist_max) / positive("distance", distance)


# --- the rules with the stroke's dynamics (the paper's rules count only gravity or the spring) ----
#
# The impedance (13) the user pushes is M ẍ + B ẋ + K (x - x0) - M g, not M g or k Δx alone. For a
# minimum-jerk stroke of length s in T seconds, x(τ) = s p(τ/T) with p(u) = 10u³ - 15u⁴ + 6u⁵, the
# force along the stroke and the energy at its end are
#
#     F(u) = M g + K s p(u) + M s p''(u) / T² + B s p'(u) / T,
#     E    = M g s + K s² / 2 + B s² (10/7) / T          (∫ p'(u)² du = 10/7; ẋ = 0 at the end).
#
# With B > 0 both exceed the static F = M g (k Δx) and E = M g h (k Δx²/2) for any finite T: the
# paper's own rule cannot keep its limits. The rules below pick the load whose *dynamic* peak
# force and energy meet ``margin`` times the limits; the margin covers the user's deviation
# from the planned stroke (the results page measures it).

#: ∫₀¹ p'(u)² du for the minimum-jerk shape p(u) = 10u³ - 15u⁴ + 6u⁵.
MIN_JERK_SPEED_SQUARED = 10.0 / 7.0
#: The fraction of the user's limits the dynamic rules aim at.
DESIGN_MARGIN = 0.95


def _min_jerk(n: int = 4001):
    """u, p(u), p'(u), p''(u) of the minimum-jerk shape on [0, 1]."""
    u = np.linspace(0.0, 1.0, n)
    return (u, 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5, 30 * u ** 2 - 60 * u ** 3 + 30 * u ** 4,
            60 * u - 180 * u ** 2 + 120 * u ** 3)


def stroke_peak_force(M, B, K, g, stroke, stroke_time) -> float:
    """Largest force (N) along a minimum-jerk stroke of ``stroke`` m in ``stroke_time`` s against
    the impedance M (kg), B (N s/m), K (N/m) under gravity g (m/s², along the stroke's resistance):
    max_u [M g + K s p(u) + M s p''(u)/T² + B s p'(u)/T]."""
    M, B, K, g = (float(v) for v in (M, B, K, g))
    s, T = positive("stroke", stroke), positive("stroke_time", stroke_time)
    _, p, dp, ddp = _min_jerk()
    return float((M * g + K * s * p + M * s * ddp / T ** 2 + B * s * dp / T).max())


def stroke_energy(M, B, K, g, stroke, stroke_time) -> float:
    """Energy (J) the user gives over that stroke: M g s + K s²/2 + B s² (10/7) / T."""
    M, B, K, g = (float(v) for v in (M, B, K, g))
    s, T = positive("stroke", stroke), positive("stroke_time", stroke_time)
    return M * g * s + 0.5 * K * s * s + B * s * s * MIN_JERK_SPEED_SQUARED / T


def weight_training_load_dynamic(F_max, E_max, B, stroke_time, g=G_VIRTUAL, margin=DESIGN_MARGIN):
    """(M, h): mass (kg) and lift height (m) whose minimum-jerk lift in ``stroke_time`` s through the
    damper B (N s/m) reaches ``margin`` F̂ (N) at its peak and ``margin`` Ê (J) at its top
    (:func:`stroke_peak_force`, :func:`stroke_energy` with K = 0). The static rule's h = Ê/F̂ and
    M = F̂/g are the limit B → 0, T → ∞."""
    from scipy.optimize import brentq

    F, E = margin * positive("F_max", F_max), margin * positive("E_max", E_max)
    T, gg = positive("stroke_time", stroke_time), positive("g", g)
    B = float(B)
    if B < 0:
        raise ValueError(f"B must be non-negative, got {B}")
    c = B * MIN_JERK_SPEED_SQUARED / T

    def mass(h):
        return (E - c * h * h) / (gg * h)

    h_top = (E / c) ** 0.5 if c > 0 else 1e3 * E / F      # where the mass the energy allows is 0
    h = brentq(lambda h: stroke_peak_force(mass(h), B, 0.0, gg, h, T) - F, 1e-6 * E / F, 0.999 * h_top,
               xtol=1e-12)
    return float(mass(h)), float(h)


def spring_load_dynamic(F_max, E_max, M, B, stroke_time, margin=DESIGN_MARGIN):
    """(k, Δx): spring stiffness (N/m) and stroke (m) whose minimum-jerk stretch in ``stroke_time``
    s with the virtual mass M (kg) and damper B (N s/m) reaches ``margin`` F̂ (N) at its peak and
    ``margin`` Ê (J) at its end (:func:`stroke_peak_force`, :func:`stroke_energy` with g = 0)."""
    from scipy.optimize import brentq

    F, E = margin * positive("F_max", F_max), margin * positive("E_max", E_max)
    T, MM = positive("stroke_time", stroke_time), positive("M", M)
    B = float(B)
    if B < 0:
        raise ValueError(f"B must be non-negative, got {B}")
    c = B * MIN_JERK_SPEED_SQUARED / T

    def stiffness(dx):
        return 2 * (E - c * dx * dx) / (dx * dx)

    dx_top = (E / c) ** 0.5 if c > 0 else 1e3 * E / F
    dx = brentq(lambda d: stroke_peak_force(MM, B, stiffness(d), 0.0, d, T) - F, 1e-6 * E / F, 0.999 * dx_top,
                xtol=1e-12)
    return float(stiffness(dx)), float(dx)


#: The loads :func:`load_torques` renders.
LOADS = ("mass", "spring")


def load_torques(theta, load, F_max, E_max, range_max, x0, l1, l2):
    """The designed load (§V-A) and the joint torques that render it along a trajectory.

    ``load`` = ``"mass"``: (M, h) = :func:`weight_training_load` (g = 10 m/s², the biceps
    experiment's g_z); the handle force is the weight F = [M g, 0] (x points down).
    ``load`` = ``"spring"``: (k, Δx) = :func:`spring_load`; F = -k (p(θ) - x0), p the handle position
    (forward kinematics). The motors render F at the handle with τ = Jᵀ(θ) F at every sample
    (static duality, the inverse of eq. 9).

    theta : joint trajectory (rad), shape (n, 2); F_max (N), E_max (J), range_max (m: ĥ or Δx̂);
    x0 : the spring's rest point (m), shape (2,) (unused for the mass); l1, l2 (m).
    Returns ``(design, tau)``: design = [M, h] or [k, Δx], shape (2,), and tau, shape (n, 2) (N m).
    """
    from course_pkg.impedance.dynamics import _lengths

    th = as_float_array("theta", theta, (None, 2))
    if load not in LOADS:
        raise ValueError(f"load must be one of {LOADS}, got {load!r}")
    c = as_float_array("x0", x0, (2,))
    a, b = _lengths(l1, l2)
    s1, c1 = np.sin(th[:, 0]), np.cos(th[:, 0])
    s12, c12 = np.sin(th[:, 0] + th[:, 1]), np.cos(th[:, 0] + th[:, 1])
    if load == "mass":
        design = np.array(weight_training_load(F_max, E_max, range_max, G_VIRTUAL))
        F = np.broadcast_to([design[0] * G_VIRTUAL, 0.0], th.shape)
    else:
        design = np.array(spring_load(F_max, E_max, range_max))
        p = np.stack([a * c1 + b * c12, a * s1 + b * s12], axis=1)
        F = -design[0] * (p - c)
    tau = np.stack([(-a * s1 - b * s12) * F[:, 0] + (a * c1 + b * c12) * F[:, 1],
                    -b * s12 * F[:, 0] + b * c12 * F[:, 1]], axis=1)
    return design, tau

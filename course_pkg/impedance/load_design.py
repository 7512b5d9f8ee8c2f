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

from course_pkg.validation import positive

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

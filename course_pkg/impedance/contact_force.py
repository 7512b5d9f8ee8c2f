"""§IV, eq. (9): the contact force at the handle from the estimated joint disturbance.

A force F (N) at the handle shows up at the joints as τd = Jᵀ(θ) F, so F̂ = J⁻ᵀ(θ) τ̂d while
J is invertible (det J = l1 l2 sin θ2 ≠ 0). When the arm is **straight** (θ2 = 0) both joints
feel only the component of F perpendicular to the arm, t = [-sin θ1, cos θ1]: τd1 = (l1 + l2) t·F,
τd2 = l2 t·F; the radial component cannot be observed, and eq. (9)'s second branch returns the
tangential part F̂ = t τ̂d1 / (l1 + l2). Floating-point angles are never exactly 0, and 1/sin θ2
amplifies the observer's error without bound as θ2 → 0, so "straight" here means
|sin θ2| < ``singular_tol`` with cos θ2 > 0 (documented saturation of the gain 1/sin θ2).

The **folded** arm (θ2 = ±π) is singular too and the paper gives no formula: it raises
``ValueError`` (the device's working range, θ2 ∈ [0, π/2] in the experiments, never gets there).
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.impedance.dynamics import L1, L2
from course_pkg.validation import as_float_array, positive

#: |sin θ2| below which the arm counts as straight (eq. 9, second branch).
SINGULAR_TOL = 0.05


def contact_force(tau_d, theta, l1: float = L1, l2: float = L2, singular_tol: float = SINGULAR_TOL) -> np.ndarray:
    """F̂ = f_inv-sta(τ̂d, θ) of eq. (9), shape (2,) (N), in the handle frame [x (down), y].

    tau_d : estimated joint disturbance (N m), shape (2,); theta : joint angles (rad), shape (2,).
    Raises ``ValueError`` for NaN input, non-positive lengths, or the folded arm (θ2 near ±π).
    """
    tau = as_float_array("tau_d", tau_d, (2,))
    t = as_float_array("theta", theta, (2,))
    a, b = positive("l1", l1), positive("l2", l2)
    tol = positive("singular_tol", singular_tol)
    s1, c1 = math.sin(t[0]), math.cos(t[0])
    s2, c2 = math.sin(t[1]), math.cos(t[1])
    if abs(s2) < tol:
        if c2 < 0:
            raise ValueError(f"theta = {t}: the arm is folded (theta2 near ±pi), J is singular and eq. (9) "
                             "has no branch for it; the contact force is not observable")
        return np.array([-s1, c1]) * tau[0] / (a + b)
    s12, c12 = math.sin(t[0] + t[1]), math.cos(t[0] + t[1])
    # Jᵀ F = τ  with  Jᵀ = [[-a s1 - b s12, a c1 + b c12], [-b s12, b c12]],  det Jᵀ = a b sin θ2
    det = a * b * s2
    fx = (b * c12 * tau[0] - (a * c1 + b * c12) * tau[1]) / det
    fy = (b * s12 * tau[0] - (a * s1 + b * s12) * tau[1]) / det
    return np.array([fx, fy])


def joint_torque(force, theta, l1: float = L1, l2: float = L2) -> np.ndarray:
    """τ = Jᵀ(θ) F: the joint torques (N m, shape (2,)) of a handle force F (N, shape (2,))."""
    f = as_float_array("force", force, (2,))
    t = as_float_array("theta", theta, (2,))
    a, b = positive("l1", l1), positive("l2", l2)
    s1, c1, s12, c12 = math.sin(t[0]), math.cos(t[0]), math.sin(t[0] + t[1]), math.cos(t[0] + t[1])
    return np.array([(-a * s1 - b * s12) * f[0] + (a * c1 + b * c12) * f[1], -b * s12 * f[0] + b * c12 * f[1]])

"""§III-A, eq. (6): computed-torque trajectory following with disturbance compensation::

    τm = M̂(θ)[θ̈r + Kp(θr - θ) + Kd(θ̇r - θ̇)] + Ĥ(θ, θ̇)θ̇ + Ĝ(θ) + B̂(θ̇) - τ̂d

With an exact model and τ̂d = τd the error obeys ë + Kd ė + Kp e = 0 for each joint.
"""

from __future__ import annotations

import numpy as np

from course_pkg.impedance import _fast
from course_pkg.impedance.dynamics import PHI_PAPER, check_phi
from course_pkg.validation import as_float_array

#: Default computed-torque gains (1/s², 1/s): ωn = 20 rad/s, ζ = 1.
KP_CT = (400.0, 400.0)
KD_CT = (40.0, 40.0)


def computed_torque(theta_r, dtheta_r, ddtheta_r, theta, dtheta, phi=PHI_PAPER, Kp=KP_CT, Kd=KD_CT,
                    tau_d_hat=(0.0, 0.0)) -> np.ndarray:
    """τm of eq. (6), shape (2,) (N m). Kp, Kd: the diagonals (shape (2,), positive)."""
    args = [as_float_array(n, v, (2,)) for n, v in (("theta_r", theta_r), ("dtheta_r", dtheta_r),
                                                    ("ddtheta_r", ddtheta_r), ("theta", theta),
                                                    ("dtheta", dtheta), ("tau_d_hat", tau_d_hat))]
    kp, kd = as_float_array("Kp", Kp, (2,)), as_float_array("Kd", Kd, (2,))
    if np.any(kp <= 0) or np.any(kd <= 0):
        raise ValueError(f"Kp and Kd must be positive, got Kp={kp}, Kd={kd}")
    p = tuple(float(v) for v in check_phi(phi))
    return np.array(computed_torque_fast(*(tuple(a) for a in args[:5]), p, tuple(kp), tuple(kd), tuple(args[5])))


def computed_torque_fast(tr, dtr, ddtr, t, w, p, kp, kd, tau_hat) -> tuple:
    """Eq. (6) on floats (no checks), for the 1 kHz loop."""
    v1 = ddtr[0] + kp[0] * (tr[0] - t[0]) + kd[0] * (dtr[0] - w[0])
    v2 = ddtr[1] + kp[1] * (tr[1] - t[1]) + kd[1] * (dtr[1] - w[1])
    m11, m12, m22 = _fast.mass(t[1], p)
    n1, n2 = _fast.bias(t[0], t[1], w[0], w[1], p)
    return m11 * v1 + m12 * v2 + n1 - tau_hat[0], m12 * v1 + m22 * v2 + n2 - tau_hat[1]

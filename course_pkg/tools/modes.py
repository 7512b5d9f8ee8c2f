"""A mass-spring-damper as a python-control transfer function, and what its poles say."""

from __future__ import annotations

import numpy as np

from course_pkg.validation import non_negative, positive


def mass_spring_damper_characteristics(mass, damping, stiffness) -> tuple:
    """Characteristics of :math:`G(s) = X(s)/F(s) = 1/(m s^2 + c s + k)` (force in N to position in m).

    ``mass`` m (kg) > 0, ``damping`` c (N·s/m) >= 0, ``stiffness`` k (N/m) > 0. The transfer function
    is built with ``control.tf``; from its poles :math:`p_{1,2}`:
    :math:`\\omega_n = \\sqrt{p_1 p_2}` (rad/s), :math:`\\zeta = -(p_1 + p_2)/(2\\omega_n)`; the static
    gain is :math:`G(0) = 1/k`; the step response overshoots its final value by
    :math:`100\\,e^{-\\pi\\zeta/\\sqrt{1-\\zeta^2}}` % when :math:`\\zeta < 1`, else 0.

    Returns ``(poles, natural_frequency, damping_ratio, dc_gain, overshoot_percent)``: the poles a
    complex array (2,) sorted by real, then imaginary part (``numpy.sort``), ω_n (rad/s), ζ, G(0)
    (m/N) and the overshoot (%), floats.
    """
    import control as ct

    m, c, k = positive("mass", mass), non_negative("damping", damping), positive("stiffness", stiffness)
    G = ct.tf([1.0], [m, c, k])
    poles = np.sort(np.asarray(G.poles(), dtype=complex))
    wn = float(np.sqrt(np.real(np.prod(poles))))
    zeta = float(-np.real(np.sum(poles)) / (2 * wn))
    overshoot = 100.0 * float(np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))) if zeta < 1 else 0.0
    return poles, wn, zeta, float(np.real(G.dcgain())), overshoot

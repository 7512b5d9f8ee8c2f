"""Scalar (pure-float) kernels of the model, for the 1 kHz loop.

numpy pays about a microsecond per call on 2-element arrays, and the closed loop calls the model a
dozen times per step; these functions do the same arithmetic as :mod:`course_pkg.impedance.dynamics`
on Python floats (``tests/test_impedance_dynamics.py`` checks that they agree).
"""

from __future__ import annotations

from math import cos, sin


def sgn(x: float) -> float:
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def mass(t2: float, p) -> tuple:
    """(M11, M12, M22)."""
    c2 = cos(t2)
    m12 = p[1] + p[2] * c2
    return p[0] + p[1] + 2 * p[2] * c2, m12, p[1]


def bias(t1: float, t2: float, w1: float, w2: float, p, friction: bool = True) -> tuple:
    """H θ̇ + G (+ B): the torque the model needs at zero acceleration, (n1, n2)."""
    h = p[2] * sin(t2)
    s12 = sin(t1 + t2)
    n1 = -h * (2 * w1 * w2 + w2 * w2) + p[3] * sin(t1) + p[4] * s12
    n2 = h * w1 * w1 + p[4] * s12
    if friction:
        n1 += p[5] * sgn(w1) + p[7] * w1
        n2 += p[6] * sgn(w2) + p[8] * w2
    return n1, n2


def solve2(m11: float, m12: float, m22: float, b1: float, b2: float) -> tuple:
    """M⁻¹ b for the symmetric 2×2 M."""
    det = m11 * m22 - m12 * m12
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det

"""The tools chapter: the planar two-link arm of ``models/two_link_arm.urdf``.

Its kinematics are the reference answers of the tools exercises, and the tests check them against
DART's own forward kinematics and Jacobian of the same URDF.
"""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array, positive

#: Link lengths of ``models/two_link_arm.urdf`` (m).
L1, L2 = 0.5, 0.4
#: Link masses of ``models/two_link_arm.urdf`` (kg), uniform rods.
M1, M2 = 2.0, 1.0
#: Gravitational acceleration (m/s²); the tools chapter points it along −y.
GRAVITY = 9.81


def two_link_forward_kinematics(theta, l1: float, l2: float) -> np.ndarray:
    """Hand position of a planar two-link arm.

    .. math:: x = l_1\\cos\\theta_1 + l_2\\cos(\\theta_1+\\theta_2),\\quad
              y = l_1\\sin\\theta_1 + l_2\\sin(\\theta_1+\\theta_2)

    theta : shape (2,), joint angles (rad), θ2 relative to the upper arm.
    l1, l2 : link lengths (m), positive.
    Returns shape (2,): [x, y] (m) in the base frame.
    """
    t = as_float_array("theta", theta, (2,))
    a, b = positive("l1", l1), positive("l2", l2)
    s = t[0] + t[1]
    return np.array([a * np.cos(t[0]) + b * np.cos(s), a * np.sin(t[0]) + b * np.sin(s)])


def two_link_jacobian(theta, l1: float, l2: float) -> np.ndarray:
    """Jacobian ∂[x, y]/∂[θ1, θ2] of :func:`two_link_forward_kinematics`, shape (2, 2) (m/rad).

    .. math:: J = \\begin{bmatrix} -l_1 s_1 - l_2 s_{12} & -l_2 s_{12} \\\\
                                   \\phantom{-}l_1 c_1 + l_2 c_{12} & \\phantom{-}l_2 c_{12} \\end{bmatrix}
    """
    t = as_float_array("theta", theta, (2,))
    a, b = positive("l1", l1), positive("l2", l2)
    s1, c1 = np.sin(t[0]), np.cos(t[0])
    s12, c12 = np.sin(t[0] + t[1]), np.cos(t[0] + t[1])
    return np.array([[-a * s1 - b * s12, -b * s12], [a * c1 + b * c12, b * c12]])

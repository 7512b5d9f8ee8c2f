"""Homogeneous transforms: the 4x4 matrices a meshcat path carries, composed along a chain."""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array


def chain_transform(axes, angles, translations) -> np.ndarray:
    """The 4x4 pose of the last frame of a chain of joints, in the base frame.

    Joint i (rows of ``axes`` shape (n, 3), ``angles`` shape (n,) in rad, ``translations`` shape
    (n, 3) in m) is the transform :math:`T_i = \\mathrm{Trans}(p_i)\\,\\mathrm{Rot}(u_i, q_i)` of
    meshcat's ``translation_matrix(p) @ rotation_matrix(q, u)``: move by :math:`p_i` in the parent
    frame, then rotate by :math:`q_i` about the axis :math:`u_i` (any non-zero length; it is
    normalised). The chain is :math:`T = T_1 T_2 \\cdots T_n` (n >= 1), with each rotation by
    Rodrigues' formula :math:`R = I + \\sin q\\,[u]_\\times + (1-\\cos q)[u]_\\times^2`.

    Returns the (4, 4) homogeneous matrix ``[[R, p], [0, 0, 0, 1]]``.
    """
    u = as_float_array("axes", axes, (None, 3))
    q = as_float_array("angles", angles, (None,))
    p = as_float_array("translations", translations, (None, 3))
    if len(u) == 0:
        raise ValueError("axes must have at least one row (one joint)")
    if len(q) != len(u) or len(p) != len(u):
        raise ValueError(f"axes, angles and translations must have the same length, got {len(u)}, {len(q)}, {len(p)}")
    norms = np.linalg.norm(u, axis=1)
    if np.any(norms < 1e-12):
        raise ValueError(f"axes must be non-zero, row {int(np.argmin(norms))} is {u[int(np.argmin(norms))]}")
    u = u / norms[:, None]
    K = np.zeros((len(u), 3, 3))                      # [u]x for every joint
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -u[:, 2], u[:, 1], -u[:, 0]
    K -= np.transpose(K, (0, 2, 1))
    R = np.eye(3) + np.sin(q)[:, None, None] * K + (1 - np.cos(q))[:, None, None] * (K @ K)
    T = np.zeros((len(u), 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, p, 1.0
    out = np.eye(4)
    for Ti in T:
        out = out @ Ti
    return out

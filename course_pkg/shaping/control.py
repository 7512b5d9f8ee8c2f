"""Section II.B: the feedforward of eq. (6) -- the elastic-joint inverse dynamics of eq. (4) with the
dots restored -- and the motor-side PD of eq. (7).

Corrected eq. (4): from (1) ``tau_e = M q'' + n``, from (3) ``Gr theta = q + K^-1 tau_e``; two time
derivatives and (2) give

    tau = B Gr^-1 { K^-1 [ M q'''' + 2 M' q''' + M'' q'' + n'' ] + q'' } + Gr [ M q'' + n ],

because ``d^2/dt^2 (M q'') = M q'''' + 2 M' q''' + M'' q''``. The printed (4) reads
``2 M' q''`` (two dots lost) for the middle term.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.shaping.model import ElasticArm
from course_pkg.validation import as_float_array, positive


def _d1(f, h):
    """First time derivative by 4th-order central differences along axis 0 (edges held)."""
    p = np.concatenate([f[:1], f[:1], f, f[-1:], f[-1:]], axis=0)
    return (-p[4:] + 8 * p[3:-1] - 8 * p[1:-3] + p[:-4]) / (12 * h)


def _d2(f, h):
    p = np.concatenate([f[:1], f[:1], f, f[-1:], f[-1:]], axis=0)
    return (-p[4:] + 16 * p[3:-1] - 30 * p[2:-2] + 16 * p[1:-3] - p[:-4]) / (12 * h * h)


@dataclass
class Feedforward:
    """The feedforward torques and the references of the PD along a sampled trajectory, (n, 6) each."""

    u_ff: np.ndarray
    ref: np.ndarray
    ref_d: np.ndarray
    tau_e: np.ndarray


def link_terms_along(arm: ElasticArm, Q: np.ndarray):
    """``M(q(t))`` (n, 6, 6) and ``n(q(t), q'(t))`` (n, 6) along a sampled trajectory ``Q`` (5, n, 6)."""
    steps = Q.shape[1]
    M = np.empty((steps, arm.n, arm.n))
    nv = np.empty((steps, arm.n))
    for k in range(steps):
        M[k], nv[k] = arm.link_terms(Q[0, k], Q[1, k])
    return M, nv


def elastic_inverse_dynamics(arm: ElasticArm, Q, dt, stiffness=None, corrected: bool = True) -> Feedforward:
    """Eq. (6) along ``Q`` (shape (5, n, 6): q and its first four derivatives, sampled every ``dt`` s,
    e.g. from :func:`course_pkg.shaping.shapers.shaped_derivatives`).

    ``M'``, ``M''`` and ``n''`` are time derivatives of the *model terms* along the trajectory (4th-order
    central differences of DART's M and n on the sample grid); the derivatives of q come from ``Q``
    (eq. 32) and are never differentiated numerically. ``stiffness`` is the controller's estimate of
    K (default: the true K; ``np.inf`` gives the rigid-joint feedforward). ``corrected=False`` uses
    the middle term as printed, ``2 M' q''``.

    The PD reference returned is the motor position that eq. (3) asks for, ``Gr theta_d = q_d + K^-1
    tau_e``, and its rate (see :func:`pd_feedback`).
    """
    Q = as_float_array("Q", Q)
    if Q.ndim != 3 or Q.shape[0] != 5 or Q.shape[2] != arm.n:
        raise ValueError(f"Q must have shape (5, n, {arm.n}), got {Q.shape}")
    h = positive("dt", dt)
    K = arm.K if stiffness is None else np.broadcast_to(np.asarray(stiffness, dtype=float), (arm.n,))
    if np.any(~(K > 0)):
        raise ValueError("stiffness must be positive (np.inf for rigid joints)")
    q, qd, qdd, qddd, q4 = Q
    M, nv = link_terms_along(arm, Q)
    Md, Mdd = _d1(M, h), _d2(M, h)
    nd, ndd = _d1(nv, h), _d2(nv, h)
    mv = lambda A, x: np.einsum("kij,kj->ki", A, x)  # noqa: E731
    tau_e = mv(M, qdd) + nv
    middle = qddd if corrected else qdd
    tau_e_dd = mv(M, q4) + 2 * mv(Md, middle) + mv(Mdd, qdd) + ndd
    tau_e_d = mv(Md, qdd) + mv(M, qddd) + nd
    Kinv = 1.0 / K
    u_ff = arm.B / arm.Gr * (Kinv * tau_e_dd + qdd) + arm.Gr * tau_e
    return Feedforward(u_ff=u_ff, ref=q + Kinv * tau_e, ref_d=qd + Kinv * tau_e_d, tau_e=tau_e)


def pd_feedback(ref, ref_d, theta, thetad, gr, kp, kv):
    """Motor-side PD, eq. (7): ``u_FB = Kp (ref - Gr theta) + Kv (ref' - Gr theta')`` (N m).

    The paper writes ``ref = q_d``. With gravity that leaves the link ``K^-1 g`` off target at rest
    (the spring must deflect to carry the arm), so the course uses ``ref = q_d + K^-1 tau_e,d``, the
    motor position eq. (3) needs; both are the same for a rigid joint (K -> inf).
    """
    ref = as_float_array("ref", ref)
    ref_d = as_float_array("ref_d", ref_d, ref.shape)
    theta = as_float_array("theta", theta, ref.shape)
    thetad = as_float_array("thetad", thetad, ref.shape)
    gr, kp, kv = (as_float_array(n, v) for n, v in (("gr", gr), ("kp", kp), ("kv", kv)))
    return kp * (ref - gr * theta) + kv * (ref_d - gr * thetad)

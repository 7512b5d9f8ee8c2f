"""Damped-least-squares inverse kinematics on DART's Jacobians (the arms' motion of paper 4, §V).

The paper moves "the dual arms ... toward the positions nearby the corner coordinates first.
Afterwards, the dual arms were moved to the centers of the holding place along a line trajectory"
without saying how joint angles are found. We use damped least squares (Wampler 1986; Nakamura &
Hanafusa 1986), the standard choice for a redundant 7-DOF arm near singularities:

    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e                                     (DLS)

which is the minimiser of ‖J Δq − e‖² + λ² ‖Δq‖²: plain least squares on the stacked system
``[J; λ I] Δq = [e; 0]`` (:func:`dls_step_lstsq`, the library twin the tests compare with).
``J`` is the 6×n world Jacobian DART gives for the tool centre point (rows: angular, then linear —
DART's order), ``e`` the 6-vector of the rotation error (axis·angle, rad) and the position error (m)
in the robot frame.

From the straight, hanging arm (q = 0) the elbow is singular: nothing shortens the stretched arm,
the steps bend the elbow against its limit and the solve stalls about 0.3 m from a holding point;
from the bent home pose (:data:`course_pkg.vision.robot.HOME_ARM`) a few iterations reach 0.1 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float_array, non_negative, positive, positive_int

#: Iterate until the position error is below this (m) and the rotation error below ROTATION_TOL.
POSITION_TOL = 1e-4
ROTATION_TOL = 1e-3
#: Default damping λ (the units of e: a mix of rad and m; 0.05 keeps steps bounded near singularities).
DAMPING = 0.05
#: The largest Cartesian error (m, rad) fed to one step: beyond it the linearisation is poor.
MAX_STEP = 0.5


def dls_step(J, error, damping: float) -> np.ndarray:
    """One damped-least-squares step ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` (see the module docstring).

    ``J``: (m, n) Jacobian; ``error``: (m,) task-space error; ``damping``: λ ≥ 0 (λ = 0 is the
    pseudo-inverse step, undefined at a singularity). Returns Δq, shape (n,).
    """
    J = as_float_array("J", J)
    if J.ndim != 2 or J.shape[0] == 0 or J.shape[1] == 0:
        raise ValueError(f"J must be a non-empty 2-D matrix, got shape {J.shape}")
    e = as_float_array("error", error, (J.shape[0],))
    lam = non_negative("damping", damping)
    try:
        return _dls(J, e, lam)
    except np.linalg.LinAlgError:
        raise ValueError("damping must be > 0 when J is rank-deficient (J Jᵀ is singular)") from None


def _dls(J: np.ndarray, e: np.ndarray, lam: float) -> np.ndarray:
    """:func:`dls_step` without the argument checks (the solver's inner loop)."""
    A = J @ J.T
    A[np.diag_indices_from(A)] += lam * lam
    return J.T @ np.linalg.solve(A, e)


def dls_step_lstsq(J, error, damping: float) -> np.ndarray:
    """The same step as :func:`dls_step`, as the least-squares solution of ``[J; λI] Δq = [e; 0]``
    by ``scipy.linalg.lstsq`` (the library twin)."""
    from scipy.linalg import lstsq

    J = as_float_array("J", J)
    e = as_float_array("error", error, (J.shape[0],))
    lam = non_negative("damping", damping)
    A = np.vstack([J, lam * np.eye(J.shape[1])])
    b = np.concatenate([e, np.zeros(J.shape[1])])
    return lstsq(A, b)[0]


def rotation_error(R_target, R) -> np.ndarray:
    """The rotation (axis·angle, rad, (3,), robot frame) that takes ``R`` onto ``R_target``:
    ``log(R_target Rᵀ)``, through the unit quaternion (Shepperd's method: robust at 180°).

    Hand-written because it runs in the IK's inner loop; the tests compare it with
    ``scipy.spatial.transform.Rotation.as_rotvec``.
    """
    M = np.asarray(R_target) @ np.asarray(R).T
    tr = M[0, 0] + M[1, 1] + M[2, 2]
    k = int(np.argmax([tr, M[0, 0], M[1, 1], M[2, 2]]))
    if k == 0:
        w = np.sqrt(1.0 + tr) / 2
        v = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]]) / (4 * w)
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        v = np.zeros(3)
        v[i] = np.sqrt(max(1.0 + M[i, i] - M[j, j] - M[m, m], 0.0)) / 2
        w = (M[m, j] - M[j, m]) / (4 * v[i])
        v[j] = (M[j, i] + M[i, j]) / (4 * v[i])
        v[m] = (M[m, i] + M[i, m]) / (4 * v[i])
    if w < 0:  # the shorter of the two rotations
        w, v = -w, -v
    s = np.linalg.norm(v)
    if s < 1e-12:
        return 2.0 * v  # small angle: log ≈ 2 v
    return (2.0 * np.arctan2(s, w) / s) * v


def pose_error(T_target, T) -> np.ndarray:
    """The 6-vector (rotation error, rad; position error, m) from pose ``T`` to ``T_target`` (4×4),
    in DART's Jacobian row order (angular first)."""
    return np.concatenate([rotation_error(T_target[:3, :3], T[:3, :3]), T_target[:3, 3] - T[:3, 3]])


@dataclass
class IKResult:
    """``q``: all skeleton positions (ndofs,) after the solve; ``iterations``; ``position_error``
    (m) and ``rotation_error`` (rad) at the end; ``converged`` (both below their tolerances);
    ``history``: (iterations + 1, 2) position and rotation error before each step and at the end."""

    q: np.ndarray
    iterations: int
    position_error: float
    rotation_error: float
    converged: bool
    history: np.ndarray | None = None


def jacobian(skeleton, body_name: str, dofs) -> np.ndarray:
    """DART's world Jacobian (6, len(dofs)) of body ``body_name``'s origin over the skeleton DOF
    indices ``dofs`` (rows: angular, linear), at the skeleton's current positions."""
    body = skeleton.getBodyNode(body_name)
    if body is None:
        raise ValueError(f"body_name {body_name!r} is not a body of {skeleton.getName()}")
    return _jacobian(body, _columns(body, dofs))


def _columns(body, dofs) -> list:
    """For each DOF in ``dofs``: its column in the body's dependent Jacobian, or None."""
    dep = [body.getDependentGenCoordIndex(i) for i in range(body.getNumDependentGenCoords())]
    return [dep.index(d) if d in dep else None for d in dofs]


_ORIGIN = np.zeros(3)


def _jacobian(body, columns) -> np.ndarray:
    J_dep = np.asarray(body.getWorldJacobian(_ORIGIN))
    J = np.zeros((6, len(columns)))
    for col, c in enumerate(columns):
        if c is not None:  # a DOF the body does not depend on has a zero column
            J[:, col] = J_dep[:, c]
    return J


def solve(skeleton, body_name: str, T_target, dofs, *, q0=None, damping: float = DAMPING,
          position_tol: float = POSITION_TOL, rotation_tol: float = ROTATION_TOL,
          max_iterations: int = 100, orientation: bool = True) -> IKResult:
    """Move ``dofs`` of ``skeleton`` until body ``body_name`` reaches ``T_target`` (4×4, robot frame).

    Iterates ``q[dofs] += dls_step(J, e, damping)`` with ``J`` from :func:`jacobian` and ``e`` from
    :func:`pose_error` (the error clipped to :data:`MAX_STEP`), the joints clipped to their limits.
    ``q0`` (ndofs,) is the start (default: the skeleton's current positions); only ``dofs`` change.
    With ``orientation=False`` only the position (the 3 linear rows) is solved for.
    The skeleton is left at the solution. Raises ``ValueError`` for a bad target or arguments; an
    unreachable target is not an error: ``converged`` is False and the errors say how far it is.
    """
    T_target = as_float_array("T_target", T_target, (4, 4))
    if not np.allclose(T_target[:3, :3] @ T_target[:3, :3].T, np.eye(3), atol=1e-6) or \
            not np.allclose(T_target[3], [0, 0, 0, 1]):
        raise ValueError("T_target must be a homogeneous rigid transform (orthonormal rotation, last row 0 0 0 1)")
    dofs = [int(d) for d in np.atleast_1d(np.asarray(dofs))]
    n = skeleton.getNumDofs()
    if not dofs or any(d < 0 or d >= n for d in dofs) or len(set(dofs)) != len(dofs):
        raise ValueError(f"dofs must be distinct DOF indices in [0, {n}), got {dofs}")
    positive("damping", damping)
    positive("position_tol", position_tol)
    positive("rotation_tol", rotation_tol)
    max_iterations = positive_int("max_iterations", max_iterations)
    q = skeleton.getPositions() if q0 is None else as_float_array("q0", q0, (n,)).copy()
    lower = np.asarray(skeleton.getPositionLowerLimits())[dofs]
    upper = np.asarray(skeleton.getPositionUpperLimits())[dofs]
    body = skeleton.getBodyNode(body_name)
    if body is None:
        raise ValueError(f"body_name {body_name!r} is not a body of {skeleton.getName()}")
    rows = slice(0, 6) if orientation else slice(3, 6)
    columns = _columns(body, dofs)

    skeleton.setPositions(q)
    it = 0
    history = []
    while True:
        T = np.asarray(body.getWorldTransform().matrix())
        e = pose_error(T_target, T)
        pos_err, rot_err = float(np.linalg.norm(e[3:])), float(np.linalg.norm(e[:3]))
        history.append((pos_err, rot_err))
        done = pos_err <= position_tol and (rot_err <= rotation_tol or not orientation)
        if done or it >= max_iterations:
            return IKResult(q=q.copy(), iterations=it, position_error=pos_err,
                            rotation_error=rot_err, converged=done, history=np.array(history))
        e = e[rows]
        norm = np.linalg.norm(e)
        if norm > MAX_STEP:
            e = e * (MAX_STEP / norm)
        J = _jacobian(body, columns)[rows]
        q[dofs] = np.clip(q[dofs] + _dls(J, e, damping), lower, upper)
        skeleton.setPositions(q)
        it += 1


def bench_ik():
    """A zero-argument callable for ``bench``: one IK solve of the left TCP from the home pose to
    the nominal left holding point (gripper down, fingers across the tab). Returns its IKResult.

    The robot is loaded once here; each call starts again from the home pose.
    """
    from course_pkg.vision import robot

    skeleton = robot.load_robot()
    q_home = skeleton.getPositions().copy()
    dofs = robot.arm_dofs(skeleton, "left")
    T_target = nominal_grasp_target("left")

    def run() -> IKResult:
        return solve(skeleton, "left_tcp", T_target, dofs, q0=q_home)

    return run


def nominal_grasp_target(side: str) -> np.ndarray:
    """The TCP pose (4×4) that grasps the tab of the bracket at its nominal place (waist at 0):
    fingers down, closing along the bracket's x axis."""
    from course_pkg.vision import bracket, robot

    if side not in robot.SIDES:
        raise ValueError(f"side must be one of {robot.SIDES}, got {side!r}")
    T_b = bracket.bracket_pose(*bracket.NOMINAL_POSITION, bracket.NOMINAL_YAW)
    holding = bracket.transform_points(T_b, bracket.HOLDING_POINTS_BRACKET)
    point = holding[int(np.argmax(holding[:, 1]))] if side == "left" else holding[int(np.argmin(holding[:, 1]))]
    return grasp_pose(point, T_b[:3, 0])


def grasp_pose(point, closing_axis, reference_x=None) -> np.ndarray:
    """A TCP pose (4×4) at ``point`` (3,) m with z up (fingers pointing down) and x along
    ``closing_axis`` (3,) projected on the horizontal plane. The sign of x is the one nearer
    ``reference_x`` (3,), so that the wrist turns the short way (default: +x of the robot frame)."""
    p = as_float_array("point", point, (3,))
    a = as_float_array("closing_axis", closing_axis, (3,)).copy()
    a[2] = 0.0
    if np.linalg.norm(a) < 1e-9:
        raise ValueError("closing_axis must not be vertical")
    x = a / np.linalg.norm(a)
    ref = np.array([1.0, 0, 0]) if reference_x is None else as_float_array("reference_x", reference_x, (3,))
    if x @ ref < 0:
        x = -x
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = p
    return T

"""The simulator exercise of the shaping chapter: a student's ``shaped_command`` drives the elastic
arm (DART link side, eqs. 1-3) through one rest-to-rest joint move, and the check scores the
residual link vibration after the move and the time the shaped command takes.

One scenario moves one joint of the Table II arm from the rest pose :data:`Q_HOME` by ``move_rad``
along the 9th-order blend in :data:`MOVE_DURATION` s, the other joints held; the controller is the
chapter's "conventional" one (rigid-joint feedforward of eq. (6) with K -> inf, motor-side PD of
eq. (7)), which leaves the link ringing at the closed loop's modes. The student gets the sampled
command and the modes of the linearised closed loop at the target pose that the moved joint's link
shows (``[(freq_hz, zeta), ...]``, :func:`course_pkg.shaping.modal.visible_modes`) and returns the
shaped command; its first two derivatives for the feedforward are taken by 4th-order central
differences.

:data:`SCENARIOS` are the shoulder (joint 2) moves of the check: ``(joint, payload_kg, move_rad)``.

Metrics (see :func:`run_shaped_move`): ``vibration_ratio`` = the largest ``|q_j(t) - q_j,rest|`` of
the moved link for ``t >= SETTLE_TIME`` divided by the same number for the unshaped command
(``q_j,rest`` the closed loop's rest under the unshaped command's final value, the target); ``move_time_s``
= the time from which the shaped command stays at the target (within :data:`ARRIVED_RAD`).
"""

from __future__ import annotations

import functools

import numpy as np

from course_pkg.shaping import modal
from course_pkg.shaping.control import _d1, _d2, elastic_inverse_dynamics
from course_pkg.shaping.model import ElasticArm, closed_loop_rest, simulate
from course_pkg.shaping.shapers import convolve_shapers, shape, zv_shaper
from course_pkg.shaping.simulation import Q_HOME, gains
from course_pkg.shaping.trajectory import RestToRest, time_grid
from course_pkg.validation import as_float_array, positive

DT = 1e-3
#: The unshaped move's duration (s) and the simulated horizon (s).
MOVE_DURATION = 0.4
HORIZON = 1.5
#: The shaped command must have ended by this time (s); the residual vibration is read from then on.
SETTLE_TIME = 0.54
#: The modes the student is given: the closed loop's modes in this band (Hz) that the moved link shows.
MODE_BAND_HZ = (0.5, 45.0)
#: ... whose FRF peak is at least this share of the largest (see :func:`modal.visible_modes`).
MODE_THRESHOLD = 0.01
#: A command sample within this (rad) of the final value counts as arrived.
ARRIVED_RAD = 1e-6


#: The check's scenarios ``(joint index, payload kg, move rad)`` and what each one is.
SCENARIOS = [((1, 0.0, 0.8), "shoulder up 0.8 rad, no payload: modes 9.2 and 16.7 Hz"),
             ((1, 0.5, -0.6), "shoulder down 0.6 rad, 0.5 kg cup: modes 9.1 and 11.5 Hz"),
             ((1, 0.0, -0.8), "shoulder down 0.8 rad, no payload: three modes 9.2-17.3 Hz")]


def shaped_command(command, modes, dt):
    """Reference of ``shaping.shaped_command``: the sampled joint command (n,) rad shaped for every
    mode ``(freq_hz, zeta)`` of ``modes`` by one ZV shaper per mode (eq. 23), the shapers convolved
    (Table I), the command convolved with the result (eq. 32) and cut back to its n samples (it was
    held at its last value after the end). ``dt`` is the sampling period (s)."""
    u = as_float_array("command", command)
    if u.ndim != 1 or u.size < 2:
        raise ValueError(f"command must be a 1-D array of at least 2 samples, got shape {u.shape}")
    h = positive("dt", dt)
    if not isinstance(modes, (list, tuple)) or not modes:
        raise ValueError("modes must be a non-empty list of (freq_hz, zeta) pairs")
    shaper = (np.array([1.0]), np.array([0.0]))
    for f, z in modes:
        shaper = convolve_shapers(shaper, zv_shaper(f, z))
    return shape(u, shaper, h)[: u.size]


@functools.lru_cache(maxsize=8)
def _arm(payload_kg: float) -> ElasticArm:
    return ElasticArm(payload_kg)


@functools.lru_cache(maxsize=16)
def scenario(joint: int, payload_kg: float, move_rad: float):
    """``(t, command, modes, q_target)`` of a scenario: the time grid (s), the unshaped command of the
    moved joint (rad), its visible modes at the target pose, and the target pose (6,) rad."""
    if joint not in range(6):
        raise ValueError(f"joint must be 0..5, got {joint!r}")
    arm = _arm(float(payload_kg))
    q1 = Q_HOME.copy()
    q1[joint] += move_rad
    A, B, C, _ = arm.linearize(q1, gains())
    f, z = modal.visible_modes(A, B[:, [joint]], C[[joint], :], MODE_BAND_HZ, threshold=MODE_THRESHOLD)
    modes = tuple((float(fi), float(zi)) for fi, zi in zip(f, z))
    t = time_grid(HORIZON, DT)
    command = RestToRest(Q_HOME[joint:joint + 1], q1[joint:joint + 1], MOVE_DURATION).derivatives(t)[0, :, 0]
    return t, command, modes, q1


def _simulate_joint(joint: int, payload_kg: float, command: np.ndarray):
    """Simulate the arm with ``command`` (n,) on ``joint``, the others held: ``(response, rest_q_joint)``."""
    arm = _arm(float(payload_kg))
    n = command.size
    Q = np.zeros((5, n, arm.n))
    Q[0] = Q_HOME
    Q[0, :, joint] = command
    Q[1, :, joint] = _d1(command, DT)
    Q[2, :, joint] = _d2(command, DT)
    ff = elastic_inverse_dynamics(arm, Q, DT, stiffness=np.inf)
    g = gains()
    response = simulate(arm, DT, ff.u_ff, ff.ref, ff.ref_d, g, Q[0, 0])
    q_guess = Q[0, -1]
    q_rest, _ = closed_loop_rest(arm, ff.u_ff[-1], ff.ref[-1], g, q_guess)
    return response, float(q_rest[joint])


@functools.lru_cache(maxsize=16)
def _unshaped(joint: int, payload_kg: float, move_rad: float):
    """The unshaped run: ``(residual, rest, q)``: its residual (rad) after :data:`SETTLE_TIME`, the
    moved link's rest angle at the target (rad) and its link angle (n,) rad."""
    t, command, _, _ = scenario(joint, payload_kg, move_rad)
    response, rest = _simulate_joint(joint, payload_kg, command)
    after = t >= SETTLE_TIME - 1e-12
    q = response.q[:, joint]
    return float(np.abs(q[after] - rest).max()), rest, q


def run_shaped_move(shaped_command, joint: int, payload_kg: float, move_rad: float) -> dict:
    """Move ``joint`` by ``move_rad`` with the command ``shaped_command(command, modes, dt)`` returns.

    ``shaped_command`` is called once, with the unshaped command (n,) rad sampled every ``dt`` =
    :data:`DT` s, the list of modes ``[(freq_hz, zeta), ...]`` and ``dt``; it must return a finite
    array of shape (n,) (rad). Returns ``{"vibration_ratio", "move_time_s", "residual_rad",
    "unshaped_residual_rad", "trace"}``; the trace holds ``t``, the commands and the link angles
    minus their rest value (rad).
    """
    t, command, modes, _ = scenario(joint, payload_kg, move_rad)
    out = shaped_command(command.copy(), [tuple(m) for m in modes], DT)
    try:
        cmd = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"step returned {type(out).__name__}: expected an array of shape ({command.size},)") from None
    if cmd.shape != command.shape:
        raise ValueError(f"step returned an array of shape {cmd.shape}: expected ({command.size},), one sample per "
                         "sample of the command")
    if not np.all(np.isfinite(cmd)):
        raise ValueError("step returned non-finite values: expected finite joint angles (rad)")
    unshaped, rest, q_unshaped = _unshaped(joint, payload_kg, move_rad)
    response, _ = _simulate_joint(joint, payload_kg, cmd)
    after = t >= SETTLE_TIME - 1e-12
    q = response.q[:, joint]
    residual = float(np.abs(q[after] - rest).max())       # from the rest at the target, not at the command's end
    away = np.flatnonzero(np.abs(cmd - command[-1]) > ARRIVED_RAD)
    move_time = float(t[min(away[-1] + 1, t.size - 1)]) if away.size else 0.0
    return {"vibration_ratio": residual / unshaped, "move_time_s": move_time, "residual_rad": residual,
            "unshaped_residual_rad": unshaped,
            "trace": {"t": t, "command": command, "shaped_command": cmd, "link": q - rest,
                      "link_unshaped": q_unshaped - rest}}

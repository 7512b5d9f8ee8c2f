"""The simulator exercise of the shaping chapter: a student's ``shaped_command`` drives the elastic
arm (DART link side, eqs. 1-3) through rest-to-rest joint moves, and the check scores the
residual link vibration after the move and the time the shaped command takes.

One scenario makes moves of one joint of the Table II arm one after the other (the first from the
rest pose :data:`Q_HOME`), each by its ``move_rad`` along the 9th-order blend in
:data:`MOVE_DURATION` s with its payload in the hand, the other joints held; the controller is the
chapter's "conventional" one (rigid-joint feedforward of eq. (6) with K -> inf, motor-side PD of
eq. (7)), which leaves the link ringing at the closed loop's modes. The student gets the sampled
command and the modes of the linearised closed loop at the target pose that the moved joint's link
shows (``[(freq_hz, zeta), ...]``, :func:`course_pkg.shaping.modal.visible_modes`) and returns the
shaped command; its first two derivatives for the feedforward are taken by 4th-order central
differences.

:data:`SCENARIOS` are the shoulder (joint 2) moves of the check: ``(joint, ((payload_kg, move_rad), ...))``:
a move out empty, the cup picked up, a move back with it (or the reverse).

Metrics (see :func:`run_shaped_moves`): ``vibration_ratio`` = the largest ``|q_j(t) - q_j,rest|`` of
the moved link for ``t >= SETTLE_TIME`` (from the move's start) divided by the same number for the
unshaped command
(``q_j,rest`` the closed loop's rest under the unshaped command's final value, the target); ``move_time_s``
= the time from which the shaped command stays at the target (within :data:`ARRIVED_RAD`); both the
worst over the scenario's moves.
"""

from __future__ import annotations

import functools

import numpy as np

from course_pkg.shaping import modal
from course_pkg.shaping.control import _d1, _d2
from course_pkg.shaping.model import ElasticArm, closed_loop_rest, simulate
from course_pkg.shaping.shapers import convolve_shapers, shape, zv_shaper
from course_pkg.shaping.simulation import Q_HOME, gains
from course_pkg.shaping.trajectory import RestToRest, time_grid
from course_pkg.validation import as_float_array, positive

DT = 1e-3
#: The unshaped move's duration (s) and the simulated horizon (s).
MOVE_DURATION = 0.4
HORIZON = 1.2
#: The shaped command must have ended by this time (s); the residual vibration is read from then on.
SETTLE_TIME = 0.54
#: The modes the student is given: the closed loop's modes in this band (Hz) that the moved link shows.
MODE_BAND_HZ = (0.5, 45.0)
#: ... whose FRF peak is at least this share of the largest (see :func:`modal.visible_modes`).
MODE_THRESHOLD = 0.01
#: A command sample within this (rad) of the final value counts as arrived.
ARRIVED_RAD = 1e-6


#: Bounds of the check: the worst move's residual vibration as a share of the unshaped one's, and
#: the latest time (s) a shaped command may still be moving (``SETTLE_TIME``).
VIBRATION_RATIO_MAX = 0.05


def scenarios(rng: np.random.Generator) -> list:
    """The check's scenarios, ``(joint, ((payload_kg, move_rad), ...))`` with a label: two fixed
    out-and-back shoulder moves, then a random one (sizes 0.5-0.8 rad, the cup picked up or put
    down in between)."""
    from course_pkg.checker import Case

    cases = [Case((1, ((0.0, 0.8), (0.5, -0.6))),
                  "edge: shoulder up 0.8 rad empty, then down 0.6 rad with a 0.5 kg cup"),
             Case((1, ((0.0, -0.8), (0.5, 0.5))), "edge: shoulder down 0.8 rad empty, then up 0.5 rad with the cup")]
    sign = float(rng.choice([-1.0, 1.0]))
    first, second = float(rng.uniform(0.5, 0.8)), float(rng.uniform(0.5, 0.8))
    payloads = (0.5, 0.0) if rng.random() < 0.5 else (0.0, 0.5)
    cases.append(Case((1, ((payloads[0], round(sign * first, 3)), (payloads[1], round(-sign * second, 3)))),
                      "random shoulder move out and back, the cup picked up or put down in between"))
    return cases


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


def _pose(joint: int, angle: float) -> np.ndarray:
    q = Q_HOME.copy()
    q[joint] = angle
    return q


@functools.lru_cache(maxsize=32)
def move_setup(joint: int, payload_kg: float, start_rad: float, move_rad: float):
    """``(t, command, modes)`` of one move of ``joint`` from ``start_rad`` by ``move_rad`` with
    ``payload_kg`` in the hand: the time grid (s), the unshaped command (rad) and the modes
    ``((freq_hz, zeta), ...)`` of the closed loop at the target pose that the moved link shows."""
    if joint not in range(6):
        raise ValueError(f"joint must be 0..5, got {joint!r}")
    arm = _arm(float(payload_kg))
    A, B, C, _ = arm.linearize(_pose(joint, start_rad + move_rad), gains())
    f, z = modal.visible_modes(A, B[:, [joint]], C[[joint], :], MODE_BAND_HZ, threshold=MODE_THRESHOLD)
    modes = tuple((float(fi), float(zi)) for fi, zi in zip(f, z))
    t = time_grid(HORIZON, DT)
    command = RestToRest([start_rad], [start_rad + move_rad], MOVE_DURATION).derivatives(t)[0, :, 0]
    return t, command, modes


def rigid_feedforward(arm: ElasticArm, joint: int, q_start: np.ndarray, command: np.ndarray):
    """Eq. (6) with K -> inf (the conventional controller) for ``command`` (n,) rad on ``joint``, the
    other joints held at ``q_start`` (6,): ``u_ff = B Gr^-1 q'' + Gr (M q'' + n)``, PD reference ``q``
    and its rate ``q'`` -- what :func:`course_pkg.shaping.control.elastic_inverse_dynamics` gives
    with ``stiffness=inf``, in one pass of DART calls. Returns ``(u_ff, ref, ref_d)``, (n, 6) each."""
    n = command.size
    q = np.tile(q_start, (n, 1))
    q[:, joint] = command
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    qd[:, joint] = _d1(command, DT)
    qdd[:, joint] = _d2(command, DT)
    tau_e = np.empty_like(q)
    skel = arm.skel
    for k in range(n):
        skel.setPositions(q[k])
        skel.setVelocities(qd[k])
        tau_e[k] = skel.getMassMatrix() @ qdd[k] + skel.getCoriolisAndGravityForces()
    return arm.B / arm.Gr * qdd + arm.Gr * tau_e, q, qd


def _simulate_joint(joint: int, payload_kg: float, start_rad: float, command: np.ndarray, target_rad: float):
    """Simulate the arm at rest at the start with ``command`` (n,) on ``joint``, the others held:
    ``(response, rest)``, rest the moved link's rest angle (rad) under the command ``target_rad``."""
    arm = _arm(float(payload_kg))
    n = command.size
    u_ff, ref, ref_d = rigid_feedforward(arm, joint, _pose(joint, start_rad), command)
    g = gains()
    response = simulate(arm, DT, u_ff, ref, ref_d, g, ref[0])
    target = _pose(joint, target_rad)
    # holding the target with the rigid feedforward: u_ff = Gr g(q), PD reference q (eqs. 6-7 at rest)
    q_rest, _ = closed_loop_rest(arm, arm.Gr * arm.gravity(target), target, g, target)
    return response, float(q_rest[joint])


@functools.lru_cache(maxsize=32)
def _unshaped(joint: int, payload_kg: float, start_rad: float, move_rad: float):
    """The unshaped move: ``(residual, rest, q)``: its residual (rad) after :data:`SETTLE_TIME`, the
    moved link's rest angle at the target (rad) and its link angle (n,) rad."""
    t, command, _ = move_setup(joint, payload_kg, start_rad, move_rad)
    response, rest = _simulate_joint(joint, payload_kg, start_rad, command, start_rad + move_rad)
    after = t >= SETTLE_TIME - 1e-12
    q = response.q[:, joint]
    return float(np.abs(q[after] - rest).max()), rest, q


def run_shaped_moves(shaped_command, joint: int, moves) -> dict:
    """Make the ``moves`` of ``joint`` one after the other, each with the command
    ``shaped_command(command, modes, dt)`` returns.

    ``moves``: ``((payload_kg, move_rad), ...)``: the first starts from :data:`Q_HOME`, each of the
    others where the one before ended (the payload changes at rest in between: the cup is picked
    up or put down). ``shaped_command`` is called once per move, with the unshaped command (n,) rad
    sampled every ``dt`` = :data:`DT` s, the list of the modes ``[(freq_hz, zeta), ...]`` at the
    move's target and ``dt``; it must return a finite array of shape (n,) (rad). Returns
    ``{"vibration_ratio", "move_time_s"}`` (the worst over the moves), ``"residual_rad"``,
    ``"unshaped_residual_rad"`` (of the worst move) and ``"trace"``: ``t`` (s) and, per move k, the
    commands and the link angles minus the rest angle at the target (rad), ``command_k``,
    ``shaped_command_k``, ``link_k``, ``link_unshaped_k``.
    """
    if joint not in range(6):
        raise ValueError(f"joint must be 0..5, got {joint!r}")
    moves = [(float(p), float(m)) for p, m in moves]
    start = float(Q_HOME[joint])
    ratios, times, residuals, unshaped_residuals, trace = [], [], [], [], {}
    for k, (payload, move) in enumerate(moves):
        t, command, modes = move_setup(joint, payload, start, move)
        out = shaped_command(command.copy(), [tuple(m) for m in modes], DT)
        try:
            cmd = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"step returned {type(out).__name__}: expected an array of shape "
                             f"({command.size},)") from None
        if cmd.shape != command.shape:
            raise ValueError(f"step returned an array of shape {cmd.shape}: expected ({command.size},), one sample "
                             "per sample of the command")
        if not np.all(np.isfinite(cmd)):
            raise ValueError("step returned non-finite values: expected finite joint angles (rad)")
        unshaped, rest, q_unshaped = _unshaped(joint, payload, start, move)
        response, _ = _simulate_joint(joint, payload, start, cmd, start + move)
        after = t >= SETTLE_TIME - 1e-12
        q = response.q[:, joint]
        residual = float(np.abs(q[after] - rest).max())   # from the rest at the target, not at the command's end
        away = np.flatnonzero(np.abs(cmd - command[-1]) > ARRIVED_RAD)
        times.append(float(t[min(away[-1] + 1, t.size - 1)]) if away.size else 0.0)
        ratios.append(residual / unshaped)
        residuals.append(residual)
        unshaped_residuals.append(unshaped)
        trace.update({f"command_{k}": command, f"shaped_command_{k}": cmd, f"link_{k}": q - rest,
                      f"link_unshaped_{k}": q_unshaped - rest})
        trace["t"] = t
        start += move
    worst = int(np.argmax(ratios))
    return {"vibration_ratio": float(ratios[worst]), "move_time_s": float(max(times)),
            "residual_rad": residuals[worst], "unshaped_residual_rad": unshaped_residuals[worst], "trace": trace}

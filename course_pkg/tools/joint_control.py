"""PD control with gravity compensation of the two-link arm, simulated in DART.

The arm of ``models/two_link_arm.urdf`` hangs in the vertical x-y plane (gravity along −y). A
controller ``step(theta, theta_dot, target, kp, kd) -> torques`` is called every control period
of :func:`run_pd_reach`; the run reports how close the arm came to rest at the target.
"""

from __future__ import annotations

import numpy as np

from course_pkg.tools import GRAVITY, L1, L2, M1, M2
from course_pkg.validation import as_float_array

#: DART's time step and the controller's period (s): the torque is held for two DART steps.
SIM_TIME_STEP, CONTROL_PERIOD = 1e-3, 2e-3
#: Simulated time of one reach (s) and the closing window over which the final error is taken.
REACH_DURATION, SETTLE_WINDOW = 2.0, 0.25
#: A joint asked to move less than this (rad) has no overshoot.
MIN_MOVE = 0.1
#: A joint faster than this (rad/s) ends the run: the controller has made the arm unstable.
RUNAWAY_SPEED = 100.0
#: DART gives a URDF link without ``<inertial>`` a mass of 1 kg; the hand of the URDF is a marker
#: with none, so the run makes it (next to) massless, as the two-rod model of the chapter has it.
HAND_MASS = 1e-9


def two_link_gravity_torque(theta, m1: float = M1, m2: float = M2, l1: float = L1, l2: float = L2,
                            g: float = GRAVITY) -> np.ndarray:
    """Joint torques (N·m, shape (2,)) that hold the arm still against gravity along −y.

    Uniform links (centres of mass at :math:`r_i = l_i/2`), potential
    :math:`V = m_1 g r_1 s_1 + m_2 g (l_1 s_1 + r_2 s_{12})`, and :math:`G(\\theta) = \\partial V/\\partial\\theta`:

    .. math:: G_1 = (m_1 r_1 + m_2 l_1)\\,g\\cos\\theta_1 + m_2 r_2\\,g\\cos(\\theta_1+\\theta_2),\\qquad
              G_2 = m_2 r_2\\,g\\cos(\\theta_1+\\theta_2).
    """
    t = as_float_array("theta", theta, (2,))
    c1, c12 = np.cos(t[0]), np.cos(t[0] + t[1])
    r1, r2 = l1 / 2, l2 / 2
    return np.array([(m1 * r1 + m2 * l1) * g * c1 + m2 * r2 * g * c12, m2 * r2 * g * c12])


def pd_gravity_torque(theta, theta_dot, target, kp, kd) -> np.ndarray:
    """PD control with gravity compensation, :math:`\\tau = K_p(\\theta^* - \\theta) - K_d\\dot\\theta + G(\\theta)`.

    ``theta``, ``theta_dot``, ``target``: shape (2,) (rad, rad/s, rad); ``kp`` (N·m/rad) and ``kd``
    (N·m·s/rad): shape (2,), one gain per joint, non-negative. Returns the joint torques (N·m, (2,)).
    """
    t = as_float_array("theta", theta, (2,))
    w = as_float_array("theta_dot", theta_dot, (2,))
    goal = as_float_array("target", target, (2,))
    p, d = as_float_array("kp", kp, (2,)), as_float_array("kd", kd, (2,))
    if np.any(p < 0) or np.any(d < 0):
        raise ValueError(f"kp and kd must be non-negative, got kp={p}, kd={d}")
    return p * (goal - t) - d * w + two_link_gravity_torque(t)


def run_pd_reach(step, start, target, kp, kd) -> dict:
    """The arm, at rest at ``start`` (rad, (2,)), driven by ``step`` towards ``target`` for 2 s.

    ``step(theta, theta_dot, target, kp, kd)`` gets plain float arrays and returns the joint torques
    (N·m, shape (2,)), held for one control period (2 ms; DART steps at 1 ms). Metrics:

    * ``final_error_rad``: the largest joint error :math:`|\\theta_j - \\theta^*_j|` over the last 0.25 s
      (an arm still swinging there has not arrived);
    * ``overshoot_rad``: the furthest any joint went past its target, in the direction it had to
      move (0 if none did); a joint asked to move less than 0.1 rad is not counted (the other
      joint's swing pushes it about: that is a disturbance, not an overshoot);
    * ``peak_torque_nm``: the largest torque magnitude asked for (the URDF's effort limit is 200 N·m).

    A run where a joint turns faster than 100 rad/s is stopped there, with ``final_error_rad`` = inf.

    ``trace`` holds ``time`` (s), ``theta`` (rad, (n, 2)) and ``torque`` (N·m, (n, 2)), one row per
    control period. Raises ValueError when ``step`` returns something that is not 2 finite torques.
    """
    from course_pkg.dartsim import load_skeleton, make_world

    q0 = as_float_array("start", start, (2,))
    goal = as_float_array("target", target, (2,))
    p, d = as_float_array("kp", kp, (2,)), as_float_array("kd", kd, (2,))
    arm = load_skeleton("two_link_arm.urdf")
    hand = arm.getBodyNode("hand")
    hand.setMass(HAND_MASS)
    hand.setMomentOfInertia(HAND_MASS * 1e-3, HAND_MASS * 1e-3, HAND_MASS * 1e-3)
    world = make_world(arm, gravity=(0.0, -GRAVITY, 0.0), time_step=SIM_TIME_STEP)
    arm.setPositions(q0)
    arm.setVelocities(np.zeros(2))
    n_control = int(round(REACH_DURATION / CONTROL_PERIOD))
    substeps = int(round(CONTROL_PERIOD / SIM_TIME_STEP))
    times, thetas, torques = np.empty(n_control + 1), np.empty((n_control + 1, 2)), np.zeros((n_control + 1, 2))
    times[0], thetas[0] = 0.0, q0
    runaway = False
    for k in range(n_control):
        theta, theta_dot = arm.getPositions().copy(), arm.getVelocities().copy()
        out = step(theta, theta_dot, goal.copy(), p.copy(), d.copy())
        try:
            tau = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"step returned {type(out).__name__}: expected 2 joint torques (N·m)") from None
        if tau.shape != (2,) or not np.all(np.isfinite(tau)):
            raise ValueError(f"step returned {np.array2string(np.asarray(tau), precision=3)[:60]}: "
                             "expected 2 finite joint torques (N·m), shape (2,)")
        for _ in range(substeps):
            arm.setForces(tau)
            world.step()
        times[k + 1], thetas[k + 1], torques[k] = world.getTime(), arm.getPositions(), tau
        speed = arm.getVelocities()
        if not (np.all(np.isfinite(thetas[k + 1])) and np.all(np.abs(speed) < RUNAWAY_SPEED)):
            runaway = True                       # unstable: stop before DART's state turns to NaN
            times, thetas, torques = times[: k + 2], thetas[: k + 2], torques[: k + 2]
            break
    torques[-1] = torques[-2] if len(torques) > 1 else torques[-1]
    error = thetas - goal
    window = times >= REACH_DURATION - SETTLE_WINDOW - 1e-9
    direction = np.where(np.abs(goal - q0) >= MIN_MOVE, np.sign(goal - q0), 0.0)
    overshoot = np.clip(error * direction, 0.0, None).max()
    final = np.inf if runaway else float(np.abs(error[window]).max())
    return {"final_error_rad": final, "overshoot_rad": float(overshoot),
            "peak_torque_nm": float(np.abs(torques).max()),
            "trace": {"time": times, "theta": thetas, "torque": torques, "target": goal}}

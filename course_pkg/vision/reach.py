"""The simulator exercise of the vision chapter: the head camera finds the bracket's blue marks,
and a student's ``reach_step`` drives one 7-DOF arm of the DART robot until its tool centre point
hovers above a mark.

One scenario: a seeded camera frame (:func:`course_pkg.vision.scenes.make_scene`) goes through the
chapter's pipeline (ORB, ratio test, homography, blue-mark mask, centroids, depth, deprojection,
the Table I chain: :func:`course_pkg.vision.detect.detect_bracket` and
:func:`~course_pkg.vision.detect.locate_bracket`); the mark on the arm's side (largest |y| towards
it) gives the target, :data:`HOVER_M` above the mark as located. Then the servo loop, at most
:data:`MAX_STEPS` steps: read the TCP position and DART's position Jacobian (3, 7) of the arm,
call ``reach_step(J, hand_position, target_position)``, add the returned joint step to the arm's
joints (clipped to their limits); stop once the hand is within :data:`ARRIVED_M` of the target.

Metrics (:func:`run_reach`): ``final_distance_m`` from the TCP to the point above the *true* mark
(so the perception's error counts), ``steps`` taken, ``max_joint_step_rad`` the largest joint
change of one step (a servo at :data:`SERVO_RATE_HZ` with the URDF's 5 rad/s joint speed limit can
move a joint at most 0.5 rad per step).
"""

from __future__ import annotations

import functools

import numpy as np

from course_pkg.validation import as_float_array
from course_pkg.vision import detect, ik, robot, scenes

#: The target is this far (m) above the located mark's centre.
HOVER_M = 0.03
#: The reference step: DLS damping lambda (m) and the largest Cartesian error fed to one step (m).
DAMPING_M = 0.05
MAX_ERROR_M = 0.05
#: The loop stops when the TCP is this close (m) to the target, or after MAX_STEPS steps.
ARRIVED_M = 1e-3
MAX_STEPS = 100
SERVO_RATE_HZ = 10.0
#: The right arm's angles mirror the left's (roll and yaw joints change sign).
MIRROR = np.array([1, -1, -1, 1, -1, 1, -1.0])
#: Start poses of the left arm (rad), shoulder to wrist.
STARTS = {"home": np.array(robot.HOME_ARM),
          "nearly straight": np.array([-0.3, 0.0, 0.0, -0.02, 0.0, 0.0, 0.0])}
#: Bounds of the check: final distance (m) from the point above the true mark, steps, largest joint step (rad).
FINAL_DISTANCE_MAX_M = 0.005
STEPS_MAX = 30
JOINT_STEP_MAX_RAD = 0.5
#: Scene seeds tried after a scene whose bracket the pipeline does not locate.
SEED_TRIES = 10


def scenarios(rng: np.random.Generator) -> list:
    """The check's scenarios ``(scene seed, side, start)`` with a label: the left and the right arm
    from home, then a random scene with one arm starting from the nearly straight arm."""
    from course_pkg.checker import Case

    return [Case((77, "left", "home"), "edge: left arm from its home pose to the left mark"),
            Case((78, "right", "home"), "edge: right arm from its home pose to the right mark"),
            Case((int(rng.integers(1000, 100000)), str(rng.choice(robot.SIDES)), "nearly straight"),
                 "random scene, one arm from the nearly straight (singular) arm")]


def reach_step(J, hand_position, target_position):
    """Reference of ``vision.reach_step``: one damped-least-squares servo step.

    ``e = target − hand`` (m, (3,)), scaled down to :data:`MAX_ERROR_M` when longer;
    ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` with λ = :data:`DAMPING_M`. ``J``: (3, n) position Jacobian
    (m/rad). Returns Δq (n,) rad.
    """
    J = as_float_array("J", J)
    if J.ndim != 2 or J.shape[0] != 3 or J.shape[1] == 0:
        raise ValueError(f"J must be a (3, n) position Jacobian, got shape {J.shape}")
    hand = as_float_array("hand_position", hand_position, (3,))
    target = as_float_array("target_position", target_position, (3,))
    e = target - hand
    norm = float(np.linalg.norm(e))
    if norm > MAX_ERROR_M:
        e = e * (MAX_ERROR_M / norm)
    return ik.dls_step(J, e, DAMPING_M)


@functools.lru_cache(maxsize=1)
def _skeleton():
    return robot.load_robot()


@functools.lru_cache(maxsize=8)
def scenario(seed: int, side: str):
    """``(target located (3,), target true (3,), waist angle)`` of scene ``seed`` for arm ``side``
    (or of the next seed whose bracket the pipeline locates)."""
    if side not in robot.SIDES:
        raise ValueError(f"side must be one of {robot.SIDES}, got {side!r}")
    for k in range(SEED_TRIES):      # the next seed when the pipeline misses the bracket (rare)
        scene = scenes.make_scene(np.random.default_rng([int(seed) + k, 0]))
        location = detect.locate_bracket(detect.detect_bracket(scene.image), scene.depth, scene.waist_angle)
        if location.found:
            break
    else:
        raise RuntimeError(f"scenes {seed}-{seed + SEED_TRIES - 1}: the pipeline located no bracket")
    i = int(np.argmax(location.marks_robot[:, 1] * (1 if side == "left" else -1)))
    hover = np.array([0.0, 0.0, HOVER_M])
    return location.marks_robot[i] + hover, scene.marks_robot[i] + hover, float(scene.waist_angle)


def run_reach(reach_step, seed: int, side: str, start: str) -> dict:
    """The servo loop of the module docstring with the student's ``reach_step``.

    Each call gets ``J`` (3, 7) m/rad, the TCP position (3,) m and the target (3,) m (robot frame)
    and must return a finite joint step of shape (7,) rad. Returns ``{"final_distance_m", "steps",
    "max_joint_step_rad", "trace"}``; the trace holds the TCP positions (steps + 1, 3), the joint
    angles (steps + 1, 7), the distances to the target (steps + 1,), the targets.
    """
    if start not in STARTS:
        raise ValueError(f"start must be one of {sorted(STARTS)}, got {start!r}")
    target, truth, waist = scenario(seed, side)
    skel = _skeleton()
    dofs = robot.arm_dofs(skel, side)
    q = robot.home_positions(skel, waist)
    q[dofs] = STARTS[start] * (MIRROR if side == "right" else 1.0)
    lower = np.asarray(skel.getPositionLowerLimits())[dofs]
    upper = np.asarray(skel.getPositionUpperLimits())[dofs]
    body = skel.getBodyNode(f"{side}_tcp")
    columns = ik._columns(body, dofs)
    skel.setPositions(q)
    hands, angles, biggest, steps = [], [], 0.0, 0
    while True:
        hand = np.asarray(body.getWorldTransform().translation(), dtype=float).copy()
        hands.append(hand)
        angles.append(q[dofs].copy())
        if np.linalg.norm(target - hand) <= ARRIVED_M or steps >= MAX_STEPS:
            break
        J = ik._jacobian(body, columns)[3:]       # DART's rows: angular, then linear
        out = reach_step(J.copy(), hand.copy(), target.copy())
        try:
            dq = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"step returned {type(out).__name__}: expected a joint step of shape (7,) rad") from None
        if dq.shape != (len(dofs),):
            raise ValueError(f"step returned an array of shape {dq.shape}: expected a joint step of shape (7,) rad")
        if not np.all(np.isfinite(dq)):
            raise ValueError("step returned non-finite values: expected a finite joint step (rad)")
        biggest = max(biggest, float(np.abs(dq).max()))
        q[dofs] = np.clip(q[dofs] + dq, lower, upper)
        skel.setPositions(q)
        steps += 1
    hands = np.array(hands)
    return {"final_distance_m": float(np.linalg.norm(truth - hands[-1])), "steps": float(steps),
            "max_joint_step_rad": biggest,
            "trace": {"hand": hands, "q": np.array(angles), "distance": np.linalg.norm(hands - target, axis=1),
                      "target": target, "target_true": truth}}

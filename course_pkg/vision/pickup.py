"""The pick-up of paper 4 (§V, Fig. 19) simulated in DART: both arms to the holding points, grasp, lift.

The paper: "the dual arms were then controlled to move toward the positions nearby the corner
coordinates first. Afterwards, the dual arms were moved to the centers of the holding place along a
line trajectory in both right and left arms, respectively. Finally, the grippers grasped the object,
and then the dual arms moved upward in the z direction to pick up the bracket."

:func:`pick_up` does exactly that, in four phases, from the detected marks (robot frame):

1. ``approach`` — each arm from the home pose to a point :data:`APPROACH_HEIGHT` above its holding
   point (joint-space interpolation, the gripper already turned across the tab);
2. ``descend`` — a straight line down to the holding point (IK at :data:`LINE_WAYPOINTS` points);
3. ``close`` — each finger driven on its own until it stops on the tab (a servo with a force
   limit; dartpy makes URDF ``<mimic>`` joints ``ActuatorType.MIMIC`` and ignores their commands,
   so the URDF has none);
4. ``lift`` — a straight line up by :data:`LIFT_HEIGHT`, then a short hold.

The holding points come from the marks through the bracket's geometry
(:func:`course_pkg.vision.bracket.holding_points_from_marks`); the true bracket pose only places the
bracket body in the world. When detection failed (marks None) or the marks do not fit the bracket,
the arms do not move.

**Grasp: contact, then a weld.** The fingers close by contact (DART's LCP, friction μ = 1) and the
grasp counts only if both pads of both grippers touch the bracket. At that moment a
``WeldJointConstraint`` fixes the bracket to the left hand (the right hand keeps its contact grip).
Why: a contact-only grasp of this model held a 0.2 kg bracket at μ = 1 but let a 1 kg one tilt
5–7° (measured while building the chapter); a real servo gripper with rubber pads does not let a
part slide, and the paper does not model the grasp at all. The weld is made only after the contact
check, so a gripper that misses the tab (a bad detection) still fails to lift: the weld does not
hide detection errors, it replaces friction modelling we cannot calibrate.

Arms are position controlled as in the paper (Dynamixel PID position loops): DART ``VELOCITY``
actuators follow the planned joint trajectory exactly and are not pushed back by contacts; fingers
are ``SERVO`` actuators (a velocity command with a force limit of
:data:`course_pkg.vision.robot.DIMENSIONS` ``finger_force_limit_N``), so they squeeze with a bounded
force.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from course_pkg import report
from course_pkg.validation import as_float, as_float_array, positive
from course_pkg.vision import bracket as br
from course_pkg.vision import ik
from course_pkg.vision import robot

TIME_STEP = 0.002  # s; the contacts of a 10 mm tab between 8 mm pads are stable at 2 ms
APPROACH_HEIGHT = 0.06  # m above the holding point where the straight line starts
LIFT_HEIGHT = 0.10  # m
LINE_WAYPOINTS = 8  # IK points along each straight line (segments: joint-space linear)
#: Phase durations (s).
DURATIONS = {"approach": 0.8, "descend": 0.5, "close": 0.25, "lift": 0.5, "hold": 0.15}
CLOSE_SPEED = 0.06  # m/s, each finger's closing speed command
FRICTION = 1.0
#: The pick-up succeeded when the bracket rose at least this fraction of LIFT_HEIGHT and tilts less
#: than LIFT_TILT_MAX_DEG at the end.
LIFT_FRACTION = 0.8
LIFT_TILT_MAX_DEG = 3.0
#: Frames kept for the animation (about every this many steps).
RECORD_EVERY = 15


@functools.lru_cache(maxsize=1)
def _robot_template():
    return robot.load_robot()


def bracket_skeleton(mass: float = br.MASS):
    """The bracket as a free DART body: the plate and the two upright tabs (boxes from
    ``models/vision_bracket.json``), frame as :mod:`course_pkg.vision.bracket` (origin at the centre
    of the plate's underside). ``mass`` in kg; the inertia is the plate's, scaled."""
    import dartpy as dart

    mass = positive("mass", mass)
    skel = dart.dynamics.Skeleton("bracket")
    _, body = skel.createFreeJointAndBodyNodePair()
    body.setName("bracket")
    parts = [(br.PLATE_SIZE, np.array([0.0, 0.0, br.TOP_Z / 2]), [0.62, 0.62, 0.6, 1.0])]
    parts += [(br.TAB_SIZE, c, [0.48, 0.49, 0.52, 1.0]) for c in br.HOLDING_POINTS_BRACKET]
    for size, centre, rgba in parts:
        node = body.createShapeNode(dart.dynamics.BoxShape(np.asarray(size, float)))
        node.createVisualAspect().setRGBA(np.asarray(rgba))
        node.createCollisionAspect()
        node.createDynamicsAspect().setFrictionCoeff(FRICTION)
        node.setRelativeTranslation(np.asarray(centre, float))
    a, b, c = br.PLATE_SIZE
    moment = mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    body.setInertia(dart.dynamics.Inertia(mass, np.array([0.0, 0.0, br.TOP_Z / 2]), moment))
    return skel


def table_skeleton(top_z: float = br.TABLE_TOP_Z):
    """A fixed table (0.6 × 1.0 × 0.04 m box, its front edge 0.30 m ahead of the waist axis: the
    elbows pass in front of it) whose top is at ``top_z`` (m, robot frame)."""
    import dartpy as dart

    skel = dart.dynamics.Skeleton("table")
    joint, body = skel.createWeldJointAndBodyNodePair()
    body.setName("table")
    size = np.array([0.6, 1.0, 0.04])
    node = body.createShapeNode(dart.dynamics.BoxShape(size))
    node.createVisualAspect().setRGBA(np.array([0.55, 0.42, 0.3, 1.0]))
    node.createCollisionAspect()
    node.createDynamicsAspect().setFrictionCoeff(FRICTION)
    T = dart.math.Isometry3()
    T.set_translation(np.array([0.60, 0.0, top_z - size[2] / 2]))
    joint.setTransformFromParentBodyNode(T)
    return skel


def set_bracket_pose(skel, T) -> None:
    """Place the bracket body at ``T`` (4×4 robot frame), at rest."""
    import dartpy as dart

    iso = dart.math.Isometry3()
    iso.set_rotation(np.asarray(T[:3, :3]))
    iso.set_translation(np.asarray(T[:3, 3]))
    skel.getRootJoint().setPositions(dart.dynamics.FreeJoint.convertToPositions(iso))
    skel.setVelocities(np.zeros(6))


def bracket_pose(skel) -> np.ndarray:
    """The bracket body's pose (4×4, robot frame)."""
    return np.asarray(skel.getBodyNode(0).getWorldTransform().matrix())


@dataclass
class PickupResult:
    """What one pick-up did.

    ``detected``: marks were given and fit the bracket; ``reason``: why not (empty when detected).
    ``lifted``: the bracket rose ≥ LIFT_FRACTION·LIFT_HEIGHT and tilts ≤ LIFT_TILT_MAX_DEG.
    ``grasped``: both pads of both grippers touched the bracket after closing.
    ``gripper_error_mm``: (2,) |TCP − true holding point| at the end of the descent (left, right;
    the truth where the bracket lay before the arms moved).
    ``ik_position_error_mm``: the largest IK position error of all the solves (mm).
    ``line_deviation_mm``: the TCPs' largest distance from the straight descent and lift lines (mm).
    ``bracket_rise_m``, ``bracket_tilt_deg``: at the end. ``targets``: (2, 3) holding points used
    (left, right) or None. Frames for an animation: ``times`` (F,), ``q`` (F, ndofs) robot
    positions, ``bracket_T`` (F, 4, 4), ``phase`` (F,) names.
    """

    detected: bool
    reason: str
    lifted: bool = False
    grasped: bool = False
    gripper_error_mm: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    ik_position_error_mm: float = float("nan")
    line_deviation_mm: float = float("nan")
    bracket_rise_m: float = 0.0
    bracket_tilt_deg: float = 0.0
    targets: np.ndarray | None = None
    waist_angle: float = 0.0
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    bracket_T: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))
    phase: list = field(default_factory=list)


def _smoothstep(s):
    return s * s * (3 - 2 * s)


def _tilt_deg(T) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, float(T[2, 2])))))


def assign_to_arms(holding_robot, waist_angle: float) -> np.ndarray:
    """Order the two holding points (2, 3) as (left arm's, right arm's): the one further to the
    robot's left in the torso frame (turned by ``waist_angle``) goes to the left arm."""
    h = as_float_array("holding_robot", holding_robot, (2, 3))
    c, s = math.cos(waist_angle), math.sin(waist_angle)
    y_torso = -s * h[:, 0] + c * h[:, 1]
    return h[np.argsort(-y_torso)]


def plan(skel, targets, closing_axis, waist_angle: float):
    """Joint-space waypoints for both arms: home → pre-grasp (IK), the straight descent and lift
    (IK at each line point, warm-started). Returns (dict of phase → (K, ndofs) waypoints, the largest
    IK position error in m, the Cartesian line points {side: (phase → (K, 3))})."""
    q_home = robot.home_positions(skel, waist_angle)
    skel.setPositions(q_home)
    worst = 0.0
    lines = {}
    wp = {"descend": [], "lift": []}
    q_pre = q_home.copy()
    q_side_lines = {}
    for side, point in zip(robot.SIDES, targets):
        dofs = robot.arm_dofs(skel, side)
        tcp = f"{side}_tcp"
        ref = robot.tcp_pose(skel, side)[:3, 0]  # the hand's current x: turn the wrist the short way
        up = np.array([0.0, 0.0, 1.0])
        pre = point + APPROACH_HEIGHT * up
        top = point + LIFT_HEIGHT * up
        s = np.linspace(0.0, 1.0, LINE_WAYPOINTS + 1)
        down_pts = pre[None] + s[:, None] * (point - pre)[None]
        up_pts = point[None] + s[:, None] * (top - point)[None]
        lines[side] = {"descend": down_pts, "lift": up_pts}
        q = q_home.copy()
        q_lines = {"descend": [], "lift": []}
        for name, pts in (("descend", down_pts), ("lift", up_pts)):
            for p in pts:
                res = ik.solve(skel, tcp, ik.grasp_pose(p, closing_axis, ref), dofs, q0=q)
                worst = max(worst, res.position_error)
                q = res.q
                q_lines[name].append(q[dofs].copy())
        q_pre[dofs] = q_lines["descend"][0]
        q_side_lines[side] = (dofs, q_lines)
    for name in ("descend", "lift"):
        rows = []
        for k in range(LINE_WAYPOINTS + 1):
            qk = q_home.copy()
            for side in robot.SIDES:
                dofs, q_lines = q_side_lines[side]
                qk[dofs] = q_lines[name][k]
            rows.append(qk)
        wp[name] = np.array(rows)
    wp["approach"] = np.array([q_home, q_pre])
    skel.setPositions(q_home)
    return wp, worst, lines


def _interp(waypoints: np.ndarray, s: float) -> np.ndarray:
    """Piecewise-linear joint interpolation through ``waypoints`` (K, n) at path parameter s in [0, 1]."""
    k = len(waypoints) - 1
    x = min(max(s, 0.0), 1.0) * k
    i = min(int(x), k - 1)
    return waypoints[i] + (x - i) * (waypoints[i + 1] - waypoints[i])


#: A finger touches the bracket when closing it this much further (m) makes it penetrate.
TOUCH_PROBE = 0.0005


def _fingers_touching(world, skel, bracket_body) -> dict:
    """{side: True when both finger pads of that gripper touch the bracket}.

    Each finger is probed: moved :data:`TOUCH_PROBE` further closed, the world checked for
    collision, and put back. (DART's contact list of a resting contact may hold only one of two
    opposed pads, since the solver leaves them at zero penetration.)
    """
    import dartpy as dart

    q0 = skel.getPositions()
    out = {}
    for side in robot.SIDES:
        both = True
        for finger, dof in zip(robot.FINGER_JOINTS, robot.finger_dofs(skel, side)):
            q = q0.copy()
            q[dof] -= TOUCH_PROBE
            skel.setPositions(q)
            result = dart.collision.CollisionResult()
            world.checkCollision(dart.collision.CollisionOption(), result)
            hit = False
            for c in result.getContacts():
                names = {c.collisionObject1.getShapeFrame().asShapeNode().getBodyNodePtr().getName(),
                         c.collisionObject2.getShapeFrame().asShapeNode().getBodyNodePtr().getName()}
                if names == {bracket_body.getName(), f"{side}_{finger}"}:
                    hit = True
                    break
            both = both and hit
        out[side] = both
    skel.setPositions(q0)
    return out


def pick_up(T_robot_bracket, marks_robot, waist_angle: float = 0.0, *, mass: float = br.MASS,
            weld: bool = True, record: bool = True) -> PickupResult:
    """Simulate the pick-up of the bracket lying at ``T_robot_bracket`` from the detected marks.

    ``T_robot_bracket``: (4, 4) the bracket's true pose in the robot frame (places the body).
    ``marks_robot``: (4, 3) detected mark centres in the robot frame (m), order TL, TR, BR, BL, or
    None when detection failed — then the arms do not move (a short hold is simulated and recorded).
    ``waist_angle``: rad, where the waist stopped. ``mass``: the bracket's (kg). ``weld``: make the
    weld at grasp time (False: the contact grip alone holds the bracket). ``record``: keep frames.
    Returns a :class:`PickupResult`.
    """
    import dartpy as dart

    T_true = as_float_array("T_robot_bracket", T_robot_bracket, (4, 4))
    waist_angle = as_float("waist_angle", waist_angle)
    mass = positive("mass", mass)
    reason, targets, closing_axis = "", None, None
    if marks_robot is None:
        reason = "marks not detected"
    else:
        marks = as_float_array("marks_robot", marks_robot, (4, 3))
        try:
            holding = br.holding_points_from_marks(marks)
        except ValueError as exc:
            reason = f"marks rejected: {exc}"
        else:
            targets = assign_to_arms(holding, waist_angle)
            closing_axis = br.fit_bracket_pose(marks)[0][:3, 0]  # the tabs' thickness axis

    skel = _robot_template().clone()
    skel.setName("vision_dual_arm")
    q_home = robot.home_positions(skel, waist_angle)
    skel.setPositions(q_home)
    bracket = bracket_skeleton(mass)
    set_bracket_pose(bracket, T_true)
    world = dart.simulation.World()
    world.setGravity(np.array([0.0, 0.0, -9.81]))
    world.setTimeStep(TIME_STEP)
    for s in (skel, table_skeleton(), bracket):
        world.addSkeleton(s)
    for i in range(skel.getNumBodyNodes()):
        for j in range(skel.getBodyNode(i).getNumShapeNodes()):
            node = skel.getBodyNode(i).getShapeNode(j)
            if node.hasDynamicsAspect():
                node.getDynamicsAspect().setFrictionCoeff(FRICTION)

    arm = sorted(d for side in robot.SIDES for d in robot.arm_dofs(skel, side))
    fingers = [d for side in robot.SIDES for d in robot.finger_dofs(skel, side)]
    for j in range(skel.getNumJoints()):
        joint = skel.getJoint(j)
        if joint.getNumDofs() != 1:
            continue
        d = joint.getIndexInSkeleton(0)
        if d in fingers:
            joint.setActuatorType(dart.dynamics.ActuatorType.SERVO)
        elif d in arm:
            joint.setActuatorType(dart.dynamics.ActuatorType.VELOCITY)
        else:
            joint.setActuatorType(dart.dynamics.ActuatorType.LOCKED)

    out = PickupResult(detected=targets is not None, reason=reason, targets=targets, waist_angle=waist_angle)
    frames_t, frames_q, frames_b, frames_p = [], [], [], []

    def rec(phase, force=False):
        if record and (force or round(world.getTime() / TIME_STEP) % RECORD_EVERY == 0):
            frames_t.append(world.getTime())
            frames_q.append(skel.getPositions().copy())
            frames_b.append(bracket_pose(bracket).copy())
            frames_p.append(phase)

    def run(phase, duration, q_ref_of_s, finger_speed):
        n = max(1, int(round(duration / TIME_STEP)))
        dev = 0.0
        for k in range(n):
            q = skel.getPositions()
            cmd = np.zeros(skel.getNumDofs())
            q_next = q_ref_of_s((k + 1) / n)
            cmd[arm] = (q_next[arm] - q[arm]) / TIME_STEP
            cmd[fingers] = finger_speed
            skel.setCommands(cmd)
            world.step()
            rec(phase)
            if phase in lines_of:
                dev = max(dev, _line_distance(skel, lines_of[phase]))
        return dev

    lines_of = {}
    rec("start", force=True)
    if targets is None:  # no detection: the arms hold the home pose, nothing is planned
        run("hold", DURATIONS["hold"], lambda s: q_home, 0.0)
        rec("hold", force=True)
        b = bracket_pose(bracket)
        out.bracket_rise_m = float(b[2, 3] - T_true[2, 3])
        out.bracket_tilt_deg = _tilt_deg(b)
    else:
        wp, ik_worst, lines = plan(skel, targets, closing_axis, waist_angle)
        skel.setPositions(q_home)
        out.ik_position_error_mm = 1000 * ik_worst
        lines_of = {ph: {s: lines[s][ph] for s in robot.SIDES} for ph in ("descend", "lift")}
        q_pre, q_grasp, q_top = wp["approach"][-1], wp["descend"][-1], wp["lift"][-1]
        run("approach", DURATIONS["approach"], lambda s: q_home + _smoothstep(s) * (q_pre - q_home), 0.0)
        dev = run("descend", DURATIONS["descend"], lambda s: _interp(wp["descend"], _smoothstep(s)), 0.0)
        # against where the holding points were before the arms moved (a finger that lands on a tab
        # pushes the bracket: the error is the perception's plus the IK's, not the push's)
        truth = assign_to_arms(br.transform_points(T_true, br.HOLDING_POINTS_BRACKET), waist_angle)
        out.gripper_error_mm = np.array([1000 * np.linalg.norm(robot.tcp_pose(skel, s)[:3, 3] - truth[i])
                                         for i, s in enumerate(robot.SIDES)])
        run("close", DURATIONS["close"], lambda s: q_grasp, -CLOSE_SPEED)
        touching = _fingers_touching(world, skel, bracket.getBodyNode(0))
        out.grasped = all(touching.values())
        if out.grasped and weld:
            weld_c = dart.constraint.WeldJointConstraint(skel.getBodyNode("left_hand"), bracket.getBodyNode(0))
            world.getConstraintSolver().addConstraint(weld_c)
        dev = max(dev, run("lift", DURATIONS["lift"], lambda s: _interp(wp["lift"], _smoothstep(s)), -CLOSE_SPEED))
        run("hold", DURATIONS["hold"], lambda s: q_top, -CLOSE_SPEED)
        rec("hold", force=True)
        out.line_deviation_mm = 1000 * dev
        b = bracket_pose(bracket)
        out.bracket_rise_m = float(b[2, 3] - T_true[2, 3])
        out.bracket_tilt_deg = _tilt_deg(b)
        out.lifted = bool(out.grasped and out.bracket_rise_m >= LIFT_FRACTION * LIFT_HEIGHT
                          and out.bracket_tilt_deg <= LIFT_TILT_MAX_DEG)
    if record:
        out.times, out.q = np.array(frames_t), np.array(frames_q)
        out.bracket_T, out.phase = np.array(frames_b), frames_p
    return out


def _line_distance(skel, lines_by_side) -> float:
    """The largest distance (m) of the two TCPs from their straight lines (segments (K, 3))."""
    worst = 0.0
    for side, pts in lines_by_side.items():
        a, b = pts[0], pts[-1]
        p = robot.tcp_pose(skel, side)[:3, 3]
        ab = b - a
        t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(p - (a + t * ab))))
    return worst


# --- rows for reproduce ---------------------------------------------------------------------------
ARM_CRITERIA = {
    "ik.position_error_mm_max": report.at_most(1.0, "mm"),
    "pickup.success_rate": report.at_least(0.95, "of the detected scenes"),
    "pickup.gripper_error_mm_max": report.at_most(2.0, "mm"),
}
ARM_WRONG = {
    "ik.position_error_mm_max": (310.0, "DLS started from the straight hanging arm q = 0 (elbow "
                                        "singularity) instead of the bent home pose: no convergence"),
    "pickup.success_rate": (0.0, "holding points taken at the marks themselves (no offset to the tabs):"
                                 " the fingers come down on the plate beside the tabs"),
    "pickup.gripper_error_mm_max": (15.0, "eq. (23)'s z_offset left out: the gripper goes to the top "
                                          "surface, 15 mm below the tab centre"),
}


def scene_inputs(scene):
    """(T_robot_bracket (4, 4), detected marks (4, 3) or None, waist_angle) from one scene.

    A scene is a mapping or an object with ``T_robot_bracket``, ``detected_marks_robot`` (the
    perception's marks in the robot frame, None when detection failed) and optionally
    ``waist_angle`` (rad, default 0), or a tuple in that order.
    """
    if isinstance(scene, (tuple, list)):
        T, marks, *rest = scene
        waist = rest[0] if rest else 0.0
    elif isinstance(scene, dict):
        T, marks, waist = scene["T_robot_bracket"], scene["detected_marks_robot"], scene.get("waist_angle", 0.0)
    else:
        T, marks = scene.T_robot_bracket, scene.detected_marks_robot
        waist = getattr(scene, "waist_angle", 0.0)
    if T is None:
        raise ValueError("scenes: a scene without a bracket (T_robot_bracket None) has nothing to pick up")
    return T, marks, float(waist)


def run_scenes(scenes, quick: bool = False) -> list[PickupResult]:
    """:func:`pick_up` on each scene (see :func:`scene_inputs`); ``quick`` keeps the first 12."""
    scenes = list(scenes)
    if not scenes:
        raise ValueError("scenes must not be empty")
    if quick:
        scenes = scenes[:12]
    from course_pkg.progress import progress

    results = []
    for scene in progress(scenes, desc="pick-up", unit="scene"):
        T, marks, waist = scene_inputs(scene)
        results.append(pick_up(T, marks, waist, record=False))
    return results


def arm_rows(scenes, quick: bool = False) -> list[report.ReproRow]:
    """The reproduce rows of the arms over the perception's scenes.

    ``scenes``: an iterable of scenes with the bracket, each giving ``T_robot_bracket`` (4, 4, the
    truth), ``detected_marks_robot`` ((4, 3) robot frame from the pipeline, or None when detection
    failed) and ``waist_angle`` (rad) — see :func:`scene_inputs`. Scenes whose detection failed are
    simulated too (the arms must stay still) but do not count in the rates. ``quick``: the first 12.

    Rows: ``ik.position_error_mm_max`` (the largest IK position error of every solve, mm),
    ``pickup.success_rate`` (lifted / detected), ``pickup.gripper_error_mm_max`` (the largest
    |TCP − true holding point| at the end of the descent, mm).
    """
    results = run_scenes(scenes, quick)
    detected = [r for r in results if r.detected]
    if not detected:
        raise ValueError("scenes: no scene has detected marks")
    ik_max = max(r.ik_position_error_mm for r in detected)
    rate = sum(r.lifted for r in detected) / len(detected)
    grip = max(float(np.max(r.gripper_error_mm)) for r in detected)
    c = ARM_CRITERIA
    return [
        report.make_row("ik.position_error_mm_max", "check", "largest IK position error (DLS)", "mm", None,
                        ik_max, c["ik.position_error_mm_max"]),
        report.make_row("pickup.success_rate", "check", f"bracket lifted ({len(detected)} detected scenes)",
                        "fraction", None, rate, c["pickup.success_rate"]),
        report.make_row("pickup.gripper_error_mm_max", "check", "largest gripper-to-holding-point error",
                        "mm", None, grip, c["pickup.gripper_error_mm_max"]),
    ]

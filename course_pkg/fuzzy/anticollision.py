"""Sections III.C and IV.C: the anti-collision system — seven IR rangers, side sums, a fuzzy steerer.

The seven infrared rangers C..I (Table 1: C, D left front; E, F, G middle front; H, I right front)
give voltages that Fig. 7 turns into distances (:meth:`course_pkg.fuzzy.robot.Infrared.distance`,
10-80 cm). The paper then sums them by side,

    LS = C + D + E        (7)        FS = E + F + G        (8)        RS = G + H + I        (9)

(m; each sum lies in [0.3, 2.4] m, 2.4 m meaning "nothing within 80 cm"), and feeds them to a fuzzy
controller whose flow chart (Fig. 8) is missing from the text. IV.C only says that an L-shaped
obstacle is put across the robot's path and the robot goes round it without touching the wall.

Our reconstruction of Fig. 8 is a zero-order Sugeno controller (:class:`AvoidanceController`, the
same inference as section III.A's :class:`~course_pkg.fuzzy.sugeno.SugenoController`) with three
inputs: FS, the balance B = LS − RS (m, positive when the left is freer) and the heading error to the
goal φ (rad, positive when the goal lies to the left). It outputs a forward voltage V and a turn
voltage difference ΔV (V, positive turns left), and the wheels get

    u_R = V + ΔV,        u_L = V − ΔV        (V).

The rules are :data:`RULES`: obstacle ahead → slow down or back off and turn toward the freer
side; obstacle on one side → veer away from it; free → drive on toward the goal.

:func:`run_anticollision` runs it on the I90 in pymunk around the L of :data:`OBSTACLE`. The goal
bearing comes from the robot's dead reckoning (eqs. 1-5 integrated from the encoders), not from
the true pose. One control period of it, voltages in and wheel voltages out, is
:func:`avoidance_voltages`; :func:`run_avoidance` runs the same loop with any such step in it (the
chapter's simulator exercise) and returns the metrics it is scored on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.fuzzy.robot import I90Robot, Infrared, RobotParams, kinematics_step
from course_pkg.fuzzy.sugeno import triangle_memberships
from course_pkg.geometry import point_segment_distance as _point_segment_distance
from course_pkg.planar import static_space, wrap_angle
from course_pkg.validation import as_float, as_float_array, non_negative, positive


#: Indices of C..I in a (…, 7) distance array that make up LS, FS, RS (eqs. 7-9).
LEFT_SIDE, FRONT_SIDE, RIGHT_SIDE = (0, 1, 2), (2, 3, 4), (4, 5, 6)


def side_sums(distances) -> tuple:
    """Eqs. (7)-(9): (LS, FS, RS) (m) from the seven IR distances ``distances`` (m), shape (7,)
    or (…, 7), in the order C, D, E, F, G, H, I:

        LS = C + D + E,    FS = E + F + G,    RS = G + H + I.

    Returns three floats for (7,), else three arrays of shape (…)."""
    d = as_float_array("distances", distances)
    if d.ndim < 1 or d.shape[-1] != 7:
        raise ValueError(f"distances must have shape (7,) or (..., 7) (C..I), got shape {d.shape}")
    if np.any(d < 0):
        raise ValueError(f"distances must be non-negative, got {d}")
    sums = tuple(d[..., list(idx)].sum(axis=-1) for idx in (LEFT_SIDE, FRONT_SIDE, RIGHT_SIDE))
    return tuple(float(s) for s in sums) if d.ndim == 1 else sums


#: Linguistic terms of the inputs, in the order of their centres.
FS_TERMS = ("NEAR", "MID", "FAR")
BALANCE_TERMS = ("RFREE", "EVEN", "LFREE")
HEADING_TERMS = ("RIGHT", "AHEAD", "LEFT")
#: The antecedent that matches any heading.
ANY = "ANY"
#: Singletons (V) of the two outputs. ΔV > 0 turns left (the right wheel gets more).
FORWARD_VOLTAGES = {"BACK": -1.5, "SLOW": 3.0, "FAST": 6.0}
TURN_VOLTAGES = {"HARD_RIGHT": -5.0, "RIGHT": -1.0, "STRAIGHT": 0.0, "LEFT": 1.0, "HARD_LEFT": 5.0}

#: The rule base: (FS, LS − RS, heading to goal, → V, → ΔV).
RULES = (
    # FS     balance  heading  V       ΔV
    ("NEAR", "RFREE", ANY,     "BACK", "HARD_RIGHT"),   # 1
    ("NEAR", "EVEN",  "RIGHT", "BACK", "HARD_RIGHT"),   # 2
    ("NEAR", "EVEN",  "AHEAD", "BACK", "HARD_RIGHT"),   # 3
    ("NEAR", "EVEN",  "LEFT",  "BACK", "HARD_LEFT"),    # 4
    ("NEAR", "LFREE", ANY,     "BACK", "HARD_LEFT"),    # 5
    ("MID",  "RFREE", ANY,     "SLOW", "HARD_RIGHT"),   # 6
    ("MID",  "EVEN",  "RIGHT", "SLOW", "HARD_RIGHT"),   # 7
    ("MID",  "EVEN",  "AHEAD", "SLOW", "HARD_RIGHT"),   # 8
    ("MID",  "EVEN",  "LEFT",  "SLOW", "HARD_LEFT"),    # 9
    ("MID",  "LFREE", ANY,     "SLOW", "HARD_LEFT"),    # 10
    ("FAR",  "RFREE", ANY,     "FAST", "HARD_RIGHT"),   # 11
    ("FAR",  "EVEN",  "RIGHT", "FAST", "RIGHT"),        # 12
    ("FAR",  "EVEN",  "AHEAD", "FAST", "STRAIGHT"),     # 13
    ("FAR",  "EVEN",  "LEFT",  "FAST", "LEFT"),         # 14
    ("FAR",  "LFREE", ANY,     "FAST", "HARD_LEFT"),    # 15
)
"""The 15 rules of :class:`AvoidanceController`, our reconstruction of the missing Fig. 8.

Antecedents: FS = E + F + G is NEAR (about 0.3 m per ranger, FS ≈ 0.9 m), MID (≈ 0.6 m per
ranger) or FAR (nothing within the 0.8 m range, FS = 2.4 m); the balance B = LS − RS is RFREE (the
right sees more free space, B ≈ −0.3 m), EVEN or LFREE (B ≈ +0.3 m); the goal lies to the RIGHT,
AHEAD or to the LEFT (φ ≈ ∓22.5°, 0); ANY: the heading does not matter. Consequents: V is BACK
(−1.5 V, creeping backwards), SLOW (3 V) or FAST (6 V, ≈ 0.36 m/s); ΔV turns HARD (±5 V, nearly on
the spot at SLOW) or gently (±1 V), positive to the left.

* Rules 1-5, obstacle close ahead (NEAR): back off and turn hard toward the freer side (1: right
  freer → hard right; 5: left freer → hard left). With the sides even (2-4) turn toward the goal
  (4: goal left → hard left), and to the right when the goal is ahead or to the right (2, 3): the
  flow chart's "else" branch, so that the robot picks a side instead of stalling at the wall.
* Rules 6-10, obstacle in range ahead (MID): the same turns at the slow forward voltage.
* Rules 11 and 15, nothing ahead but something on one side: keep cruising and veer hard away from
  the nearer side (11: left side nearer → hard right; 15: right side nearer → hard left). Hard, so
  that the robot keeps the obstacle at the edge of the 80 cm range: the outer rangers look only
  60° off the heading, so an edge beside the bumper is out of sight, and a robot that hugged the
  obstacle would sweep its front corner into the edge on turning back toward the goal.
* Rules 12-14, free (FAR and EVEN): cruise and steer toward the goal, ΔV = ±1 V once the goal is
  22.5° or more off the heading, proportionally in between (a saturating pursuit).

Every (FS, B, heading) combination is covered exactly once, so with triangular partitions and the
product the firing strengths sum to 1 (:class:`AvoidanceController` checks the cover).
"""

#: The goal-seeking consequents (rules 12-14), by heading term.
GOAL_RULES = {r[2]: r[3:] for r in RULES if r[:2] == ("FAR", "EVEN")}


def goal_seeking_rules() -> tuple:
    """:data:`RULES` with the obstacle avoidance taken out: every (FS, B) cell gets the goal rules
    12-14, so the controller ignores the IR rangers (the naive path, for comparison)."""
    return tuple((fs, b, h, *GOAL_RULES[h]) for fs in FS_TERMS for b in BALANCE_TERMS for h in HEADING_TERMS)


def _rule_tables(rules, forward: dict, turn: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """(i_FS, i_B, i_φ, z_V, z_ΔV), each (R,), for ``rules``; i_φ = len(HEADING_TERMS) means ANY.
    Checks that every input combination is covered exactly once."""
    heads = HEADING_TERMS + (ANY,)
    try:
        rows = [tuple(r) for r in rules]
        if not rows or any(len(r) != 5 for r in rows):
            raise ValueError
        i_fs = np.array([FS_TERMS.index(r[0]) for r in rows], dtype=np.intp)
        i_b = np.array([BALANCE_TERMS.index(r[1]) for r in rows], dtype=np.intp)
        i_h = np.array([heads.index(r[2]) for r in rows], dtype=np.intp)
        z_v = np.array([forward[r[3]] for r in rows], dtype=float)
        z_dv = np.array([turn[r[4]] for r in rows], dtype=float)
    except (ValueError, KeyError, TypeError):
        raise ValueError(f"rules must be rows (FS in {FS_TERMS}, balance in {BALANCE_TERMS}, heading in "
                         f"{heads}, V in {tuple(forward)}, dV in {tuple(turn)})") from None
    nh = len(HEADING_TERMS)
    count = np.zeros((len(FS_TERMS), len(BALANCE_TERMS), nh), dtype=int)
    for a, b, h in zip(i_fs, i_b, i_h):
        count[a, b, slice(None) if h == nh else h] += 1
    if np.any(count != 1):
        a, b, h = np.argwhere(count != 1)[0]
        raise ValueError(f"rules must cover every (FS, balance, heading) exactly once; ({FS_TERMS[a]}, "
                         f"{BALANCE_TERMS[b]}, {HEADING_TERMS[h]}) is covered {count[a, b, h]} times")
    return i_fs, i_b, i_h, z_v, z_dv


@dataclass(frozen=True)
class AvoidanceController:
    """Zero-order Sugeno steerer over (FS, B = LS − RS, φ) with the rules :data:`RULES`.

    Memberships are triangles (``triangle_memberships``, shoulders at both ends) centred at
    ``fs_centres`` (m, (3,)) for NEAR, MID, FAR; ``balance_centres`` (m, (3,)) for RFREE, EVEN,
    LFREE; ``heading_centres`` (rad, (3,)) for RIGHT, AHEAD, LEFT (φ is wrapped to (−π, π]
    first). Rule r fires with the product w_r = μ_FS(FS) μ_B(B) μ_φ(φ)
    (μ_φ ≡ 1 for ANY), and

        V = Σ_r w_r z_V,r / Σ_r w_r,        ΔV = Σ_r w_r z_ΔV,r / Σ_r w_r        (V),

    with the singletons ``forward`` and ``turn`` ((term, V) pairs). Vectorised over any
    broadcastable inputs.
    """

    fs_centres: tuple = (0.9, 1.8, 2.4)
    balance_centres: tuple = (-0.3, 0.0, 0.3)
    heading_centres: tuple = (-np.pi / 8, 0.0, np.pi / 8)
    forward: tuple = tuple(FORWARD_VOLTAGES.items())
    turn: tuple = tuple(TURN_VOLTAGES.items())
    rules: tuple = RULES

    def __post_init__(self):
        for name, n in (("fs_centres", len(FS_TERMS)), ("balance_centres", len(BALANCE_TERMS)),
                        ("heading_centres", len(HEADING_TERMS))):
            c = as_float_array(name, getattr(self, name), (n,))
            if np.any(np.diff(c) <= 0):
                raise ValueError(f"{name} must be strictly increasing, got {c}")
        for name in ("forward", "turn"):
            try:
                d = dict(getattr(self, name))
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be (term, volts) pairs") from None
            as_float_array(name, list(d.values()), (len(d),))
        self._tables()                                  # validates the rules

    def _tables(self):
        return _rule_tables(self.rules, dict(self.forward), dict(self.turn))

    def firing_strengths(self, fs, balance, heading) -> np.ndarray:
        """w (…, R): strength of each rule of :attr:`rules` at front sum ``fs`` (m), balance
        ``balance`` = LS − RS (m) and heading error ``heading`` (rad); they sum to 1."""
        fs, balance, heading = np.broadcast_arrays(as_float_array("fs", fs), as_float_array("balance", balance),
                                                   as_float_array("heading", heading))
        i_fs, i_b, i_h, _, _ = self._tables()
        m_fs = triangle_memberships(fs, self.fs_centres)                 # (…, 3)
        m_b = triangle_memberships(balance, self.balance_centres)        # (…, 3)
        m_h = triangle_memberships(wrap_angle(heading), self.heading_centres)   # (…, 3)
        m_h = np.concatenate([m_h, np.ones(m_h.shape[:-1] + (1,))], axis=-1)   # last column: ANY
        return m_fs[..., i_fs] * m_b[..., i_b] * m_h[..., i_h]

    def __call__(self, fs, balance, heading):
        """(V, ΔV) (V): forward voltage and turn difference; floats for scalar inputs, else arrays
        of the broadcast shape."""
        w = self.firing_strengths(fs, balance, heading)
        _, _, _, z_v, z_dv = self._tables()
        den = w.sum(axis=-1)                            # = 1 up to rounding (full cover)
        v, dv = (w @ z_v) / den, (w @ z_dv) / den
        if v.ndim == 0:
            return float(v), float(dv)
        return v, dv


#: The chapter's IR sensor and avoidance controller, built once.
_INFRARED = Infrared.from_model()
_CONTROLLER = AvoidanceController()


def wheel_voltages(v, dv) -> tuple:
    """(u_R, u_L) = (V + ΔV, V − ΔV) (V)."""
    v, dv = np.asarray(v, dtype=float), np.asarray(dv, dtype=float)
    return v + dv, v - dv


#: Start pose [x, y, θ] (m, m, rad): the body centre at the origin, heading along +x.
START_POSE = (0.0, 0.0, 0.0)
#: Goal (m): 4 m straight ahead, behind the obstacle.
GOAL = (4.0, 0.0)
#: Reaching the goal: the body centre within this distance of :data:`GOAL` (m).
GOAL_TOLERANCE = 0.15
#: The L (segment end points, m, shape (2, 2, 2)): a 1.0 m bar across the path at x = 2 m,
#: y ∈ [−0.5, 0.5], and a 0.6 m leg from its left end back toward the start (x ∈ [1.4, 2.0] at
#: y = 0.5), so that the left is a dead end and the way round is to the right.
OBSTACLE = np.array([[[2.0, -0.5], [2.0, 0.5]],
                     [[2.0, 0.5], [1.4, 0.5]]])
#: The L mirrored in the x axis: the dead end on the right, the way round to the left.
MIRRORED_OBSTACLE = OBSTACLE * np.array([1.0, -1.0])
#: Half thickness of the walls (m): pymunk segment radius.
WALL_RADIUS = 0.01
#: Start-placement scatter, seeded (m, m, rad): std of x, y and θ about :data:`START_POSE`.
START_SCATTER = (0.03, 0.03, np.radians(3.0))


def body_polygon(pose, length: float, width: float) -> np.ndarray:
    """Corners (…, 4, 2) (m) of the length × width (m) body box at pose(s) ``pose`` (…, 3)
    [x, y, θ], counter-clockwise from the front right."""
    p = as_float_array("pose", pose)
    if p.shape[-1:] != (3,):
        raise ValueError(f"pose must have shape (3,) or (K, 3), got {p.shape}")
    h, w = positive("length", length) / 2, positive("width", width) / 2
    local = np.array([[h, -w], [h, w], [-h, w], [-h, -w]])
    c, s = np.cos(p[..., 2])[..., None], np.sin(p[..., 2])[..., None]
    x = p[..., 0][..., None] + c * local[:, 0] - s * local[:, 1]
    y = p[..., 1][..., None] + s * local[:, 0] + c * local[:, 1]
    return np.stack([x, y], axis=-1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def clearance(pose, segments, length: float, width: float, wall_radius: float = 0.0) -> np.ndarray:
    """Distance (K,) (m) from the body box (``length`` × ``width``, m) at each pose (K, 3) to the
    nearest of the wall segments (S, 2, 2) (m), minus ``wall_radius`` (m); 0 where they overlap,
    ∞ if there are no segments.

    Box and segment are apart by min over the box edges e and segments s of the distance between
    e and s, which is 0 if they cross and otherwise the least end-point-to-segment distance."""
    seg = as_float_array("segments", segments, (None, 2, 2))
    r = non_negative("wall_radius", wall_radius)
    corners = body_polygon(as_float_array("pose", pose, (None, 3)), length, width)   # (K, 4, 2)
    if len(seg) == 0:
        return np.full(len(corners), np.inf)
    e0 = corners[:, :, None, :]                                  # (K, 4, 1, 2) edge starts
    e1 = np.roll(corners, -1, axis=1)[:, :, None, :]             # edge ends
    s0, s1 = seg[None, None, :, 0, :], seg[None, None, :, 1, :]  # (1, 1, S, 2)
    d = np.minimum.reduce([_point_segment_distance(e0, s0, s1), _point_segment_distance(e1, s0, s1),
                           _point_segment_distance(s0, e0, e1), _point_segment_distance(s1, e0, e1)])
    cross = ((_cross(e1 - e0, s0 - e0) * _cross(e1 - e0, s1 - e0) < 0)
             & (_cross(s1 - s0, e0 - s0) * _cross(s1 - s0, e1 - s0) < 0))
    d = np.where(cross, 0.0, d)
    # a wall end inside the (convex, counter-clockwise) box: left of every edge
    inside = np.all(_cross(e1 - e0, s0 - e0) > 0, axis=1) | np.all(_cross(e1 - e0, s1 - e0) > 0, axis=1)   # (K, S)
    d = d.min(axis=1)                                            # over edges: (K, S)
    d = np.where(inside, 0.0, d)
    return np.maximum(d.min(axis=1) - r, 0.0)


@dataclass
class AvoidanceRun:
    """One run of :func:`run_anticollision`, sampled at the control period T = 0.1 s.

    ``t`` (K,) s; ``pose`` (K, 3) true [x, y, θ] (m, rad); ``odometry`` (K, 3) the dead-reckoned
    pose the controller used; ``u`` (K, 2) voltages [u_R, u_L] (V) applied from t_k (0, 0 at the
    sample where the goal is reached); ``ir_distances`` (K, 7) the Fig. 7 distances C..I (m);
    ``reached_goal``: the body centre came within :data:`GOAL_TOLERANCE` of the goal;
    ``collided``: the body touched a wall in any physics sub-step; ``min_clearance`` (m): least
    distance from the body box to the obstacle's surface over the samples; ``time_to_goal`` (s),
    NaN if the goal was not reached."""

    t: np.ndarray
    pose: np.ndarray
    odometry: np.ndarray
    u: np.ndarray
    ir_distances: np.ndarray
    reached_goal: bool
    collided: bool
    min_clearance: float
    time_to_goal: float


def avoidance_voltages(ir_voltages, goal_bearing, controller: AvoidanceController | None = None,
                       infrared: Infrared | None = None) -> tuple:
    """One control period of the anti-collision system: the wheel voltages (u_R, u_L) (V) for the
    seven IR voltages ``ir_voltages`` (7,) (V, C..I) and the goal bearing ``goal_bearing`` φ (rad,
    positive when the goal lies to the left):

    Fig. 7 (``infrared``'s :meth:`~course_pkg.fuzzy.robot.Infrared.distance`, default the chapter's
    sensor), eqs. (7)-(9) (:func:`side_sums`), ``controller`` (default :class:`AvoidanceController`)
    on (FS, LS − RS, φ) → (V, ΔV), and u_R = V + ΔV, u_L = V − ΔV. Returns two floats."""
    ir = infrared or _INFRARED
    ls, fs, rs = side_sums(ir.distance(as_float_array("ir_voltages", ir_voltages, (7,))))
    v, dv = (controller or _CONTROLLER)(fs, ls - rs, as_float("goal_bearing", goal_bearing))
    return float(v + dv), float(v - dv)


def _drive(step, obstacle, goal, seed: int, max_time: float, start_scatter, params: RobotParams | None,
           stop_on_collision: bool) -> AvoidanceRun:
    """The run of :func:`run_anticollision` with ``step(ir_voltages (7,), φ) -> (u_R, u_L)`` in the
    loop; the step's return value is checked (``ValueError`` naming it when unusable)."""
    params = params or RobotParams.from_model()
    seg = as_float_array("obstacle", obstacle, (None, 2, 2))
    g = as_float_array("goal", goal, (2,))
    scatter = as_float_array("start_scatter", start_scatter, (3,))
    if np.any(scatter < 0):
        raise ValueError(f"start_scatter must be non-negative, got {scatter}")
    T = params.control_period
    steps = int(round(positive("max_time", max_time) / T))
    rng = np.random.default_rng(seed)
    pose0 = np.asarray(START_POSE, dtype=float) + scatter * rng.standard_normal(3)
    space = static_space(seg, radius=WALL_RADIUS)
    robot = I90Robot(space, pose0, params, rng)
    est = robot.pose
    travel = robot.travel.copy()
    t, poses, odo, us, irs = [], [], [], [], []
    reached = False
    for k in range(steps + 1):
        pose = robot.pose
        volts = robot.infrared()
        d = robot.ir.distance(volts)
        reached = bool(np.hypot(*(pose[:2] - g)) <= GOAL_TOLERANCE)
        stop = reached or k == steps or (stop_on_collision and robot.collided)
        if stop:
            u = (0.0, 0.0)
        else:
            phi = float(wrap_angle(np.arctan2(g[1] - est[1], g[0] - est[0]) - est[2]))
            u = _checked_voltages(step(volts.copy(), phi))
        t.append(round(k * T, 9))
        poses.append(pose)
        odo.append(est)
        us.append(u)
        irs.append(d)
        if stop:
            break
        robot.step(*u)
        step_travel = robot.travel - travel              # [right, left] rim travel of the period (m)
        travel = robot.travel.copy()
        est = kinematics_step(est, step_travel[0] / T, step_travel[1] / T, T, params.wheel_base)
        est[2] = float(wrap_angle(est[2]))
    pose = np.array(poses)
    clear = clearance(pose, seg, params.length, params.width, WALL_RADIUS)
    return AvoidanceRun(np.array(t), pose, np.array(odo), np.array(us), np.array(irs), reached, robot.collided,
                        float(clear.min()), t[-1] if reached else float("nan"))


def _checked_voltages(value) -> tuple:
    """``value`` as (u_R, u_L), two finite floats, or ``ValueError`` saying what came back."""
    try:
        u = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        u = None
    if u is None or u.shape != (2,) or not np.all(np.isfinite(u)):
        if isinstance(value, np.ndarray):
            text = f"an array of shape {value.shape}"
        else:
            text = " ".join(repr(value).split())
            text = text[:60] + ("…" if len(text) > 60 else "")
        raise ValueError(f"step returned {text}: expected (u_right, u_left), two finite voltages (V)")
    return float(u[0]), float(u[1])


def run_anticollision(seed: int = 0, max_time: float = 60.0, controller: AvoidanceController | None = None,
                      obstacle=OBSTACLE, goal=GOAL, start_scatter=START_SCATTER,
                      params: RobotParams | None = None) -> AvoidanceRun:
    """Drive the I90 from about :data:`START_POSE` to ``goal`` (2,) (m) past ``obstacle`` (S, 2, 2)
    (m) with ``controller`` (default :class:`AvoidanceController`), for at most ``max_time`` (s).

    Every T = 0.1 s: read the seven IR voltages and turn them into distances (Fig. 7), sum them
    (eqs. 7-9), take the heading error φ = atan2(g_y − ŷ, g_x − x̂) − θ̂ from the dead-reckoned pose
    (x̂, ŷ, θ̂) (eqs. 1-5 over the encoder travel, started at the true start pose), and apply
    u_R = V + ΔV, u_L = V − ΔV (:func:`avoidance_voltages`). ``seed`` seeds the start scatter
    (``start_scatter``, std of x, y (m) and θ (rad)) and the robot's motor and sensor noise."""
    controller = controller or _CONTROLLER
    return _drive(lambda volts, phi: avoidance_voltages(volts, phi, controller), obstacle, goal, seed, max_time,
                  start_scatter, params, stop_on_collision=False)


#: The simulator exercise's bounds: reach the goal (body centre within :data:`GOAL_TOLERANCE`),
#: touch nothing, and take at most this long (s); a run lasts at most :data:`AVOIDANCE_MAX_TIME`.
AVOIDANCE_TIME_LIMIT = 30.0
AVOIDANCE_MAX_TIME = 40.0


def run_avoidance(step, obstacle, goal, seed: int, max_time: float = AVOIDANCE_MAX_TIME) -> dict:
    """The anti-collision run (:func:`run_anticollision`, IV.C) with the controller ``step`` in the
    loop: every T = 0.1 s it gets the seven IR voltages (7,) (V, C..I, noisy) and the goal bearing
    φ (rad) from the robot's dead reckoning, and returns the wheel voltages (u_R, u_L) (V).

    The I90 starts near the origin heading along +x (``seed`` seeds the start scatter, the motors'
    and the rangers' noise) and drives past ``obstacle`` (S, 2, 2) (m, wall segments) to ``goal``
    (2,) (m). The run stops when the body centre is within :data:`GOAL_TOLERANCE` of the goal, at the
    first touch of a wall, or after ``max_time`` (s). Metrics: ``final_distance_m`` (body centre to
    goal at the end, m), ``collisions`` (1 if the body touched a wall, else 0), ``time_s`` (time to
    the goal, s; ``max_time`` if it was not reached), ``min_clearance_m`` (least distance from the
    body box to a wall over the samples, m; not scored), and ``trace``: ``t`` (K,), ``pose`` (K, 3),
    ``odometry`` (K, 3), ``u`` (K, 2), ``ir_distances`` (K, 7), ``obstacle``, ``goal``.

    ``ValueError`` if ``step`` returns anything but two finite numbers; exceptions raised by
    ``step`` propagate."""
    if not callable(step):
        raise ValueError(f"step must be callable, got {type(step).__name__}")
    seg = as_float_array("obstacle", obstacle, (None, 2, 2))
    g = as_float_array("goal", goal, (2,))
    run = _drive(step, seg, g, int(seed), max_time, START_SCATTER, None, stop_on_collision=True)
    final = float(np.hypot(*(run.pose[-1, :2] - g)))
    return {"final_distance_m": final, "collisions": float(run.collided),
            "time_s": float(run.time_to_goal) if run.reached_goal else float(max_time),
            "min_clearance_m": run.min_clearance,
            "trace": {"t": run.t, "pose": run.pose, "odometry": run.odometry, "u": run.u,
                      "ir_distances": run.ir_distances, "obstacle": seg, "goal": g}}

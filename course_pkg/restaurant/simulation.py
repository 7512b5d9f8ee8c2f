"""Section V: three robots serve six tasks (Table IV, Figs. 9-10) in pymunk.

At t = 0 the Boss node holds two receptions, two meal deliveries and two plate retrievals
(``models/restaurant_world.json``, key ``tasks``). Each control period T = 0.1 s:

0. with ``localize`` (the default), every robot reads its odometry, scans with its LDS-01 (5 Hz,
   pymunk ray casts in which the other robots appear) and updates its own AMCL
   (:class:`~course_pkg.restaurant.kld.KLDSamplingMCL` on the map_server map's likelihood field)
   once it has moved :data:`UPDATE_MIN_D` m or turned :data:`UPDATE_MIN_A` rad; everything below
   uses the pose it believes, never the true one;
1. the Boss node auctions the waiting tasks to the idle robots (:func:`~course_pkg.restaurant.
   allocation.auction`; a bid is the length of the robot's Dijkstra route to the task's first
   point);
2. every busy robot follows its route — task point → circle points → task point, Fig. 8 — with the
   local planner (``planner``: "dwa", the paper's, Table III, among the obstacles of its own scan —
   or, without AMCL, the map's walls and the other robots' discs; or "pursuit", plain heading
   control that ignores them, for contrast). With DWA, a task point serves one robot at a time
   (the next parks beside its route :data:`HOLD_DISTANCE` short of it), a robot stuck face to face
   with a more urgent one gives way, and one parked on another's way moves aside;
3. at each end of a task it stops for the task's service time (greeting, loading, unloading);
4. a robot with nothing left to do drives to the standby point (the star of Fig. 8e).

A task's processing time is the time from t = 0 to the moment it is finished (Table IV: the times
grow for the tasks served second). The bodies are pymunk discs of a Turtlebot3 Burger's size
driven at (v, ω) through the shared driven-body recipe, so walls and other robots stop them.

:class:`Service` is that loop one control period at a time, for the Boss node's HTTP service:
orders come and go while it runs (``submit``, ``cancel``), each ``step`` returns what happened to
them (accept, succeed, abort, cancel — the events of the action protocol), and an order that cannot
be served is refused or aborted with its reason while the others go on. :func:`run_service` is a
loop over it with the six tasks of Table IV known at t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pymunk

from course_pkg.planar import add_driven_body, wrap_angle
from course_pkg.restaurant.allocation import Task, auction
from course_pkg.geometry import compose_pose, distance_to_segments, invert_pose
from course_pkg.restaurant.dwa import DWAParams, dwa_command, lookahead_goal, path_arclength, project_onto_path
from course_pkg.restaurant.global_localization import lds_scan
from course_pkg.restaurant.graph import route
from course_pkg.restaurant.kld import KLDParams, KLDSamplingMCL, _motion
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import as_float_array, positive

#: How close (m) a robot must come to the last point of its route to have arrived.
ARRIVAL_TOLERANCE = 0.15
#: Look-ahead (m) along the route for the local goal.
LOOKAHEAD = 0.6
#: A robot that has made less than this much progress (m) in :data:`BLOCKED_TIME` is blocked
#: by another and replans its route around it (ROS's global replanning on the costmap).
BLOCKED_PROGRESS = 0.05
BLOCKED_TIME = 3.0
#: A task point serves one robot at a time. It is claimed by a robot within this distance (m) of it
#: that is bound for it, serving at it, or leaving it; any other robot bound for it holds still at
#: that distance until the claim ends (the circle points of Fig. 8 are where robots queue).
HOLD_DISTANCE = 2.2


def table4_tasks(restaurant=None) -> list[Task]:
    """The six tasks of section V, in arrival order."""
    r = restaurant or load_restaurant()
    return [Task(t["name"], t["kind"], t["from"], t["to"], k) for k, t in enumerate(r.data["tasks"]["table4"])]


@dataclass
class TaskRecord:
    """What happened to one task: who served it, when it was allocated and when it was done (s)."""

    task: Task
    robot: int
    bid: float
    allocated: float
    finished: float = float("nan")


@dataclass
class ServiceRun:
    """A whole service: ``t`` (K,); ``poses`` (K, 3 robots, 3); ``records`` one per task; the
    closest two robots came (m, centre to centre); whether any robot touched a wall or another."""

    t: np.ndarray
    poses: np.ndarray
    records: list
    min_separation: float
    collided: bool
    planner: str
    extra: dict = field(default_factory=dict)

    def processing_times(self) -> dict:
        """Task name → time from t = 0 to finished (s)."""
        return {r.task.name: r.finished for r in self.records}


class _Robot:
    def __init__(self, space, pose, radius, index):
        self.index = index
        self.body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, radius))
        self.body.position = (float(pose[0]), float(pose[1]))
        self.body.angle = float(pose[2])
        self.shape = pymunk.Circle(self.body, radius)
        self.shape.friction = 0.5
        self.control = add_driven_body(space, self.body, self.shape, 30.0, 3.0)
        # the robots must see each other: a group of their own would hide them from one another
        self.shape.filter = pymunk.ShapeFilter(group=10 + index)
        self.state = "idle"
        self.route = None
        self.task = None
        self.wait_until = 0.0
        self.point = None              # (position, circle index) of the point it last reached
        self.velocity = np.zeros(2)
        self.progress_mark = (0.0, np.zeros(2))   # (time, position) of the last check for a block
        self.park = None                          # where it waits beside its route for a task point
        self.yield_until = -1.0                   # it gives way (parked beside its route) until then
        self.replans = 0
        self.goal_mark = (0.0, np.inf)            # (time, distance left) of the goal's last progress

        self.localizer = None                     # _Localizer when the robot runs AMCL

    @property
    def believed(self):
        """The pose the robot plans from: its own estimate (with AMCL), else the true pose."""
        return self.pose if self.localizer is None else self.localizer.estimate

    @property
    def pose(self):
        b = self.body
        return np.array([b.position.x, b.position.y, float(wrap_angle(b.angle))])


def _claims(o, point) -> bool:
    """Does robot ``o`` hold the task point ``point`` (near it and bound for, serving at or leaving it)?"""
    if np.hypot(*(o.pose[:2] - point)) >= HOLD_DISTANCE:
        return False
    bound = o.state in ("to start", "to end") and np.allclose(o.route[-1], point)
    serving = o.state in ("at start", "at end")
    leaving = o.point is not None and np.allclose(o.point[0], point)
    return bound or serving or leaving


def _must_hold(r, point, robots) -> bool:
    """Robot ``r``, bound for ``point``, waits at :data:`HOLD_DISTANCE` while another claims it; of two
    robots bound for it, the nearer goes first."""
    d = np.hypot(*(r.pose[:2] - point))
    if d > HOLD_DISTANCE + 0.05:
        return False
    for o in robots:
        if o is r or not _claims(o, point):
            continue
        bound = o.state in ("to start", "to end") and np.allclose(o.route[-1], point)
        if not bound or np.hypot(*(o.pose[:2] - point)) < d:
            return True
    return False


#: How far beside its route (m) a waiting robot parks, leaving the route to robots coming out.
PARK_OFFSET = 0.5
#: How long (s) a robot that gives way stays parked.
YIELD_TIME = 8.0


def _rank(r) -> tuple:
    """Right of way: a robot with a more urgent task (lower rank) goes first; idle robots last."""
    return (r.task.rank if r.task is not None else (9, 0), r.index)


def _park_point(route_pts, position, walls):
    """A point :data:`PARK_OFFSET` to the side of the route at ``position``, on whichever side is
    farther from the walls."""
    k = _next_vertex(route_pts, position)
    d = route_pts[min(k, len(route_pts) - 1)] - route_pts[k - 1]
    d = d / max(np.linalg.norm(d), 1e-12)
    side = np.array([-d[1], d[0]])
    options = np.array([position + PARK_OFFSET * side, position - PARK_OFFSET * side])
    return options[int(np.argmax(distance_to_segments(options, walls)))]


def _next_vertex(route_pts, position) -> int:
    """Index of the first route vertex after the route point closest to ``position``."""
    seg = np.diff(route_pts, axis=0)
    lens2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-12)
    tt = np.clip(np.einsum("ij,ij->i", position - route_pts[:-1], seg) / lens2, 0, 1)
    k = int(np.argmin(np.linalg.norm(route_pts[:-1] + tt[:, None] * seg - position, axis=1)))
    return k + 1


def pursuit_command(pose, goal, max_speed, max_turn_rate, gain=2.0):
    """Heading control toward ``goal``: ω = gain·heading error (clipped), v = max speed × cos of it
    (0 when the goal is behind). Ignores every obstacle."""
    err = float(wrap_angle(np.arctan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2]))
    return max_speed * max(np.cos(err), 0.0), float(np.clip(gain * err, -max_turn_rate, max_turn_rate))


#: The kinds of order the Boss node takes, and the task each makes with its ``point``: a reception
#: leads a guest from the reception to the point, a meal goes from the kitchen to it, plates come
#: from it back to the kitchen. The long names are the allocation's (:data:`allocation.PRIORITY`).
ORDER_KINDS = {"reception": ("reception", "reception", None), "meal": ("meal delivery", "kitchen", None),
               "plate": ("plate retrieval", None, "kitchen")}
ORDER_KINDS["meal delivery"], ORDER_KINDS["plate retrieval"] = ORDER_KINDS["meal"], ORDER_KINDS["plate"]
#: A robot on a goal that has not come :data:`PROGRESS_STEP` m closer to its end within this many
#: seconds of driving (holding and serving not counted) aborts it (move_base's controller patience).
PATIENCE = 60.0
PROGRESS_STEP = 0.05
#: Clearance (m) beyond the robot's radius that a goal given by coordinates must have from every wall.
GOAL_CLEARANCE = 0.05


#: AMCL in the loop (ROS amcl's and the Turtlebot3 launch file's settings where they have one):
#: the LDS-01 turns at 5 Hz (a scan every :data:`SCAN_PERIOD` s); the filter updates once the
#: odometry has moved :data:`UPDATE_MIN_D` m or turned :data:`UPDATE_MIN_A` rad since its last
#: update (``update_min_d``, ``update_min_a``); between updates the pose is the last estimate
#: moved by the odometry (amcl's map → odom correction).
SCAN_PERIOD = 0.2
UPDATE_MIN_D = 0.1
UPDATE_MIN_A = 0.2
#: The wheel odometry's own error, in the motion model's terms (α1..α4, Thrun et al. Table 5.6):
#: what the filter's larger ``alpha`` has to cover.
ODOMETRY_ALPHA = (0.02, 0.02, 0.02, 0.02)
#: The filter's settings in the loop: :class:`KLDParams` with no free-ray check (tracking from a
#: known start does not need the negative information global localization does; amcl has none),
#: σ_hit = 0.2 m (amcl's) and a milder tempering, γ = 0.5 instead of 0.2 (the tracked cloud is
#: small, so the over-confidence γ corrects for matters less than following the robot closely:
#: measured over the Table IV service, p95 of the error 0.12 m with γ = 0.5, 0.19 m with 0.2).
TRACKING_PARAMS = KLDParams(max_beams=24, max_free_beams=0, sigma_hit=0.2, alpha=(0.05, 0.05, 0.05, 0.05),
                            likelihood_exponent=0.5)
#: The local costmap's obstacle layer: scan end points within this range (m) are the local
#: planner's obstacles, thinned to one per :data:`OBSTACLE_CELL` m cell (ROS marks costmap cells).
OBSTACLE_RANGE = 1.3
OBSTACLE_CELL = 0.05


class _Localizer:
    """One robot's odometry, laser and AMCL (see :data:`SCAN_PERIOD` …). ``estimate`` (3,) the pose
    it believes; ``obstacles`` (Q, 2) the scan's end points in the map frame through that estimate."""

    def __init__(self, pose, rng, params: KLDParams, restaurant):
        self.rng = rng
        self.mcl = KLDSamplingMCL(params, rng=rng, restaurant=restaurant)
        self.mcl.initialize_pose(pose, (0.05, 0.05, 0.05))     # the robots start where they are told
        self.truth_prev = np.array(pose, dtype=float)
        self.odom = self.truth_prev.copy()          # odometry frame = map frame at t = 0
        self.odom_at_update = self.odom.copy()
        self.correction = compose_pose(self.mcl.estimate(), invert_pose(self.odom))
        self.estimate = compose_pose(self.correction, self.odom)
        self.scan = None
        self.next_scan = 0.0
        self.obstacles = np.empty((0, 2))
        self.updates = 0

    def sense(self, space, truth, group, t) -> None:
        """Read the odometry (the true motion since the last call, with :data:`ODOMETRY_ALPHA`
        noise), scan when one is due, update AMCL when moved enough, refresh the estimate."""
        self.odom = _motion(self.odom[None], self.truth_prev, truth, self._alpha, self.rng)[0]
        self.truth_prev = truth
        fresh = False
        if t >= self.next_scan - 1e-9:
            self.scan = lds_scan(space, truth, self.rng, max_range=self.mcl.params.max_range, group=group)
            self.next_scan = t + SCAN_PERIOD
            fresh = True
        d = self.odom - self.odom_at_update
        turned = abs(float(np.pi - np.mod(np.pi - d[2], 2 * np.pi)))
        if fresh and (np.hypot(d[0], d[1]) >= UPDATE_MIN_D or turned >= UPDATE_MIN_A):
            self.mcl.update(self.odom_at_update, self.odom, *self.scan)
            self.odom_at_update = self.odom.copy()
            self.correction = compose_pose(self.mcl.estimate(), invert_pose(self.odom))
            self.updates += 1
        self.estimate = compose_pose(self.correction, self.odom)
        if fresh:
            r, a = self.scan
            near = (r < OBSTACLE_RANGE) & (r < self.mcl.params.max_range)
            ang = self.estimate[2] + a[near]
            pts = self.estimate[:2] + r[near, None] * np.column_stack([np.cos(ang), np.sin(ang)])
            if len(pts):
                _, first = np.unique(np.floor(pts / OBSTACLE_CELL).astype(np.int64), axis=0, return_index=True)
                pts = pts[np.sort(first)]
            self.obstacles = pts

    _alpha = np.asarray(ODOMETRY_ALPHA, dtype=float)


class Event(NamedTuple):
    """What happened to a goal during a :meth:`Service.step`: ``name`` one of "accept" (a robot took
    it: PENDING → ACTIVE), "succeed", "abort" (with ``reason``), "cancel" (preempted or recalled);
    ``feedback`` {"robot": "R1", "pose": [x, y, θ] (m, rad; the robot's own estimate),
    "distance_left": m along its route, both legs} or None for a goal no robot held."""

    goal_id: str
    name: str
    feedback: dict | None
    reason: str


class Service:
    """The section V service, one control period at a time, for a caller that feeds it orders (the
    Boss node's HTTP service) or a fixed list (:func:`run_service`).

    ``restaurant`` (default :func:`load_restaurant`); ``seed`` seeds the sensors' and odometry's
    noise; ``localize``: each robot localises with its own AMCL and plans from that estimate (True)
    or drives on its true pose (False); ``planner`` "dwa" or "pursuit"; ``record`` keeps every
    period's true poses (for :class:`ServiceRun`; off for a long-running service).

    ``submit(goal_id, kind, point)`` queues an order (kinds: :data:`ORDER_KINDS`; ``point`` a task
    point's name, or "x,y" / (x, y) in m) or raises ``ValueError`` with the reason: an unknown kind
    or point, a duplicate id, a point outside the floor, inside an obstacle or unreachable.
    ``cancel(goal_id)`` preempts a running goal (its robot stops and returns to standby) or recalls a
    waiting one; False if the goal is unknown or finished. ``step(dt)`` advances the world by one
    control period and returns the :class:`Event` list of that period. Nothing a caller submits can
    stop the service: a goal that cannot be done is rejected at ``submit`` or aborted with a reason.
    """

    def __init__(self, restaurant=None, *, seed: int = 0, localize: bool = True, planner: str = "dwa",
                 record: bool = False):
        if planner not in ("dwa", "pursuit"):
            raise ValueError(f"planner must be 'dwa' or 'pursuit', got {planner!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        self.restaurant = rest = load_restaurant() if restaurant is None else restaurant
        self.planner, self.localize, self.record = planner, bool(localize), bool(record)
        self.rng = np.random.default_rng(seed)
        cfg = rest.data["robots"]
        self.radius, self.vmax, self.wmax = cfg["radius"], cfg["max_speed"], cfg["max_turn_rate"]
        self.names = list(cfg.get("names", [f"R{k + 1}" for k in range(len(cfg["start"]))]))
        self.service_time = rest.data["tasks"]["service_time"]
        self.space = rest.build_space()
        self.robots = [_Robot(self.space, p, self.radius, k) for k, p in enumerate(cfg["start"])]
        for r in self.robots:
            r.point = r.home = (r.pose[:2], rest.standby[1])   # each waits at its own spot by the star
        if self.localize:
            streams = np.random.SeedSequence(int(seed)).spawn(len(self.robots))
            for r, ss in zip(self.robots, streams):
                r.localizer = _Localizer(r.pose, np.random.default_rng(ss), TRACKING_PARAMS, rest)
        self.localization_error = []          # per moving period: |estimate − truth| (m) of each robot
        self.points = dict(rest.task_points)
        self.points["standby"] = rest.standby
        self.params = DWAParams() if planner == "dwa" else None
        self.time = 0.0
        self.waiting: list[Task] = []
        self.goals: dict = {}                 # goal id → Task
        self.records: dict = {}               # goal id → TaskRecord, once a robot took it
        self.status: dict = {}                # goal id → "pending" | "active" | "done"
        self._pending_events: list[Event] = []
        self._order = 0
        self.min_separation, self.collided = np.inf, False
        self.log_t, self.log_poses, self.log_estimates = [], [], []
        self.idle_step = False                # the last step found nothing to do
        self._lo = rest.walls.reshape(-1, 2).min(axis=0)
        self._hi = rest.walls.reshape(-1, 2).max(axis=0)

    # -- orders -----------------------------------------------------------------------------------
    def resolve_point(self, point) -> tuple:
        """(position (2,), circle index) of ``point``: a point's name, "x,y" or (x, y) (m). Raises
        ``ValueError`` naming what is wrong: unknown name, outside the floor, inside (or within the
        robot's radius + :data:`GOAL_CLEARANCE` of) an obstacle, or no straight way to a circle point."""
        if isinstance(point, str) and point in self.points:
            return self.points[point]
        xy = None
        if isinstance(point, str):
            parts = point.replace(" ", "").split(",")
            if len(parts) == 2:
                try:
                    xy = np.array([float(parts[0]), float(parts[1])])
                except ValueError:
                    xy = None
            if xy is None:
                raise ValueError(f"point: unknown point {point!r}: one of {', '.join(self.points)}, or 'x,y' in m")
        else:
            try:
                xy = as_float_array("point", point, (2,))
            except ValueError as e:
                raise ValueError(f"point: {e}") from None
        if not np.all(np.isfinite(xy)):
            raise ValueError(f"point: coordinates must be finite, got {point!r}")
        if not (np.all(xy > self._lo) and np.all(xy < self._hi)):
            raise ValueError(f"point: ({xy[0]:g}, {xy[1]:g}) is outside the floor "
                             f"[{self._lo[0]:g}, {self._hi[0]:g}] x [{self._lo[1]:g}, {self._hi[1]:g}] m")
        need = self.radius + GOAL_CLEARANCE
        if float(distance_to_segments(xy, self.restaurant.walls)) - 0.025 < need:
            raise ValueError(f"point: ({xy[0]:g}, {xy[1]:g}) is inside an obstacle "
                             f"(closer than {need:g} m to a wall)")
        via = self._via(xy)
        if via is None:
            raise ValueError(f"point: ({xy[0]:g}, {xy[1]:g}) is unreachable (no free way to the floor's graph)")
        return (xy, via)

    def _via(self, xy):
        """The nearest circle point the robot can drive to from ``xy`` in a straight line, or None."""
        cps = self.restaurant.circle_points
        for k in np.argsort(np.linalg.norm(cps - xy, axis=1)):
            if _line_clear(xy, cps[k], self.restaurant.walls, self.radius):
                return int(k)
        return None

    def make_task(self, goal_id: str, kind: str, point) -> Task:
        """The :class:`Task` of an order (see :data:`ORDER_KINDS`); ``ValueError`` as :meth:`submit`."""
        if not isinstance(goal_id, str) or not goal_id:
            raise ValueError(f"goal_id must be a non-empty string, got {goal_id!r}")
        if goal_id in self.goals:
            raise ValueError(f"goal_id {goal_id!r} is already taken")
        if kind not in ORDER_KINDS:
            raise ValueError(f"kind must be one of reception, meal, plate, got {kind!r}")
        long_kind, start, end = ORDER_KINDS[kind]
        name = point if isinstance(point, str) and point in self.points else f"goal:{goal_id}"
        if name == "standby":
            raise ValueError("point: the standby point is not a place to serve")
        self.resolve_point(point)
        start = start or name
        end = end or name
        if start == end:
            raise ValueError(f"point: a {long_kind} to {point!r} goes nowhere")
        return Task(goal_id, long_kind, start, end, self._order)

    def submit(self, goal_id: str, kind: str, point) -> None:
        """Queue an order; ``ValueError(reason)`` when it cannot be served (see the class)."""
        task = self.make_task(goal_id, kind, point)
        name = task.start if task.start.startswith("goal:") else task.end
        if name.startswith("goal:"):
            self.points[name] = self.resolve_point(point)
        self._enqueue(task)

    def _enqueue(self, task: Task) -> None:
        for p in (task.start, task.end):
            if p not in self.points:
                raise ValueError(f"point: unknown point {p!r}")
        if task.name in self.goals:
            raise ValueError(f"goal_id {task.name!r} is already taken")
        self._order += 1
        self.goals[task.name] = task
        self.status[task.name] = "pending"
        self.waiting.append(task)

    def cancel(self, goal_id) -> bool:
        """Recall a waiting goal or preempt a running one (its robot stops, then drives to standby);
        the "cancel" event comes with the next :meth:`step`. False if unknown or already finished."""
        st = self.status.get(goal_id)
        if st == "pending":
            task = self.goals[goal_id]
            self.waiting.remove(task)
            self.status[goal_id] = "done"
            self._pending_events.append(Event(goal_id, "cancel", None, "recalled before a robot took it"))
            return True
        if st == "active":
            r = self.robots[self.records[goal_id].robot]
            feedback = self.feedback(goal_id)
            self._release(r)
            self.status[goal_id] = "done"
            self._pending_events.append(Event(goal_id, "cancel", feedback, "preempted"))
            return True
        return False

    def _release(self, r) -> None:
        """The robot drops its task where it is and goes back to standby (a new auction may call it)."""
        here = r.believed[:2]
        r.velocity = np.zeros(2)
        r.control.velocity, r.control.angular_velocity = (0.0, 0.0), 0.0
        r.task, r.park, r.yield_until = None, None, -1.0
        via = self._via(here)
        r.point = (here, r.home[1] if via is None else via)
        r.state, r.route = "to standby", self._route(r.point, r.home)
        r.progress_mark = (self.time, here)

    def feedback(self, goal_id) -> dict | None:
        """{"robot", "pose", "distance_left"} of a running goal, else None."""
        if self.status.get(goal_id) != "active":
            return None
        r = self.robots[self.records[goal_id].robot]
        pose = r.believed
        left = 0.0
        if r.route is not None and r.state in ("to start", "to end"):
            s = project_onto_path(r.route, pose[:2])
            left = float(path_arclength(r.route)[-1] - s)
        if r.state in ("to start", "at start"):
            left += self._route(self.points[r.task.start], self.points[r.task.end], length=True)
        return {"robot": self.names[r.index], "pose": [float(v) for v in pose], "distance_left": left}

    @property
    def quiescent(self) -> bool:
        """No order waiting or running, every robot idle at its home spot."""
        return not self.waiting and all(r.state == "idle" and np.allclose(r.point[0], r.home[0])
                                        for r in self.robots)

    # -- the control period -------------------------------------------------------------------------
    def _route(self, a, b, length=False):
        a = self.points[a] if isinstance(a, str) else a
        b = self.points[b] if isinstance(b, str) else b
        pts, ln = route(self.restaurant, a, b)
        return ln if length else pts

    def step(self, dt: float = 0.1) -> list[Event]:
        """One control period of ``dt`` (s): auction, every robot's command, the physics. Returns
        the events of the period (including cancels requested since the last step)."""
        dt = positive("dt", dt)
        events, self._pending_events = self._pending_events, []
        t = self.time
        robots = self.robots
        free = [r.index for r in robots if r.state in ("idle", "to standby")]
        if self.waiting and free:
            for task, k, cost in auction(self.waiting, free, lambda k, task: self._route(robots[k].point,
                                                                                     task.start, length=True)):
                self.waiting.remove(task)
                r = robots[k]
                r.task, r.state = task, "to start"
                r.route = self._route(r.point, task.start)
                r.goal_mark = (t, np.inf)
                self.records[task.name] = TaskRecord(task, k, cost, t)
                self.status[task.name] = "active"
                events.append(Event(task.name, "accept", self.feedback(task.name), ""))
        for r in robots:
            if r.state == "idle" and not self.waiting and not np.allclose(r.point[0], r.home[0]):
                r.state, r.route = "to standby", self._route(r.point, r.home)
        if self.record:
            self.log_t.append(t)
            self.log_poses.append([r.pose for r in robots])
            self.log_estimates.append([r.believed for r in robots])
        pos = np.array([r.pose[:2] for r in robots])
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(robots)) * 1e9
        self.min_separation = min(self.min_separation, float(d.min()))
        self.idle_step = self.quiescent
        if self.idle_step:                    # nothing to do: no command, no physics
            self.time = t + dt
            return events
        if self.localize:
            for r in robots:
                truth = r.pose
                r.localizer.sense(self.space, truth, r.shape.filter.group, t)
            self.localization_error.append([float(np.hypot(*(r.believed[:2] - r.pose[:2]))) for r in robots])
        for r in robots:
            events += self._control(r, t, dt)
        self.space.step(dt)
        if not self.collided:
            self.collided = any(self.space.shape_query(r.shape) for r in robots)
        self.time = t + dt
        return events

    def _control(self, r, t, dt) -> list[Event]:
        """Robot ``r``'s command for this period (see the module docstring); its events."""
        robots, rest = self.robots, self.restaurant
        events = []
        v = w = 0.0
        if r.state in ("to start", "to end", "to standby"):
            pose = r.believed
            end = r.route[-1]
            if np.hypot(*(pose[:2] - end)) < ARRIVAL_TOLERANCE:
                if r.state == "to standby":
                    r.state, r.point = "idle", r.home
                else:
                    r.wait_until = t + self.service_time[r.task.kind]
                    r.state = "at start" if r.state == "to start" else "at end"
            elif self.planner == "dwa" and (t < r.yield_until or (r.state != "to standby"
                                                                  and _must_hold(r, end, robots))):
                r.progress_mark = (t, pose[:2])       # holding is not being blocked
                if r.task is not None:
                    r.goal_mark = (t, r.goal_mark[1])
                if r.park is None:
                    r.park = _park_point(r.route, pose[:2], rest.walls)
                if np.hypot(*(pose[:2] - r.park)) > 0.05:
                    hop = np.vstack([pose[:2], r.park])
                    v, w = self._dwa(r, pose, hop, r.park, dt)
            else:
                r.park = None
                goal = lookahead_goal(r.route, pose[:2], LOOKAHEAD)[0]
                if self.planner == "dwa":
                    t0, p0 = r.progress_mark
                    if t - t0 >= BLOCKED_TIME:
                        if np.hypot(*(pose[:2] - p0)) < BLOCKED_PROGRESS:
                            dist = np.array([np.hypot(*(o.believed[:2] - pose[:2])) if o is not r else np.inf
                                             for o in robots])
                            o = robots[int(np.argmin(dist))]
                            if dist.min() < 0.8 and o.park is not None and o.yield_until < t:
                                # it waits for a task point, parked on this robot's way (its pose was
                                # off when it parked): it moves aside of this robot's route instead
                                o.park = _park_point(r.route, o.believed[:2], rest.walls)
                            elif dist.min() < 0.8 and _rank(r) > _rank(o):
                                # face to face: the robot with the less urgent job gives way
                                r.yield_until, r.park = t + YIELD_TIME, _park_point(r.route, pose[:2], rest.walls)
                                r.replans += 1
                        r.progress_mark = (t, pose[:2])
                    v, w = self._dwa(r, pose, r.route, goal, dt)
                else:
                    v, w = pursuit_command(pose, goal, self.vmax, self.wmax)
                if r.task is not None:
                    events += self._check_patience(r, t)
        elif r.state in ("at start", "at end") and t >= r.wait_until:
            task = r.task
            if r.state == "at start":
                r.point = self.points[task.start]
                r.state, r.route = "to end", self._route(r.point, task.end)
                r.goal_mark = (t, np.inf)
            else:
                r.point = self.points[task.end]
                self.records[task.name].finished = t
                self.status[task.name] = "done"
                events.append(Event(task.name, "succeed", self.feedback_of(r), ""))
                r.state, r.task = "idle", None
        r.velocity = np.array([v, w])
        th = r.body.angle
        r.control.velocity = (v * np.cos(th), v * np.sin(th))
        r.control.angular_velocity = w
        return events

    def _dwa(self, r, pose, path, goal, dt):
        """DWA from the pose the robot believes: with AMCL, among the obstacles of its own scan (walls
        and other robots alike, as points on their surfaces); else among the map's walls and the
        other robots' discs."""
        if r.localizer is not None:
            return dwa_command(pose, r.velocity, path, goal, None, r.localizer.obstacles, self.params, dt,
                               others_radius=0.0)
        others = np.array([o.pose[:2] for o in self.robots if o is not r])
        return dwa_command(pose, r.velocity, path, goal, self.restaurant.walls, others, self.params, dt)

    def feedback_of(self, r) -> dict:
        pose = r.believed
        return {"robot": self.names[r.index], "pose": [float(x) for x in pose], "distance_left": 0.0}

    def _check_patience(self, r, t) -> list[Event]:
        """Abort the robot's goal if it has not come :data:`PROGRESS_STEP` closer in :data:`PATIENCE` s."""
        fb = self.feedback(r.task.name)
        t0, best = r.goal_mark
        if fb["distance_left"] < best - PROGRESS_STEP:
            r.goal_mark = (t, fb["distance_left"])
            return []
        if t - t0 < PATIENCE:
            return []
        name = r.task.name
        self.status[name] = "done"
        self._release(r)
        return [Event(name, "abort", fb, f"no progress for {PATIENCE:g} s "
                                         f"({fb['distance_left']:.2f} m left): the robot is stuck")]


def run_service(planner: str = "dwa", max_time: float = 600.0, tasks=None, dt: float = 0.1, *,
                localize: bool = True, seed: int = 0) -> ServiceRun:
    """Serve ``tasks`` (default :func:`table4_tasks`, all known at t = 0) with the three robots: a
    loop of :meth:`Service.step` until every task is done and every robot home, or ``max_time`` (s).
    ``localize`` (default True): every robot localises with its own AMCL and plans from its estimate
    (see :class:`Service`); False: the robots drive on their true poses (the run before AMCL was in
    the loop: the same trajectories, bit for bit). ``extra`` holds the events, the
    :class:`Service`, ``localization_error`` (periods, robots) m and ``estimates`` (K, robots, 3)."""
    if planner not in ("dwa", "pursuit"):
        raise ValueError(f"planner must be 'dwa' or 'pursuit', got {planner!r}")
    dt = positive("dt", dt)
    steps = int(round(positive("max_time", max_time) / dt))
    rest = load_restaurant()
    sim = Service(rest, seed=seed, localize=localize, planner=planner, record=True)
    for task in (tasks if tasks is not None else table4_tasks(rest)):
        sim._enqueue(task)
    events = []
    for step in range(steps + 1):
        sim.time = step * dt
        events += sim.step(dt)
        if sim.idle_step:
            break
    records = [sim.records[k] for k in sim.records]
    return ServiceRun(np.array(sim.log_t), np.array(sim.log_poses), records, sim.min_separation, sim.collided,
                      planner, {"unserved": [t.name for t in sim.waiting], "replans": [r.replans for r in sim.robots],
                                "events": events, "service": sim,
                                "localization_error": np.array(sim.localization_error).reshape(-1, len(sim.robots)),
                                "estimates": np.array(sim.log_estimates)})


def _line_clear(a, b, walls, radius) -> bool:
    """Does a disc of ``radius`` (m) sweep from ``a`` to ``b`` (2,) without touching a wall?"""
    n = max(2, int(np.ceil(np.hypot(*(b - a)) / 0.05)) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return bool(distance_to_segments(pts, walls).min() - 0.025 > radius)

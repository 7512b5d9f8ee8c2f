"""Section V: three robots serve six tasks (Table IV, Figs. 9-10) in pymunk.

At t = 0 the Boss node holds two receptions, two meal deliveries and two plate retrievals
(``models/restaurant_world.json``, key ``tasks``). Each control period T = 0.1 s:

1. the Boss node auctions the waiting tasks to the idle robots (:func:`~course_pkg.restaurant.
   allocation.auction`; a bid is the length of the robot's Dijkstra route to the task's first
   point);
2. every busy robot follows its route — task point → circle points → task point, Fig. 8 — with the
   local planner (``planner``: "dwa", the paper's, Table III, with the other robots as obstacles; or
   "pursuit", plain heading control that ignores them, for contrast). With DWA, a task point serves
   one robot at a time (the next waits :data:`HOLD_DISTANCE` short of it), and a robot stuck behind
   another replans its route around it (``dwa.detour_path``);
3. at each end of a task it stops for the task's service time (greeting, loading, unloading);
4. a robot with nothing left to do drives to the standby point (the star of Fig. 8e).

A task's processing time is the time from t = 0 to the moment it is finished (Table IV: the times
grow for the tasks served second). The bodies are pymunk discs of a Turtlebot3 Burger's size
driven at (v, ω) through the shared driven-body recipe, so walls and other robots stop them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pymunk

from course_pkg.planar import add_driven_body, wrap_angle
from course_pkg.restaurant.allocation import Task, auction
from course_pkg.restaurant.dwa import DWAParams, detour_path, distance_to_segments, dwa_command, lookahead_goal
from course_pkg.restaurant.graph import route
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import positive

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


def run_service(planner: str = "dwa", max_time: float = 600.0, tasks=None,
                dt: float = 0.1) -> ServiceRun:
    """Serve ``tasks`` (default :func:`table4_tasks`) with the three robots; see the module docstring."""
    if planner not in ("dwa", "pursuit"):
        raise ValueError(f"planner must be 'dwa' or 'pursuit', got {planner!r}")
    dt = positive("dt", dt)
    rest = load_restaurant()
    cfg = rest.data["robots"]
    radius, vmax, wmax = cfg["radius"], cfg["max_speed"], cfg["max_turn_rate"]
    service = rest.data["tasks"]["service_time"]
    space = rest.build_space()
    robots = [_Robot(space, p, radius, k) for k, p in enumerate(cfg["start"])]
    for r in robots:
        r.point = r.home = (r.pose[:2], rest.standby[1])     # each waits at its own spot by the star
    waiting = list(tasks if tasks is not None else table4_tasks(rest))
    records = {}
    if planner == "dwa":
        params = DWAParams()
    steps = int(round(positive("max_time", max_time) / dt))
    ts, poses = [], []
    min_sep, collided = np.inf, False

    def bid(k, task):
        return route(rest, robots[k].point, task.start)[1]

    for step in range(steps + 1):
        t = step * dt
        free = [r.index for r in robots if r.state in ("idle", "to standby")]
        if waiting and free:
            for task, k, cost in auction(waiting, free, bid):
                waiting.remove(task)
                r = robots[k]
                r.task, r.state = task, "to start"
                r.route = route(rest, r.point, task.start)[0]
                records[task.name] = TaskRecord(task, k, cost, t)
        for r in robots:
            if r.state == "idle" and not waiting and not np.allclose(r.point[0], r.home[0]):
                r.state, r.route = "to standby", route(rest, r.point, r.home)[0]
        ts.append(t)
        poses.append([r.pose for r in robots])
        pos = np.array([r.pose[:2] for r in robots])
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(robots)) * 1e9
        min_sep = min(min_sep, float(d.min()))
        if not waiting and all(r.state == "idle" and np.allclose(r.point[0], r.home[0]) for r in robots):
            break
        for r in robots:
            v = w = 0.0
            if r.state in ("to start", "to end", "to standby"):
                pose = r.pose
                end = r.route[-1]
                if np.hypot(*(pose[:2] - end)) < ARRIVAL_TOLERANCE:
                    if r.state == "to standby":
                        r.state, r.point = "idle", r.home
                    else:
                        r.wait_until = t + service[r.task.kind]
                        r.state = "at start" if r.state == "to start" else "at end"
                elif planner == "dwa" and (t < r.yield_until or (r.state != "to standby" and _must_hold(r, end, robots))):
                    r.progress_mark = (t, pose[:2])       # holding is not being blocked
                    if r.park is None:
                        r.park = _park_point(r.route, pose[:2], rest.walls)
                    if np.hypot(*(pose[:2] - r.park)) > 0.05:
                        others = np.array([o.pose[:2] for o in robots if o is not r])
                        hop = np.vstack([pose[:2], r.park])
                        v, w = dwa_command(pose, r.velocity, hop, r.park, rest.walls, others, params, dt)
                else:
                    r.park = None
                    goal = lookahead_goal(r.route, pose[:2], LOOKAHEAD)[0]
                    if planner == "dwa":
                        others = np.array([o.pose[:2] for o in robots if o is not r])
                        t0, p0 = r.progress_mark
                        if t - t0 >= BLOCKED_TIME:
                            if np.hypot(*(pose[:2] - p0)) < BLOCKED_PROGRESS:
                                dist = np.array([np.hypot(*(o.pose[:2] - pose[:2])) if o is not r else np.inf
                                                 for o in robots])
                                o = robots[int(np.argmin(dist))]
                                if dist.min() < 0.8 and _rank(r) > _rank(o):
                                    # face to face: the robot with the less urgent job gives way
                                    r.yield_until, r.park = t + YIELD_TIME, _park_point(r.route, pose[:2], rest.walls)
                                    r.replans += 1
                            r.progress_mark = (t, pose[:2])
                        v, w = dwa_command(pose, r.velocity, r.route, goal, rest.walls, others, params, dt)
                    else:
                        v, w = pursuit_command(pose, goal, vmax, wmax)
            elif r.state in ("at start", "at end") and t >= r.wait_until:
                task = r.task
                if r.state == "at start":
                    r.point = rest.task_points[task.start]
                    r.state, r.route = "to end", route(rest, r.point, task.end)[0]
                else:
                    r.point = rest.task_points[task.end]
                    records[task.name].finished = t
                    r.state, r.task = "idle", None
            r.velocity = np.array([v, w])
            th = r.body.angle
            r.control.velocity = (v * np.cos(th), v * np.sin(th))
            r.control.angular_velocity = w
        space.step(dt)
        if not collided:
            collided = any(space.shape_query(r.shape) for r in robots)
    return ServiceRun(np.array(ts), np.array(poses), [records[k] for k in records], min_sep, collided, planner,
                      {"unserved": [t.name for t in waiting], "replans": [r.replans for r in robots]})

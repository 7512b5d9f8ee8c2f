"""One robot's trip across the floor with a given local planner in the loop: the navigation loop
of section IV.1 (the global route from Dijkstra, the local planner every control period) in pymunk,
for the chapter's simulator exercise (``restaurant.dwa_command``).

Every control period T = 0.1 s (:data:`CONTROL_PERIOD`):

1. the robot's pose [x, y, θ] (m, rad; the true pose, no AMCL here, so the run is deterministic) gives
   the local goal, the point :data:`LOOKAHEAD` m along the route beyond the robot's projection onto it
   (progress never runs backwards), as :class:`~course_pkg.restaurant.simulation.Service` does;
2. the planner ``step(pose, velocity, path, goal, walls)`` returns the command (v, ω) (m/s, rad/s):
   ``velocity`` the command of the last period, ``path`` the whole route (P, 2), ``walls`` (S, 2, 2)
   the floor's walls and the outlines of the stools standing on it (segments of half thickness
   0.025 m), i.e. the map plus what the robot's laser sees;
3. the robot's base clips the command to its limits (|v| ≤ 0.22 m/s, |ω| ≤ 2.84 rad/s) and drives the
   pymunk disc at it for one period (the driven-body recipe of :mod:`course_pkg.planar`, so a wall or
   an obstacle stops the robot: a collision is physical, not only counted).

The trip ends when the robot's centre is within :data:`ARRIVAL_TOLERANCE` m of the route's end, or at
``max_time``. Units: m, rad, s.
"""

from __future__ import annotations

import numpy as np
import pymunk

from course_pkg.geometry import distance_to_segments
from course_pkg.planar import add_driven_body, wrap_angle
from course_pkg.restaurant.graph import route
from course_pkg.restaurant.path import detour_path, lookahead_goal, project_onto_path
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import as_float, as_float_array, positive

#: The control period (s): move_base's controller_frequency 10 Hz.
CONTROL_PERIOD = 0.1
#: pymunk steps per control period (the drive's direction follows the heading within the period, so
#: the body moves on the unicycle's arc to within a millimetre over the period).
PHYSICS_SUBSTEPS = 10
#: Look-ahead (m) of the local goal along the route (the service's, :data:`simulation.LOOKAHEAD`).
LOOKAHEAD = 0.6
#: Arrival: the robot's centre within this distance (m) of the route's end (follow_path's goal tolerance).
ARRIVAL_TOLERANCE = 0.1
#: move_base's replanning: a robot that has come less than :data:`BLOCKED_PROGRESS` m in
#: :data:`BLOCKED_TIME` s is stuck (DWA stops in front of an obstacle on its path: stepping off the path
#: costs more than the progress it buys, see :mod:`~course_pkg.restaurant.dwa`), and the global planner
#: replans the route around the stools it now holds in its costmap (:func:`~course_pkg.restaurant.path.
#: detour_path`, passing :data:`PASS_CLEARANCE` m beyond contact), as the service does for robots.
BLOCKED_PROGRESS = 0.05
BLOCKED_TIME = 3.0
PASS_CLEARANCE = 0.25
#: Half thickness (m) of the walls and of the obstacles' sides (as ``Restaurant.build_space``).
WALL_RADIUS = 0.025


#: The outline of a round stool: a regular octagon of this many sides (its sides are wall segments).
STOOL_SIDES = 8


def stool_segments(stools) -> np.ndarray:
    """The outlines (8B, 2, 2) of round stools ``stools`` (B, 3) [x, y, radius] (m): each a regular
    octagon of circumradius ``radius − WALL_RADIUS`` whose sides are segments of half thickness
    :data:`WALL_RADIUS`, so its outer edge reaches ``radius`` at the corners (a stool left in the aisle,
    as the laser and the costmap see it)."""
    b = as_float_array("stools", stools)
    b = np.empty((0, 3)) if b.size == 0 else as_float_array("stools", b, (None, 3))
    if np.any(b[:, 2] <= WALL_RADIUS):
        raise ValueError(f"stools must have a radius above {WALL_RADIUS} m")
    a = (np.arange(STOOL_SIDES) + 0.5) * 2 * np.pi / STOOL_SIDES
    unit = np.column_stack([np.cos(a), np.sin(a)])
    out = [np.stack([c + (r - WALL_RADIUS) * unit, c + (r - WALL_RADIUS) * np.roll(unit, -1, axis=0)], axis=1)
           for c, r in zip(b[:, :2], b[:, 2])]
    return np.concatenate(out) if out else np.empty((0, 2, 2))


def inside_turn(start: str, goal: str, vertex: int, distance: float) -> np.ndarray:
    """The point (2,) ``distance`` m from the ``vertex``-th waypoint of the route from ``start`` to
    ``goal`` along the bisector on the inside of the turn there (where a robot that cuts the corner
    passes): where the exercise's scenarios put a stool."""
    pts, _ = route(load_restaurant(), start, goal)
    if not 0 < vertex < len(pts) - 1:
        raise ValueError(f"vertex must be an inner waypoint, 1 to {len(pts) - 2}, got {vertex}")
    u = pts[vertex] - pts[vertex - 1]
    w = pts[vertex + 1] - pts[vertex]
    bis = w / np.linalg.norm(w) - u / np.linalg.norm(u)
    if np.linalg.norm(bis) < 1e-9:
        raise ValueError(f"the route runs straight through waypoint {vertex}: no inside of a turn")
    return pts[vertex] + positive("distance", distance) * bis / np.linalg.norm(bis)


def _replan(rest, path, stools, robot_radius) -> np.ndarray:
    """``path`` (P, 2) rerouted around each stool in turn (see :data:`BLOCKED_TIME`)."""
    for x, y, r in stools:
        path = detour_path(path, [[x, y]], r, robot_radius, PASS_CLEARANCE, rest.walls, WALL_RADIUS)
    return path


def _command(value) -> np.ndarray:
    try:
        c = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"step returned {value!r}: expected the command (v, ω), two finite numbers") from None
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"step returned {value!r} (shape {c.shape}): expected the command (v, ω), two finite numbers")
    return c


def run_delivery(step, start: str, goal: str, heading: float, stools=(), max_time: float = 90.0) -> dict:
    """Drive one robot from the floor point ``start`` to ``goal`` (names: "table 1", "kitchen", …,
    "standby") along its Dijkstra route (:func:`~course_pkg.restaurant.graph.route`), ``step`` the
    local planner in the loop (see the module docstring); ``heading`` (rad) the robot's start heading;
    ``stools`` (B, 3) round stools [x, y, radius] (m) standing on the floor (:func:`stool_segments`).

    Returns ``final_error_m`` (distance of the centre to the route's end at the end of the run, m),
    ``collisions`` (control periods in which the robot touched a wall or an obstacle), ``time_s``
    (time of arrival, s; ``max_time`` if it never arrived), ``min_clearance_m`` (the smallest gap
    between the robot and any wall or obstacle over the run, m; negative: overlap), ``route_m`` (the
    route's length) and ``trace``: ``t`` (K,), ``pose`` (K, 3), ``command`` (K, 2) (the command held
    from t[k − 1] to t[k]; ``command[0]`` zero), ``route`` (P, 2), ``walls`` (S, 2, 2).
    """
    if not callable(step):
        raise ValueError(f"step must be a function, got {type(step).__name__}")
    rest = load_restaurant()
    path, length = route(rest, start, goal)
    heading = as_float("heading", heading)
    max_time = positive("max_time", max_time)
    walls = np.concatenate([rest.walls, stool_segments(stools)])
    stools_arr = as_float_array("stools", stools).reshape(-1, 3)
    robots = rest.data["robots"]
    radius, v_max, w_max = robots["radius"], robots["max_speed"], robots["max_turn_rate"]

    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    for a, b in walls:
        seg = pymunk.Segment(space.static_body, tuple(a), tuple(b), WALL_RADIUS)
        seg.friction, seg.elasticity = 0.5, 0.0
        space.add(seg)
    body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, radius))
    body.position = (float(path[0, 0]), float(path[0, 1]))
    body.angle = heading
    shape = pymunk.Circle(body, radius)
    shape.friction = 0.5
    control = add_driven_body(space, body, shape, 30.0, 3.0)

    def pose_now():
        return np.array([body.position.x, body.position.y, float(wrap_angle(body.angle))])

    dt = CONTROL_PERIOD
    end = path[-1]
    pose, command = pose_now(), np.zeros(2)
    poses, commands, paths = [pose], [command], [path]
    s, collisions, t_reach = 0.0, 0, np.nan
    mark_t, mark_xy, replans = 0.0, pose[:2], 0
    for k in range(int(np.ceil(max_time / dt - 1e-9)) + 1):
        t = k * dt
        if np.hypot(*(pose[:2] - end)) <= ARRIVAL_TOLERANCE:
            t_reach = t
            break
        if k * dt >= max_time - 1e-9:
            break
        if t - mark_t >= BLOCKED_TIME - 1e-9:             # move_base: the local planner is stuck, replan
            if np.hypot(*(pose[:2] - mark_xy)) < BLOCKED_PROGRESS and len(stools_arr):
                path = _replan(rest, paths[0], stools_arr, radius)
                s, replans = project_onto_path(path, pose[:2]), replans + 1
                paths.append(path)
            mark_t, mark_xy = t, pose[:2]
        local_goal, s = lookahead_goal(path, pose[:2], LOOKAHEAD, s)
        command = _command(step(pose.copy(), command.copy(), path.copy(), local_goal, walls.copy()))
        command = np.clip(command, [-v_max, -w_max], [v_max, w_max])     # the base's limits
        touched = False
        for _ in range(PHYSICS_SUBSTEPS):            # the wheels push along the heading as it turns
            th = body.angle
            control.velocity = (command[0] * np.cos(th), command[0] * np.sin(th))
            control.angular_velocity = command[1]
            space.step(dt / PHYSICS_SUBSTEPS)
            touched = touched or bool(space.shape_query(shape))
        collisions += touched
        pose = pose_now()
        poses.append(pose)
        commands.append(command)
    pose_arr = np.array(poses)
    gap = distance_to_segments(pose_arr[:, :2], walls) - WALL_RADIUS - radius
    return {"final_error_m": float(np.hypot(*(pose[:2] - end))),
            "collisions": float(collisions),
            "time_s": float(max_time if np.isnan(t_reach) else t_reach),
            "min_clearance_m": float(gap.min()),
            "route_m": float(length),
            "replans": float(replans),
            "trace": {"t": np.arange(len(pose_arr)) * dt, "pose": pose_arr, "command": np.array(commands),
                      "route": paths[0], "path": path, "walls": walls}}

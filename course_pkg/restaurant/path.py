"""The path geometry the restaurant's local planner works with (split from :mod:`dwa`): the
global path as a polyline (arc length, points along it, projection, the look-ahead goal), the
clearance of a robot disc to walls (segments) and other robots (discs), and the detour around a
robot standing on the path (ROS's global replanning). Units: m, rad.
"""

from __future__ import annotations

import numpy as np

from course_pkg.geometry import squared_distance_to_segments as _seg_dist2
from course_pkg.planar import wrap_angle
from course_pkg.validation import as_float, as_float_array, non_negative, positive


# ---------------------------------------------------------------------------------------------
# geometry


def _segments(name: str, value) -> np.ndarray:
    """``value`` as (S, 2, 2) segments; None or an empty array → none."""
    if value is None:
        return np.empty((0, 2, 2))
    arr = as_float_array(name, value)
    return np.empty((0, 2, 2)) if arr.size == 0 else as_float_array(name, arr, (None, 2, 2))


def _discs(name: str, value) -> np.ndarray:
    """``value`` as (R, 2) centres; None or an empty array → none."""
    if value is None:
        return np.empty((0, 2))
    arr = as_float_array(name, value)
    return np.empty((0, 2)) if arr.size == 0 else as_float_array(name, arr, (None, 2))


def _disc_dist(p: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Distance (N,) of each point p (N, 2) to the nearest of centres (R, 2), R ≥ 1; no checks."""
    dx = np.ascontiguousarray(p[:, 0]) - centres[:, 0, None]
    dy = np.ascontiguousarray(p[:, 1]) - centres[:, 1, None]
    dx *= dx
    dy *= dy
    dx += dy
    return np.sqrt(dx.min(axis=0))


def _polyline_segments(path: np.ndarray) -> np.ndarray:
    if len(path) == 1:
        return np.stack([path, path], axis=1)
    return np.stack([path[:-1], path[1:]], axis=1)


def _clearance(p: np.ndarray, walls: np.ndarray, others: np.ndarray, others_radius: float,
               robot_radius: float, wall_radius: float) -> np.ndarray:
    """Clearance (N,) of robot discs centred at p (N, 2); +inf with no obstacles; no checks."""
    c = np.full(len(p), np.inf)
    if len(walls):
        c = np.sqrt(_seg_dist2(p, walls)) - wall_radius
    if len(others):
        c = np.minimum(c, _disc_dist(p, others) - others_radius)
    return c - robot_radius


def clearance(points, walls=None, others=None, others_radius: float = 0.105, robot_radius: float = 0.105,
              wall_radius: float = 0.025) -> np.ndarray:
    """Clearance δ (m) of a robot disc of radius ``robot_radius`` centred at each of ``points``
    (..., 2): the distance from its surface to the nearest wall surface (segments ``walls``
    (S, 2, 2) of half thickness ``wall_radius``) or other robot's disc (centres ``others`` (R, 2),
    radius ``others_radius``): δ = min(d_wall − wall_radius, d_robot − others_radius) − robot_radius.
    Negative means overlap; +inf with no obstacles. Returns shape (...)."""
    p = as_float_array("points", points)
    if p.ndim < 1 or p.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), got shape {p.shape}")
    w = _segments("walls", walls)
    o = _discs("others", others)
    ro = non_negative("others_radius", others_radius)
    rr = non_negative("robot_radius", robot_radius)
    wr = non_negative("wall_radius", wall_radius)
    return _clearance(p.reshape(-1, 2), w, o, ro, rr, wr).reshape(p.shape[:-1])


# ---------------------------------------------------------------------------------------------
# the path


def path_arclength(path) -> np.ndarray:
    """Cumulative arc length s (P,) (m) of the polyline ``path`` (P, 2), s[0] = 0."""
    p = as_float_array("path", path, (None, 2))
    if len(p) == 0:
        raise ValueError("path must hold at least one point")
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])


def path_point(path, s) -> np.ndarray:
    """The point(s) at arc length ``s`` (m; scalar or (M,), clipped to [0, length]) along ``path``
    (P, 2); shape (2,) or (M, 2)."""
    p = as_float_array("path", path, (None, 2))
    cum = path_arclength(p)
    s = np.clip(as_float_array("s", s), 0.0, cum[-1])
    if len(p) == 1:
        return np.broadcast_to(p[0], s.shape + (2,)).copy()
    return np.stack([np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])], axis=-1)


def project_onto_path(path, point, s_min: float = 0.0) -> float:
    """Arc length s (m) of the point of ``path`` (P, 2) nearest to ``point`` (2,), among the part
    with s ≥ ``s_min`` (so a follower's progress never runs backwards)."""
    p = as_float_array("path", path, (None, 2))
    q = as_float_array("point", point, (2,))
    s_min = as_float("s_min", s_min)
    cum = path_arclength(p)
    if len(p) == 1:
        return 0.0
    seg = _polyline_segments(p)
    a, ab = seg[:, 0], seg[:, 1] - seg[:, 0]
    len2 = (ab * ab).sum(1)
    t = np.clip(np.divide(((q - a) * ab).sum(1), len2, out=np.zeros_like(len2), where=len2 > 0), 0.0, 1.0)
    s = np.maximum(cum[:-1] + t * np.sqrt(len2), s_min)
    s = np.minimum(s, cum[-1])
    pts = path_point(p, s)
    return float(s[np.argmin(((pts - q) ** 2).sum(1))])


def detour_path(path, others, others_radius: float = 0.105, robot_radius: float = 0.105,
                pass_clearance: float = 0.25, walls=None, wall_radius: float = 0.025,
                resolution: float = 0.05) -> np.ndarray:
    """The global replanning step ROS's move_base does when another robot stands on the path: the
    stretch of ``path`` (P, 2) that passes within R = others_radius + robot_radius + pass_clearance
    of a robot centre ``others`` (R, 2) is replaced by the arc of the circle of radius R around it,
    on the side the path already leans to, or the other side if that arc comes within
    ``robot_radius`` of a wall (``walls`` (S, 2, 2), half thickness ``wall_radius``). The path is
    first resampled every ``resolution`` m (ROS plans on its costmap grid). Returns (Q, 2); the path
    unchanged (resampled) where no robot is near it. Overlapping robots are not merged."""
    p = as_float_array("path", path, (None, 2))
    o = _discs("others", others)
    ro = non_negative("others_radius", others_radius)
    rr = positive("robot_radius", robot_radius)
    pc = non_negative("pass_clearance", pass_clearance)
    w = _segments("walls", walls)
    wr = non_negative("wall_radius", wall_radius)
    h = positive("resolution", resolution)
    cum = path_arclength(p)
    n = max(2, int(np.ceil(cum[-1] / h)) + 1)
    pts = path_point(p, np.linspace(0.0, cum[-1], n))
    big_r = ro + rr + pc
    for c in o:
        d = np.linalg.norm(pts - c, axis=1)
        inside = np.flatnonzero(d < big_r)
        if len(inside) == 0:
            continue
        i0, i1 = inside[0], inside[-1]
        if i0 == 0 or i1 == len(pts) - 1:
            continue  # the path starts or ends inside: nothing to go around
        a0 = np.arctan2(*(pts[i0 - 1] - c)[::-1])
        a1 = np.arctan2(*(pts[i1 + 1] - c)[::-1])
        mid = pts[(i0 + i1) // 2] - c
        sweep = wrap_angle(a1 - a0)
        # the side the path leans to: the arc that passes on the same side as the path's middle
        cross = np.cos(a0) * mid[1] - np.sin(a0) * mid[0]
        sides = [sweep, sweep - 2 * np.pi * np.sign(sweep)] if sweep != 0 else [np.pi, -np.pi]
        if (cross > 0) != (sides[0] > 0):
            sides = sides[::-1]
        best = None
        for sw in sides:
            k = max(3, int(np.ceil(abs(sw) * big_r / h)))
            ang = a0 + np.linspace(0.0, sw, k)
            arc = c + big_r * np.column_stack([np.cos(ang), np.sin(ang)])
            if best is None:
                best = arc
            if len(w) == 0 or (_clearance(arc, w, np.empty((0, 2)), 0.0, rr, wr) > 0).all():
                best = arc
                break
        pts = np.vstack([pts[:i0], best, pts[i1 + 1:]])
    return pts


def lookahead_goal(path, position, lookahead: float, s_min: float = 0.0):
    """The local goal: the point of ``path`` (P, 2) ``lookahead`` m beyond the projection of
    ``position`` (2,) (s ≥ ``s_min``), clipped to the path's end. Returns (goal (2,), s_projection)."""
    la = non_negative("lookahead", lookahead)
    s = project_onto_path(path, position, s_min)
    return path_point(path, s + la), s

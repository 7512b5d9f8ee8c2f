"""Shared pieces of the planar (pymunk) chapters: a floor of wall segments, a robot body that its
wheels drive but walls can stop, range sensors by ray casts, and angle wrapping.

Used by ``localization`` (tri-omni robot, laser scanner) and ``fuzzy`` (differential drive,
ultrasonic and infrared rangers). Units: metres, radians, seconds.
"""

from __future__ import annotations

import numpy as np
import pymunk

from course_pkg.validation import as_float_array, positive

#: Collision group of the robot: shapes (and ray casts) in this group ignore each other.
ROBOT_GROUP = 1


def wrap_angle(a):
    """Angle(s) wrapped to (-π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)


def static_space(segments, friction: float = 0.5, radius: float = 0.0) -> pymunk.Space:
    """A pymunk ``Space`` with no gravity (the floor is the plane) and every segment (S, 2, 2) of
    ``segments`` (m) as static geometry, ``radius`` (m) thick on each side (a thin wall can be
    pushed through by a strong enough drive)."""
    seg = as_float_array("segments", segments, (None, 2, 2))
    if not radius >= 0:
        raise ValueError(f"radius must be non-negative, got {radius}")
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    for a, b in seg:
        shape = pymunk.Segment(space.static_body, tuple(a), tuple(b), float(radius))
        shape.friction, shape.elasticity = friction, 0.0
        space.add(shape)
    return space


def cast_rays(space: pymunk.Space, origin, angles, max_range: float, group: int = ROBOT_GROUP) -> np.ndarray:
    """Distance (m, shape (K,)) to the first shape along each ray from ``origin`` (2,) in the world
    directions ``angles`` (K,) (rad), ignoring the robot's own collision ``group`` (shapes of other
    groups, e.g. other robots, are seen); ``max_range`` where a ray hits nothing within it."""
    x, y = as_float_array("origin", origin, (2,))
    a = as_float_array("angles", angles, (None,))
    r = positive("max_range", max_range)
    filt = pymunk.ShapeFilter(group=int(group))
    ends = np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])
    out = np.full(len(a), r)
    query = space.segment_query_first
    start = (x, y)
    for i, end in enumerate(ends.tolist()):
        hit = query(start, end, 0.0, filt)
        if hit is not None:
            out[i] = hit.alpha * r
    return out


def add_driven_body(space: pymunk.Space, body: pymunk.Body, shape: pymunk.Shape, max_force: float,
                    max_torque: float) -> pymunk.Body:
    """Add ``body`` and ``shape`` to ``space`` behind a kinematic "control body" and return it.

    pymunk's top-down-drive recipe: a pivot and a gear joint of finite force make ``body`` follow
    the velocity and spin given to the control body, while walls can still stop it (setting the
    body's own velocity would push it through them). ``max_force`` (N), ``max_torque`` (N m).
    """
    shape.filter = pymunk.ShapeFilter(group=ROBOT_GROUP)
    control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    control.position = body.position
    control.angle = body.angle
    pivot = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
    pivot.max_bias, pivot.max_force = 0.0, positive("max_force", max_force)
    gear = pymunk.GearJoint(control, body, 0.0, 1.0)
    gear.max_bias, gear.max_force = 0.0, positive("max_torque", max_torque)
    space.add(body, shape, control, pivot, gear)
    return control

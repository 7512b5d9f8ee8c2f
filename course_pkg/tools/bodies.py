"""A pymunk body under a constant force: the stepping loop of the pymunk page, as a function."""

from __future__ import annotations

import numpy as np

from course_pkg.validation import as_float_array, positive


def pymunk_constant_force_motion(mass, position, velocity, force, gravity, dt, n_steps):
    """Position and velocity of a pymunk body after ``n_steps`` steps of ``dt`` under a constant force.

    A ``pymunk.Space`` with ``gravity`` (m/s², shape (2,)) holds one dynamic circle body of ``mass``
    (kg) that starts at ``position`` (m, shape (2,)) with ``velocity`` (m/s, shape (2,)); ``force``
    (N, shape (2,), world frame) acts on its centre of mass during every step (pymunk clears a body's
    force after each step, so it is applied again before each one). ``dt`` (s) > 0, ``n_steps`` an
    integer >= 0. Chipmunk moves the position with the velocity *before* updating the velocity, so
    with :math:`a = g + F/m`

    .. math:: v_n = v_0 + n\\,a\\,\\Delta t,\\qquad x_n = x_0 + n\\,v_0\\,\\Delta t + \\tfrac{n(n-1)}{2}\\,a\\,\\Delta t^2.

    Returns ``(position, velocity)``, two arrays of shape (2,) (m, m/s).
    """
    import pymunk

    m = positive("mass", mass)
    x0 = as_float_array("position", position, (2,))
    v0 = as_float_array("velocity", velocity, (2,))
    f = as_float_array("force", force, (2,))
    g = as_float_array("gravity", gravity, (2,))
    h = positive("dt", dt)
    if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
        raise ValueError(f"n_steps must be an integer >= 0, got {n_steps!r}")
    space = pymunk.Space()
    space.gravity = tuple(g)
    body = pymunk.Body(m, pymunk.moment_for_circle(m, 0.0, 0.1))
    body.position, body.velocity = tuple(x0), tuple(v0)
    space.add(body, pymunk.Circle(body, 0.1))
    for _ in range(int(n_steps)):
        body.force = tuple(f)
        space.step(h)
    return np.array(body.position), np.array(body.velocity)

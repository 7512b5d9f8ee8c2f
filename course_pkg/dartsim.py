"""DART (dartpy) helpers shared by the arm chapters: loading the course's URDFs, making a world."""

from __future__ import annotations

import numpy as np

from course_pkg.paths import model_path
from course_pkg.validation import as_float_array, positive


def load_skeleton(urdf_name: str, *, fixed_base: bool = True):
    """Load ``models/<urdf_name>`` as a ``dartpy.dynamics.Skeleton``.

    With ``fixed_base`` (the default) the root is welded to the world. DART's URDF loader otherwise
    gives the root a FREE joint: six extra degrees of freedom that make the arm fall as one piece.
    """
    import dartpy as dart

    path = model_path(urdf_name)
    loader = dart.utils.DartLoader()
    if fixed_base:
        options = dart.utils.DartLoaderOptions()
        options.mDefaultRootJointType = dart.utils.DartLoaderRootJointType.FIXED
        loader.setOptions(options)
    skeleton = loader.parseSkeleton(str(path))
    if skeleton is None:
        raise ValueError(f"urdf_name {urdf_name!r}: DART could not parse {path}")
    return skeleton


def make_world(skeleton, *, gravity=(0.0, -9.81, 0.0), time_step: float = 1e-3):
    """A ``dartpy.simulation.World`` holding ``skeleton``, with ``gravity`` (m/s², shape (3,)) and
    ``time_step`` (s)."""
    import dartpy as dart

    g = as_float_array("gravity", gravity, (3,))
    dt = positive("time_step", time_step)
    world = dart.simulation.World()
    world.addSkeleton(skeleton)
    world.setGravity(np.asarray(g))
    world.setTimeStep(dt)
    return world

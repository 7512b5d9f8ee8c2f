"""Visualisation shared by the chapters: meshcat 3D views (see :mod:`course_pkg.viz.meshcat_view`)."""

from course_pkg.viz.meshcat_view import Scene3D

__all__ = ["Scene3D"]

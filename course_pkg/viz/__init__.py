"""Visualisation shared by the chapters: meshcat 3D views (:mod:`course_pkg.viz.meshcat_view`) and
matplotlib animations as HTML (:mod:`course_pkg.viz.animation`)."""

__all__ = ["Scene3D"]


def __getattr__(name):
    # meshcat (and its zmq server) load only when a page asks for a 3D view
    if name == "Scene3D":
        from course_pkg.viz.meshcat_view import Scene3D
        return Scene3D
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

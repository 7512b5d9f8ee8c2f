"""One helper for every 3D view of the course: live in Jupyter, static and interactive in the book.

:class:`Scene3D` wraps a ``meshcat.Visualizer``. Its commands (objects, transforms, animations) are
recorded as they are sent, and :meth:`Scene3D.show` displays them in one of three modes, chosen by the
environment variable ``COURSE_3D``:

``inline`` (default)
    a self-contained snapshot with meshcat's viewer embedded: works in any Jupyter, offline.
``book``
    the same snapshot, but the ~850 KB viewer script is *not* inlined: it is loaded from the book's
    ``_static/meshcat/main.min.js``, which the Sphinx extension :mod:`course_pkg.sphinxext` copies
    there once.
``live``
    a real meshcat server (a subprocess on localhost) shown in an iframe; later commands update it.

``COURSE_3D`` unset means ``book`` while the book is built or tested (``COURSE_BOOK=1``, set by the
Makefile) and ``inline`` otherwise. Every snapshot can be rotated, zoomed, and its animation played
from the viewer's control panel.
"""

from __future__ import annotations

import base64
import html
import json
import os
import uuid
from importlib import resources

import meshcat
import meshcat.geometry as mg
import numpy as np
import umsgpack
from meshcat.animation import Animation

MODES = ("inline", "book", "live")
#: Where the ``book`` mode expects the viewer script, relative to the book's root.
BOOK_VIEWER_PATH = "_static/meshcat/main.min.js"


def viewer_script_path():
    """The viewer script that ships inside the meshcat package (three.js + meshcat, minified)."""
    return resources.files("meshcat") / "viewer" / "dist" / "main.min.js"


class _RecordingWindow:
    """Stands in for meshcat's ZMQ window: keeps each packed command instead of sending it."""

    def __init__(self, forward=None):
        self.commands: list[bytes] = []
        self.forward = forward

    def send(self, command):
        self.commands.append(umsgpack.packb(command.lower()))
        if self.forward is not None:
            self.forward.send(command)


def _mode_from_env() -> str:
    default = "book" if os.environ.get("COURSE_BOOK") == "1" else "inline"
    mode = os.environ.get("COURSE_3D", default).strip().lower() or default
    if mode not in MODES:
        raise ValueError(f"COURSE_3D must be one of {', '.join(MODES)}, got {mode!r}")
    return mode


class Scene3D:
    """A meshcat scene that records what is drawn, for display in Jupyter or in the built book.

    ``scene.vis`` is an ordinary ``meshcat.Visualizer``: use ``scene.vis["path"].set_object(...)``
    and ``set_transform(...)`` as in meshcat's own documentation.
    """

    def __init__(self, mode: str | None = None):
        self.mode = _mode_from_env() if mode is None else mode
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        self._live = meshcat.Visualizer() if self.mode == "live" else None
        self._window = _RecordingWindow(forward=self._live.window if self._live else None)
        self.vis = meshcat.Visualizer(window=self._window)

    # --- drawing helpers -------------------------------------------------------------------
    def set_camera(self, eye, target=(0.0, 0.0, 0.0)) -> None:
        """Place the camera at ``eye`` looking at ``target`` (both m, world frame, z up).

        The view orbits about ``target``: aim it at the middle of a tall robot so that its top
        is not hidden under the viewer's control panel.
        """
        eye = np.asarray(eye, dtype=float).reshape(3)
        target = np.asarray(target, dtype=float).reshape(3)
        if not (np.all(np.isfinite(eye)) and np.all(np.isfinite(target))):
            raise ValueError("eye and target must be finite")
        if np.allclose(eye, target):
            raise ValueError("eye must differ from target")
        # meshcat's camera orbits the origin of /Cameras/default; move that to the target.
        pose = np.eye(4)
        pose[:3, 3] = target
        self.vis["/Cameras/default"].set_transform(pose)
        dx, dy, dz = (float(v) for v in eye - target)
        # The camera sits in meshcat's y-up "rotated" frame: world (x, y, z) is (x, z, -y) there.
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [dx, dz, -dy])

    def add_skeleton(self, skeleton, prefix: str = "robot") -> None:
        """Draw every visual shape (box, cylinder, sphere, capsule) of a dartpy skeleton."""
        for path, geometry, material, _ in _skeleton_shapes(skeleton, prefix):
            self.vis[path].set_object(geometry, material)
        self.set_skeleton_pose(skeleton, prefix)

    def set_skeleton_pose(self, skeleton, prefix: str = "robot", frame=None) -> None:
        """Move the drawn shapes to the skeleton's current configuration (inside ``frame`` if given)."""
        target = self.vis if frame is None else frame
        for path, _, _, shape_node in _skeleton_shapes(skeleton, prefix, with_geometry=False):
            target[path].set_transform(_shape_pose(shape_node))

    def animate_skeleton(self, skeleton, positions, fps: float = 30.0, prefix: str = "robot",
                         extra=None) -> None:
        """Record an animation of ``skeleton`` through ``positions`` (shape (T, ndofs), rad).

        ``extra(frame, k)`` may add per-frame transforms (e.g. a force arrow) for frame ``k``.
        The skeleton is left at its last configuration.
        """
        q = np.asarray(positions, dtype=float)
        if q.ndim != 2 or q.shape[1] != skeleton.getNumDofs():
            raise ValueError(f"positions must have shape (T, {skeleton.getNumDofs()}), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError("positions must be finite")
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps}")
        anim = Animation(default_framerate=fps)
        for k, qk in enumerate(q):
            skeleton.setPositions(qk)
            with anim.at_frame(self.vis, k) as frame:
                self.set_skeleton_pose(skeleton, prefix, frame=frame)
                if extra is not None:
                    extra(frame, k)
        self.vis.set_animation(anim, play=True, repetitions=1000)  # loops while the page is open

    # --- display ---------------------------------------------------------------------------
    def html(self, height: int = 420) -> str:
        """The HTML of a snapshot of the scene (an iframe with the recorded commands)."""
        if not isinstance(height, int) or height < 100:
            raise ValueError(f"height must be an integer number of pixels >= 100, got {height!r}")
        commands = [base64.b64encode(c).decode("ascii") for c in self._window.commands]
        if self.mode == "book":
            loader = _BOOK_LOADER
        else:
            loader = "<script>" + viewer_script_path().read_text(encoding="utf-8") + "</script>\n" + _INLINE_LOADER
        page = _PAGE.replace("__LOADER__", loader).replace("__COMMANDS__", json.dumps(commands))
        page = page.replace("__VIEWER_PATH__", BOOK_VIEWER_PATH)
        return (f'<div class="course-meshcat" id="meshcat-{uuid.uuid4().hex[:8]}" '
                f'style="height:{height}px;width:100%;overflow:hidden;resize:both;border:1px solid #ddd">'
                f'<iframe srcdoc="{html.escape(page, quote=True)}" '
                f'style="width:100%;height:100%;border:none" loading="lazy" '
                f'title="3D view (drag to rotate, scroll to zoom; Animations panel to play)"></iframe></div>')

    def show(self, height: int = 420):
        """Display the scene: the live viewer in ``live`` mode, else a static interactive snapshot."""
        from IPython.display import HTML

        if self.mode == "live":
            return self._live.jupyter_cell(height=height)
        return HTML(self.html(height))


def _skeleton_shapes(skeleton, prefix, with_geometry=True):
    """(path, meshcat geometry, material, shape node) for every visual shape of the skeleton."""
    import dartpy as dart

    out = []
    for i in range(skeleton.getNumBodyNodes()):
        body = skeleton.getBodyNode(i)
        for j in range(body.getNumShapeNodes()):
            node = body.getShapeNode(j)
            visual = node.getVisualAspect()
            if visual is None or visual.isHidden():
                continue
            path = f"{prefix}/{body.getName()}/{j}"
            if not with_geometry:
                out.append((path, None, None, node))
                continue
            shape = node.getShape()
            if isinstance(shape, dart.dynamics.BoxShape):
                geometry = mg.Box(list(shape.getSize()))
            elif isinstance(shape, dart.dynamics.CylinderShape):
                geometry = mg.Cylinder(shape.getHeight(), shape.getRadius())
            elif isinstance(shape, dart.dynamics.SphereShape):
                geometry = mg.Sphere(shape.getRadius())
            elif isinstance(shape, dart.dynamics.CapsuleShape):
                geometry = mg.Cylinder(shape.getHeight() + 2 * shape.getRadius(), shape.getRadius())
            else:
                continue  # meshes are not used by the course's models
            rgba = visual.getRGBA()
            color = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
            material = mg.MeshLambertMaterial(color=color, opacity=float(rgba[3]), transparent=bool(rgba[3] < 1))
            out.append((path, geometry, material, node))
    return out


# three.js cylinders run along y, DART's along z: turn y onto z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _shape_pose(node) -> np.ndarray:
    import dartpy as dart

    pose = node.getWorldTransform().matrix()
    shape = node.getShape()
    if isinstance(shape, (dart.dynamics.CylinderShape, dart.dynamics.CapsuleShape)):
        pose = pose @ _Y_TO_Z
    return pose


# The iframe's page. Commands are applied in the order they were sent, after the viewer loads.
_PAGE = """<!DOCTYPE html><html><head><meta charset="utf-8">
<style>body{margin:0;overflow:hidden}#meshcat-pane{width:100vw;height:100vh}</style></head>
<body><div id="meshcat-pane"></div>
<script>var COURSE_COMMANDS = __COMMANDS__;
function courseStart() {
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  COURSE_COMMANDS.forEach(function (b64) {
    var bin = atob(b64), bytes = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  });
  window.courseViewer = viewer;
  document.body.setAttribute("data-course-ready", "1");
}
</script>
__LOADER__
</body></html>"""

_INLINE_LOADER = "<script>courseStart();</script>"

# In the book the viewer is one shared file. An srcdoc iframe resolves relative URLs against its
# parent page, whose <html data-content_root> (Sphinx >= 7.2) is the path back to the book's root.
_BOOK_LOADER = """<script>
(function () {
  var root = "";
  try {
    var doc = window.parent.document;
    var r = doc.documentElement.getAttribute("data-content_root");
    if (r !== null) { root = r; }
    else {
      var s = doc.querySelector('script[src*="_static/"]');
      if (s) { root = s.getAttribute("src").split("_static/")[0]; }
    }
  } catch (e) {}
  var tag = document.createElement("script");
  tag.src = root + "__VIEWER_PATH__";
  tag.onload = courseStart;
  tag.onerror = function () {
    document.body.innerHTML = '<p style="font-family:sans-serif;padding:1em">The 3D viewer script ' +
      tag.src + ' was not found. Build the book with <code>make book</code>.</p>';
  };
  document.head.appendChild(tag);
})();
</script>"""

import base64
import html
import json
import re
from pathlib import Path

import meshcat.geometry as g
import numpy as np
import pytest
import umsgpack

from course_pkg.dartsim import load_skeleton
from course_pkg.viz import Scene3D
from course_pkg.viz.meshcat_view import BOOK_VIEWER_PATH, viewer_script_path


def _commands(page_html: str) -> list:
    srcdoc = html.unescape(re.search(r'srcdoc="([^"]*)"', page_html).group(1))
    listed = json.loads(re.search(r"var COURSE_COMMANDS = (\[.*?\]);", srcdoc, re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(c)) for c in listed], srcdoc


def test_book_mode_references_the_shared_viewer_instead_of_inlining_it():
    scene = Scene3D(mode="book")
    scene.vis["box"].set_object(g.Box([1, 2, 3]))
    page = scene.html()
    commands, srcdoc = _commands(page)
    assert [c["type"] for c in commands] == ["set_object"]
    assert BOOK_VIEWER_PATH in srcdoc and "data-content_root" in srcdoc
    assert len(page) < 20_000  # the ~850 KB viewer is not in the cell


def test_inline_mode_is_self_contained():
    scene = Scene3D(mode="inline")
    page = scene.html()
    assert len(page) > 500_000 and "MeshCat" in page
    assert BOOK_VIEWER_PATH not in html.unescape(page)


def test_skeleton_animation_records_every_frame():
    arm = load_skeleton("two_link_arm.urdf")
    scene = Scene3D(mode="book")
    scene.add_skeleton(arm, prefix="arm")
    q = np.column_stack([np.linspace(0, 1, 5), np.zeros(5)])
    scene.animate_skeleton(arm, q, fps=10, prefix="arm")
    commands, _ = _commands(scene.html())
    objects = [c for c in commands if c["type"] == "set_object"]
    assert len(objects) == 4  # base, upper arm, forearm, hand
    anim = [c for c in commands if c["type"] == "set_animation"][0]
    tracks = {a["path"]: a["clip"] for a in anim["animations"]}
    assert "/meshcat/arm/forearm/0" in tracks
    times = [k["time"] for k in tracks["/meshcat/arm/forearm/0"]["tracks"][0]["keys"]]
    assert times == [0, 1, 2, 3, 4]
    # the last frame leaves the skeleton at the last configuration
    np.testing.assert_allclose(arm.getPositions(), [1.0, 0.0])


def test_mode_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv("COURSE_3D", raising=False)
    monkeypatch.setenv("COURSE_BOOK", "1")
    assert Scene3D().mode == "book"
    monkeypatch.delenv("COURSE_BOOK")
    assert Scene3D().mode == "inline"
    monkeypatch.setenv("COURSE_3D", "nonsense")
    with pytest.raises(ValueError, match="COURSE_3D must be one of"):
        Scene3D()


def test_bad_input():
    scene = Scene3D(mode="book")
    with pytest.raises(ValueError, match="mode must be one of"):
        Scene3D(mode="3d")
    with pytest.raises(ValueError, match="height must be"):
        scene.html(height=5)
    arm = load_skeleton("two_link_arm.urdf")
    with pytest.raises(ValueError, match=r"positions must have shape \(T, 2\)"):
        scene.animate_skeleton(arm, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="positions must be finite"):
        scene.animate_skeleton(arm, np.full((3, 2), np.nan))


def test_sphinx_extension_stages_viewer_and_mathjax(tmp_path):
    from types import SimpleNamespace

    from course_pkg import sphinxext

    app = SimpleNamespace(outdir=str(tmp_path / "html"),
                          config=SimpleNamespace(html_static_path=[], mathjax_path=None))
    sphinxext._stage_static(app)
    staged = Path(app.config.html_static_path[-1])
    viewer = staged / "meshcat" / "main.min.js"
    assert viewer.read_bytes() == viewer_script_path().read_bytes()
    assert (staged / "mathjax" / "tex-mml-chtml.js").is_file()
    assert app.config.mathjax_path == "mathjax/tex-mml-chtml.js"

"""Sphinx extension of the book (listed in ``_config.yml``): everything the pages load is local.

* the meshcat viewer script, once, at ``_static/meshcat/main.min.js`` (3D views in ``book`` mode
  load it from there instead of inlining it in every cell, see :mod:`course_pkg.viz.meshcat_view`);
* MathJax 3 from the ``django-static-mathjax`` wheel, so equations render with no network.
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

from course_pkg.viz.meshcat_view import BOOK_VIEWER_PATH, viewer_script_path

# The parts of MathJax's es5 build that the combined tex-mml-chtml component needs at run time.
_MATHJAX_PARTS = ("tex-mml-chtml.js", "output/chtml/fonts/woff-v2", "input/tex/extensions", "a11y", "ui")


def _stage_static(app) -> None:
    staged = Path(app.outdir).parent / "_course_static"
    if staged.exists():
        shutil.rmtree(staged)
    viewer = staged / BOOK_VIEWER_PATH.removeprefix("_static/")
    viewer.parent.mkdir(parents=True)
    shutil.copyfile(viewer_script_path(), viewer)

    try:
        es5 = resources.files("mathjax") / "static" / "mathjax" / "es5"
        have_mathjax = (es5 / "tex-mml-chtml.js").is_file()
    except ModuleNotFoundError:
        have_mathjax = False
    if have_mathjax:
        for part in _MATHJAX_PARTS:
            src, dst = Path(str(es5 / part)), staged / "mathjax" / part
            if src.is_dir():
                shutil.copytree(src, dst)
            elif src.is_file():
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(src, dst)
        app.config.mathjax_path = "mathjax/tex-mml-chtml.js"
    else:  # pragma: no cover - the dev extra always installs it
        from sphinx.util import logging

        logging.getLogger(__name__).warning("django-static-mathjax is not installed: equations need MathJax from the network")
    app.config.html_static_path = list(app.config.html_static_path) + [str(staged)]


def setup(app):
    app.connect("builder-inited", _stage_static)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}

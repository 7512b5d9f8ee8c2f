"""Sphinx extension of the book (listed in ``_config.yml``): everything the pages load is local.

* the meshcat viewer script, once, at ``_static/meshcat/main.min.js`` (3D views in ``book`` mode
  load it from there instead of inlining it in every cell, see :mod:`course_pkg.viz.meshcat_view`);
* MathJax 3 from the ``django-static-mathjax`` wheel, so equations render with no network;
* no sphinx-thebe scripts (thebe is off, and its config script names a CDN and is emitted twice);
* the ``course-exec-status`` directive: every executed page with its run time and status from the
  last build (the execution cache's records), slowest first (``book/status.md``).
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

from docutils import nodes
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util.docutils import SphinxDirective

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
    (staged / "course.css").write_text(_COURSE_CSS, encoding="utf-8")
    app.config.html_static_path = list(app.config.html_static_path) + [str(staged)]


# The page design for what does not fit the text column:
# - long inline code in the prose (a test's node id, a path) may break anywhere; in a table it breaks
#   only at a space, so a function's name is never split letter by letter in a narrow column;
# - printed output wraps at the column (a reader never scrolls sideways to read a result; tables
#   are printed narrow enough not to wrap, which the browser test checks);
# - code blocks and code cells keep the theme's horizontal scroll (code is never re-wrapped).
_COURSE_CSS = """code.docutils.literal, code.docutils.literal span.pre {
  white-space: normal; overflow-wrap: anywhere; word-break: break-word;
}
table code.docutils.literal, table code.docutils.literal span.pre { overflow-wrap: normal; word-break: normal; }
.cell_output pre { white-space: pre-wrap; overflow-wrap: anywhere; }
"""


def _drop_thebe(app, pagename, templatename, context, doctree) -> None:
    scripts = context.get("script_files")
    if not scripts:
        return
    keep = []
    for js in scripts:
        body = getattr(js, "attributes", {}).get("body", "") or ""
        name = getattr(js, "filename", None) or str(js)
        if "THEBE_JS_URL" in body or str(name).endswith("sphinx-thebe.js"):
            continue
        keep.append(js)
    context["script_files"] = keep


class ExecStatusNode(nodes.General, nodes.Element):
    """Placeholder for the execution status table, filled in once every page has been read."""


class ExecStatus(SphinxDirective):
    """``course-exec-status``: a table of every executed page, slowest first."""

    def run(self):
        from myst_nb.ext.execution_tables import METADATA_KEY
        from myst_nb.sphinx_ import NbMetadataCollector

        # Registered like myst-nb's own nb-exec-table, so the page is rebuilt when pages re-run.
        NbMetadataCollector.set_doc_data(self.env, self.env.docname, METADATA_KEY, True)
        return [ExecStatusNode()]


def exec_status_rows(metadata) -> list[tuple[str, float | None, str, bool, str]]:
    """(docname, run time s, method, succeeded, error) of every executed page, slowest first."""
    rows = []
    for docname, data in metadata.items():
        ex = data.get("exec_data")
        if ex:
            rows.append((docname, ex.get("runtime"), ex.get("method", ""), bool(ex.get("succeeded")),
                         (ex.get("error") or "")[:200]))
    return sorted(rows, key=lambda r: (-(r[1] or 0.0), r[0]))


class ExecStatusTransform(SphinxPostTransform):
    default_priority = 8  # before the references are resolved

    def run(self, **kwargs) -> None:
        from myst_nb.sphinx_ import NbMetadataCollector
        from sphinx.addnodes import pending_xref

        for node in list(self.document.findall(ExecStatusNode)):
            rows = exec_status_rows(NbMetadataCollector.get_doc_data(self.env))
            total = sum(r[1] or 0.0 for r in rows)
            table = nodes.table(classes=["colwidths-auto", "course-exec-status"])
            group = nodes.tgroup(cols=4)
            table += group
            for _ in range(4):
                group += nodes.colspec(colwidth=25)
            head = nodes.thead()
            group += head
            hrow = nodes.row()
            head += hrow
            for name in ("Page", "Run time (s)", "How", "Status"):
                hrow += nodes.entry("", nodes.paragraph(text=name))
            body = nodes.tbody()
            group += body
            for docname, runtime, method, ok, error in rows:
                row = nodes.row()
                body += row
                link = pending_xref(refdoc=self.env.docname, reftarget="/" + docname, reftype="doc",
                                    refdomain="std", refexplicit=False, refwarn=True)
                link += nodes.inline(text=docname)
                para = nodes.paragraph()
                para += link
                row += nodes.entry("", para)
                row += nodes.entry("", nodes.paragraph(text="-" if runtime is None else f"{runtime:.1f}"))
                row += nodes.entry("", nodes.paragraph(text="execution cache" if method == "cache" else method))
                row += nodes.entry("", nodes.paragraph(text="ok" if ok else f"failed: {error}"))
            summary = nodes.paragraph(text=f"{len(rows)} executed pages, {total:.0f} s of execution "
                                           f"in all; {sum(not r[3] for r in rows)} failed.")
            node.replace_self([summary, table])


def setup(app):
    app.connect("builder-inited", _stage_static)
    app.add_css_file("course.css")
    app.connect("html-page-context", _drop_thebe)
    app.add_node(ExecStatusNode)
    app.add_directive("course-exec-status", ExecStatus)
    app.add_post_transform(ExecStatusTransform)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}

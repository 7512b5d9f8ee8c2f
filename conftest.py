"""pytest hooks for the whole repository.

With ``--nbval`` / ``--nbval-lax``, the book's MyST Markdown pages (``book/**/*.md`` with a jupytext
header) are collected like notebooks: jupytext converts each one in memory and nbval runs its cells,
so the book and the tests execute the same source. Plain Markdown pages (no code cells) are skipped.
"""

from __future__ import annotations

import nbformat

try:
    from nbval.plugin import IPyNbFile
except ImportError:  # nbval not installed: no notebook collection
    IPyNbFile = None


def _is_myst_notebook(path) -> bool:
    if path.suffix != ".md" or "book" not in path.parts:
        return False
    head = path.read_text(encoding="utf-8")[:600]
    return head.startswith("---") and "jupytext:" in head and "kernelspec:" in head


if IPyNbFile is not None:

    class MystPage(IPyNbFile):
        """An nbval collector whose notebook comes from a MyST Markdown page."""

        def collect(self):
            import jupytext
            import nbval.plugin as plugin

            original = plugin.nbformat.read

            def read_page(path, as_version):
                return nbformat.from_dict(jupytext.read(str(path)))

            plugin.nbformat.read = read_page
            try:
                items = list(super().collect())
            finally:
                plugin.nbformat.read = original
            yield from items


def pytest_collect_file(file_path, parent):
    opt = parent.config.option
    if IPyNbFile is not None and (getattr(opt, "nbval", False) or getattr(opt, "nbval_lax", False)) \
            and _is_myst_notebook(file_path):
        return MystPage.from_parent(parent, path=file_path)
    return None

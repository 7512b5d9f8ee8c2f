"""Every figure PNG of the built book records its smallest text size, so the browser test can check
that figure text stays readable at the width the page shows it.

While the book is built or tested (``COURSE_BOOK=1``), kernels load this module as an IPython
extension (the Makefile writes ``ipython_kernel_config.py`` into the venv). It wraps matplotlib's
``print_figure``: a PNG gets a ``tEXt`` chunk ``course:min_text_px``, the smallest visible text of
the figure in image pixels (font size in pt × dpi / 72). The test scales it by shown width / image
width and fails below 9 px.
"""

from __future__ import annotations

import math
import os
import struct
import zlib

MIN_TEXT_KEY = "course:min_text_px"


def min_text_px(fig, dpi: float) -> float:
    """The smallest visible, non-empty text of ``fig`` in pixels at ``dpi`` (inf if none)."""
    from matplotlib.text import Text

    sizes = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        ax = getattr(t, "axes", None)
        if ax is not None and not ax.get_visible():
            continue
        sizes.append(t.get_fontsize())
    return min(sizes) * dpi / 72.0 if sizes else math.inf


def install() -> None:
    """Wrap ``FigureCanvasBase.print_figure`` so that PNGs carry ``course:min_text_px``."""
    from matplotlib import rcParams
    from matplotlib.backend_bases import FigureCanvasBase

    if getattr(FigureCanvasBase.print_figure, "_course_audit", False):
        return
    original = FigureCanvasBase.print_figure

    def print_figure(self, filename, *args, **kwargs):
        fmt = kwargs.get("format") or (filename.rsplit(".", 1)[-1] if isinstance(filename, str) else None)
        if fmt == "png":
            dpi = kwargs.get("dpi") or rcParams["savefig.dpi"]
            if dpi == "figure":
                dpi = self.figure.dpi
            meta = dict(kwargs.get("metadata") or {})
            meta[MIN_TEXT_KEY] = f"{min_text_px(self.figure, float(dpi)):.2f}"
            kwargs["metadata"] = meta
        return original(self, filename, *args, **kwargs)

    print_figure._course_audit = True
    FigureCanvasBase.print_figure = print_figure


def read_png_text(data: bytes) -> dict:
    """The ``tEXt``/``zTXt`` chunks of a PNG as a dict (``{}`` for anything that is not a PNG)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return {}
    out, pos = {}, 8
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"tEXt" and b"\0" in body:
            k, v = body.split(b"\0", 1)
            out[k.decode("latin-1")] = v.decode("latin-1")
        elif kind == b"zTXt" and b"\0" in body:
            k, v = body.split(b"\0", 1)
            out[k.decode("latin-1")] = zlib.decompress(v[1:]).decode("latin-1")
        elif kind == b"IEND":
            break
        pos += 12 + length
    return out


def load_ipython_extension(ipython) -> None:  # pragma: no cover - exercised by the book build
    if os.environ.get("COURSE_BOOK") == "1":
        install()

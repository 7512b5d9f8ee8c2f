"""Progress bars for Monte Carlo loops and long simulations.

``progress`` is ``tqdm.auto.tqdm`` for a student in Jupyter (a live widget) or a terminal. When the
book is built or tested (``COURSE_BOOK=1``, set by the Makefile) a cell's output is frozen into a page,
where a bar's hundred intermediate states would show as a hundred lines: there it prints only its
final state, once.
"""

from __future__ import annotations

import io
import os
import sys

from tqdm import tqdm as _std_tqdm


def in_book() -> bool:
    """True while the book is being built or tested (outputs become static pages)."""
    return os.environ.get("COURSE_BOOK") == "1"


class _FinalLineTqdm(_std_tqdm):
    """A tqdm that draws into a buffer and prints its final line once, when closed."""

    def __init__(self, *args, **kwargs):
        kwargs["file"] = io.StringIO()
        super().__init__(*args, **kwargs)

    def close(self):
        if not self.disable and self.leave and not getattr(self, "_course_printed", False):
            self._course_printed = True
            print(self.__str__(), file=sys.stderr)
        super().close()


def progress(iterable=None, **kwargs):
    """A progress bar over ``iterable`` (or with ``total=``), with tqdm's keyword arguments."""
    if in_book():
        return _FinalLineTqdm(iterable, **kwargs)
    from tqdm.auto import tqdm

    return tqdm(iterable, **kwargs)

"""The rows that ``reproduce`` and ``bench`` print (COURSE.md "Command-line contract").

Every number in a row is computed in the run that prints it; nothing here is typed in.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass


ROW_KINDS = ("reproduction", "check", "paper_arithmetic")


@dataclass
class ReproRow:
    """One reproduced figure: the paper's value beside ours, and the chapter's verdict.

    ``kind`` (COURSE.md): ``reproduction`` (a number the paper printed, compared by a two-sided
    tolerance), ``check`` (a property of ours that could fail) or ``paper_arithmetic`` (derived
    from the paper's printed numbers only; shown, never counted as reproduced).
    """

    id: str
    quantity: str
    unit: str
    paper: float | None
    ours: float
    criterion: str
    ok: bool
    kind: str = "reproduction"

    def __post_init__(self):
        if self.kind not in ROW_KINDS:
            raise ValueError(f"kind: {self.kind!r} is not one of {ROW_KINDS}")

    def as_dict(self) -> dict:
        d = asdict(self)
        return {k: d[k] for k in ("id", "kind", "quantity", "unit", "paper", "ours", "criterion", "ok")}


@dataclass
class BenchRow:
    """One benchmark: our time beside the peer's, measured in the same run; ratio = ours / peer."""

    id: str
    ours_s: float
    peer: str | None
    peer_s: float | None
    n: int

    @property
    def ratio(self) -> float | None:
        return None if not self.peer_s else self.ours_s / self.peer_s

    def as_dict(self) -> dict:
        d = asdict(self)
        d["ratio"] = self.ratio
        return {k: d[k] for k in ("id", "ours_s", "peer", "peer_s", "ratio", "n")}


def best_time(func, repeat: int = 5, number: int = 1) -> float:
    """The best of ``repeat`` timings of ``number`` calls of ``func()``, per call (s)."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            func()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def table(rows: list[dict], columns: list[str]) -> str:
    """A plain-text table of ``rows`` (dicts) with the given columns."""
    cells = [[_fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    line = "  ".join(f"{c:<{w}}" for c, w in zip(columns, widths))
    out = [line, "-" * len(line)]
    out += ["  ".join(f"{v:<{w}}" for v, w in zip(row, widths)) for row in cells]
    return "\n".join(out)

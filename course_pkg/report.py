"""The rows that ``reproduce`` and ``bench`` print (COURSE.md "Command-line contract").

Every number in a row is computed in the run that prints it; nothing here is typed in.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field


ROW_KINDS = ("reproduction", "check", "paper_arithmetic")


@dataclass(frozen=True)
class Criterion:
    """A verdict on one number, with the text that states it.

    Each chapter's ``reproduce`` module keeps its criteria in ``CRITERIA`` (row id -> Criterion)
    and, in ``WRONG`` (row id -> (value, what gives it)), the value a wrong implementation would
    give; ``tests/test_rows_can_fail.py`` proves every criterion rejects its wrong value.
    """

    text: str
    test: Callable[[float], bool] = field(repr=False, compare=False)

    def __call__(self, value) -> bool:
        try:
            v = float(value)
        except (TypeError, ValueError):
            return False
        return bool(math.isfinite(v) and self.test(v))


def within(paper: float, rel: float | None = None, abs_tol: float | None = None,
           of: str = "the paper's") -> Criterion:
    """Two-sided: |ours - paper| <= rel * |paper| (or <= abs_tol). ``of`` names the target in the
    text when it is not the paper's number (e.g. "the stroke model's")."""
    if (rel is None) == (abs_tol is None):
        raise ValueError("within: give exactly one of rel, abs_tol")
    tol = rel * abs(paper) if rel is not None else abs_tol
    text = (f"within ±{rel * 100:g} % of {of} {paper:g}" if rel is not None
            else f"within ±{abs_tol:g} of {of} {paper:g}")
    return Criterion(text, lambda v: abs(v - paper) <= tol)


def between(lo: float, hi: float) -> Criterion:
    """lo <= ours <= hi."""
    return Criterion(f"between {lo:g} and {hi:g}", lambda v: lo <= v <= hi)


def at_most(bound: float, what: str = "") -> Criterion:
    """ours <= bound."""
    return Criterion(f"<= {bound:g}{' ' + what if what else ''}", lambda v: v <= bound)


def at_least(bound: float, what: str = "") -> Criterion:
    """ours >= bound."""
    return Criterion(f">= {bound:g}{' ' + what if what else ''}", lambda v: v >= bound)


def equals(target: float) -> Criterion:
    """ours == target (counts, e.g. 0 orders lost)."""
    return Criterion(f"== {target:g}", lambda v: v == target)


def make_row(id: str, kind: str, quantity: str, unit: str, paper: float | None, ours: float,
             criterion: Criterion) -> "ReproRow":
    """A row whose verdict is ``criterion(ours)`` and whose criterion text is the criterion's."""
    return ReproRow(id=id, quantity=quantity, unit=unit, paper=paper, ours=float(ours),
                    criterion=criterion.text, ok=criterion(ours), kind=kind)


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


def sig3(x) -> str:
    """A number to 3 significant digits (what a results page prints: reproducible across runs)."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    if x.is_integer() and abs(x) < 1e6:
        return str(int(x))          # counts (7938 LEs, 0 orders lost) print whole, not as 7.94e+03
    return f"{x:.3g}"


def count_rows(rows) -> dict:
    """{"reproduction": n, "within": k, "check": n, "check_ok": k, "paper_arithmetic": n}: how many
    rows of each kind, and how many reproduction (check) rows meet their criterion."""
    dicts = [r.as_dict() if hasattr(r, "as_dict") else dict(r) for r in rows]
    out = {k: sum(d["kind"] == k for d in dicts) for k in ROW_KINDS}
    out["within"] = sum(d["kind"] == "reproduction" and bool(d["ok"]) for d in dicts)
    out["check_ok"] = sum(d["kind"] == "check" and bool(d["ok"]) for d in dicts)
    return out


def paper_table(rows, width: int = 76) -> str:
    """The results pages' "paper vs ours" table, as plain text no wider than ``width``.

    ``rows`` are ReproRow objects or their ``as_dict()`` dicts. Each row prints its id, kind,
    the paper's value, ours (3 significant digits) and the verdict on one line; the criterion
    follows, indented and wrapped to ``width``. A row outside its tolerance says ``NO``.
    """
    import textwrap

    dicts = [r.as_dict() if hasattr(r, "as_dict") else dict(r) for r in rows]
    kinds = {"reproduction": "repro", "check": "check", "paper_arithmetic": "arith"}
    head = ("row", "kind", "paper", "ours", "unit", "ok")
    cells = [(d["id"], kinds.get(d.get("kind", "reproduction"), d.get("kind", "")),
              sig3(d.get("paper")), sig3(d.get("ours")), d.get("unit", "") or "",
              "yes" if d.get("ok") else "NO") for d in dicts]
    w = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(head)]
    fixed = sum(w[1:]) + 2 * (len(head) - 1)
    w[0] = max(len(head[0]), min(w[0], width - fixed))

    def line(c):
        first = c[0] if len(c[0]) <= w[0] else c[0][: w[0] - 1] + "…"
        return "  ".join([f"{first:<{w[0]}}", f"{c[1]:<{w[1]}}", f"{c[2]:>{w[2]}}",
                          f"{c[3]:>{w[3]}}", f"{c[4]:<{w[4]}}", f"{c[5]:<{w[5]}}"]).rstrip()

    out = [line(head), "-" * min(width, len(line(head)))]
    for d, c in zip(dicts, cells):
        out.append(line(c))
        if len(d["id"]) > w[0]:
            out.append("    id: " + d["id"])
        out += textwrap.wrap(d.get("criterion", ""), width=width, initial_indent="    ",
                             subsequent_indent="    ")
    return "\n".join(out)

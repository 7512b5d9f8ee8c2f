"""Grading a class: ``grade_many`` runs :func:`grade_notebook` over many notebooks, in parallel if
asked, and writes the JSON and CSV reports of the ``grade`` command (COURSE.md)."""

from __future__ import annotations

import csv
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from course_pkg.checker import notebook_exercises
from course_pkg.grading.grader import DEFAULT_TIMEOUT, PROBE_TIMEOUT, NotebookReport, grade_notebook
from course_pkg.grading.kernel import namespaces_available

__all__ = ["grade_notebook", "grade_many", "NotebookReport", "write_json", "write_csv", "summary_table",
           "DEFAULT_TIMEOUT"]


def grade_many(paths, *, timeout: float = DEFAULT_TIMEOUT, jobs: int = 1, seed: int | None = None,
               progress: bool = True, probe_timeout: float = PROBE_TIMEOUT,
               notebook_id: str | None = None) -> list[NotebookReport]:
    """Grade every notebook in ``paths``; reports come back in the order of ``paths``.

    ``notebook_id`` names the assignment (e.g. ``"tools"``) so every notebook is graded on its
    exercises whatever its metadata says; by default each notebook's own ``course.notebook``."""
    from tqdm.auto import tqdm

    paths = [str(p) for p in paths]
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if notebook_id is not None:
        notebook_exercises(notebook_id)  # an unknown id fails here, before any notebook runs
    options = dict(timeout=timeout, seed=seed, probe_timeout=probe_timeout, notebook_id=notebook_id)
    bar = tqdm(total=len(paths), desc="grading", unit="notebook", disable=not progress, file=sys.stderr)
    reports: dict[int, NotebookReport] = {}
    if jobs == 1 or len(paths) == 1:
        for i, p in enumerate(paths):
            reports[i] = grade_notebook(p, **options)
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(grade_notebook, p, **options): i for i, p in enumerate(paths)}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    reports[i] = fut.result()
                except Exception as exc:  # a worker that died: report it, go on
                    reports[i] = NotebookReport(paths[i], "error", message=f"grader worker failed: {exc}"[:300])
                bar.update()
    bar.close()
    return [reports[i] for i in range(len(paths))]


def write_json(reports, file, seed=None) -> None:
    """The ``grade --json`` report; besides the contract's ``notebooks`` it records the ``seed`` of the
    test inputs (to reproduce a grade) and which ``sandbox`` the kernels ran in."""
    doc = {"notebooks": [r.as_dict() for r in reports],
           "sandbox": "namespaces" if namespaces_available() else "resource limits only"}
    if seed is not None:
        doc["seed"] = seed
    Path(file).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


CSV_COLUMNS = ["path", "notebook_status", "total", "max_total", "exercise", "status", "points", "max_points", "message"]


def _cell(text) -> str:
    """Text safe for a spreadsheet: one line, and never read as a formula."""
    text = str(text).replace("\r", " ").replace("\n", " | ")
    return "'" + text if text[:1] in ("=", "+", "-", "@") else text


def write_csv(reports, file) -> None:
    """One row per notebook and exercise (a notebook with no exercises gets one row).

    UTF-8 with a byte-order mark, so spreadsheets show θ and π; text is never read as a formula."""
    with open(file, "w", newline="", encoding="utf-8-sig") as fh:
        out = csv.writer(fh)
        out.writerow(CSV_COLUMNS)
        for r in reports:
            rows = r.exercises or [None]
            for e in rows:
                message = e.message if e else r.message
                out.writerow([_cell(r.path), r.status, r.total, r.max_total, e.id if e else "",
                              e.status if e else "", e.points if e else "", e.max_points if e else "",
                              _cell(message)])


def summary_table(reports) -> str:
    """A plain-text table: one line per notebook with its status, total and per-exercise marks."""
    ids = []
    for r in reports:
        for e in r.exercises:
            if e.id not in ids:
                ids.append(e.id)
    short = {i: i.split(".", 1)[1] for i in ids}
    width = max([len("notebook")] + [len(Path(r.path).name) for r in reports])
    head = f"{'notebook':<{width}}  {'status':<7}  {'total':>11}  " + "  ".join(f"{short[i]:>14}" for i in ids)
    lines = [head, "-" * len(head)]
    marks = {"passed": "ok", "failed": "FAIL", "not_attempted": "--", "error": "ERR", "timeout": "TIME"}
    for r in reports:
        by_id = {e.id: e for e in r.exercises}
        cells = []
        for i in ids:
            e = by_id.get(i)
            cells.append(f"{'':>14}" if e is None else f"{marks[e.status] + ' ' + format(e.points, 'g') + '/' + format(e.max_points, 'g'):>14}")
        total = f"{r.total:g}/{r.max_total:g}"
        lines.append(f"{Path(r.path).name:<{width}}  {r.status:<7}  {total:>11}  " + "  ".join(cells))
    return "\n".join(lines)

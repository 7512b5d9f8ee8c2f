"""Grading a class: ``grade_many`` runs :func:`grade_notebook` over many notebooks (local processes
or a Dask cluster, :mod:`course_pkg.parallel`), and writes the reports of the ``grade`` command
(COURSE.md): JSON, the gradebook CSV (one row per student), the long CSV (one row per exercise),
Gradescope's ``results.json``, and the terminal summary."""

from __future__ import annotations

import csv
import json
from concurrent.futures import Executor, as_completed
from pathlib import Path

from course_pkg.checker import notebook_exercises
from course_pkg.grading.grader import DEFAULT_TIMEOUT, PROBE_TIMEOUT, NotebookReport, grade_notebook
from course_pkg.grading.kernel import namespaces_available
from course_pkg.parallel import executor
from course_pkg.progress import progress as progress_bar

__all__ = ["grade_notebook", "grade_many", "NotebookReport", "write_json", "write_csv_long", "write_gradebook",
           "write_gradescope", "gradescope_results", "read_roster", "student_ids", "summary_table",
           "DEFAULT_TIMEOUT"]


def grade_many(paths, *, timeout: float = DEFAULT_TIMEOUT, jobs: int = 1, seed: int | None = None,
               progress: bool = True, probe_timeout: float = PROBE_TIMEOUT,
               notebook_id: str | None = None, scheduler: str | None = None,
               pool: Executor | None = None) -> list[NotebookReport]:
    """Grade every notebook in ``paths``; reports come back in the order of ``paths``.

    ``notebook_id`` names the assignment (e.g. ``"tools"``) so every notebook is graded on its
    exercises whatever its metadata says; by default each notebook's own ``course.notebook``.
    Each notebook is one task of :func:`course_pkg.parallel.executor`: ``jobs`` local processes, or
    the Dask cluster at ``scheduler`` (each worker runs the same sandboxed kernel), or ``pool``, an
    executor the caller already has."""
    paths = [str(p) for p in paths]
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if notebook_id is not None:
        notebook_exercises(notebook_id)  # an unknown id fails here, before any notebook runs
    options = dict(timeout=timeout, seed=seed, probe_timeout=probe_timeout, notebook_id=notebook_id)
    bar = progress_bar(total=len(paths), desc="grading", disable=not progress)
    reports: dict[int, NotebookReport] = {}

    def collect(ex):
        futures = {ex.submit(grade_notebook, p, **options): i for i, p in enumerate(paths)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                reports[i] = fut.result()
            except Exception as exc:  # a worker that died: report it, go on
                reports[i] = NotebookReport(paths[i], "error", message=f"grader worker failed: {exc}"[:300])
            bar.update(1)

    if pool is not None:
        collect(pool)
    else:
        with executor(jobs=min(jobs, max(1, len(paths))), scheduler=scheduler) as ex:
            collect(ex)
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


CSV_LONG_COLUMNS = ["student", "path", "notebook_status", "total", "max_total", "exercise", "status", "points",
                    "max_points", "message"]


def _cell(text) -> str:
    """Text safe for a spreadsheet: one line, and never read as a formula."""
    text = str(text).replace("\r", " ").replace("\n", " | ")
    return "'" + text if text[:1] in ("=", "+", "-", "@") else text


def read_roster(file) -> dict:
    """``{notebook file name: student id}`` from a CSV with the columns ``file`` and ``student``
    (or ``id``); a bad roster raises ``ValueError`` naming what is wrong."""
    try:
        with open(file, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"roster {file}: cannot be read ({type(exc).__name__})") from None
    if not rows or "file" not in rows[0] or not ({"student", "id"} & set(rows[0])):
        raise ValueError(f"roster {file}: needs the columns 'file' and 'student'")
    key = "student" if "student" in rows[0] else "id"
    return {Path(r["file"].strip()).name: r[key].strip() for r in rows if r.get("file") and r.get(key)}


def student_ids(reports, roster: dict | None = None) -> list[str]:
    """Each notebook's student id: the roster's entry for its file name, else the file name
    without ``.ipynb``."""
    roster = roster or {}
    return [roster.get(Path(r.path).name, Path(r.path).stem) for r in reports]


def _exercise_ids(reports) -> list[str]:
    ids = []
    for r in reports:
        for e in r.exercises:
            if e.id not in ids:
                ids.append(e.id)
    return ids


def write_csv_long(reports, file, roster: dict | None = None) -> None:
    """One row per notebook and exercise (a notebook with no exercises gets one row).

    UTF-8 with a byte-order mark, so spreadsheets show θ and π; text is never read as a formula."""
    with open(file, "w", newline="", encoding="utf-8-sig") as fh:
        out = csv.writer(fh)
        out.writerow(CSV_LONG_COLUMNS)
        for student, r in zip(student_ids(reports, roster), reports):
            rows = r.exercises or [None]
            for e in rows:
                message = e.message if e else "; ".join([r.message, *r.flags]).strip("; ")
                out.writerow([_cell(student), _cell(r.path), r.status, r.total, r.max_total, e.id if e else "",
                              e.status if e else "", e.points if e else "", e.max_points if e else "",
                              _cell(message)])


def write_gradebook(reports, file, roster: dict | None = None) -> None:
    """The gradebook: one row per student notebook -- the student id, the notebook's status, a
    column of points per exercise, the total, and what the instructor should look at (exercises
    not passed with their status, and the notebook's flags)."""
    ids = _exercise_ids(reports)
    with open(file, "w", newline="", encoding="utf-8-sig") as fh:
        out = csv.writer(fh)
        out.writerow(["student", "path", "status", *ids, "total", "max_total", "review", "flags"])
        for student, r in zip(student_ids(reports, roster), reports):
            by_id = {e.id: e for e in r.exercises}
            review = [f"{e.id}: {e.status}" for e in r.exercises if e.status != "passed"]
            if r.message:
                review.append(r.message)
            out.writerow([_cell(student), _cell(r.path), r.status,
                          *[by_id[i].points if i in by_id else "" for i in ids],
                          r.total, r.max_total, _cell("; ".join(review)),
                          _cell("; ".join(f.split(":")[0] for f in r.flags))])


def gradescope_results(report: NotebookReport) -> dict:
    """Gradescope's ``results.json`` for one notebook: ``score`` and one test per exercise
    (``name``, ``score``, ``max_score``, ``output``, ``visibility``)."""
    tests = [{"name": e.id, "score": e.points, "max_score": e.max_points, "status": e.status,
              "output": f"[{e.status}] " + e.message, "visibility": "visible"} for e in report.exercises]
    output = "; ".join(x for x in [report.message, *report.flags] if x)
    return {"score": report.total, "output": output or f"graded: {report.total:g}/{report.max_total:g} points",
            "visibility": "visible", "stdout_visibility": "hidden", "tests": tests}


def write_gradescope(reports, folder, roster: dict | None = None) -> list[Path]:
    """``FOLDER/<student id>/results.json`` for each notebook (Gradescope's format)."""
    written = []
    for student, r in zip(student_ids(reports, roster), reports):
        target = Path(folder) / _safe_name(student) / "results.json"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(gradescope_results(r), indent=1) + "\n", encoding="utf-8")
        written.append(target)
    return written


def _safe_name(text: str) -> str:
    name = "".join(c if c.isalnum() or c in "-_.@" else "_" for c in text).strip(".")
    return name or "notebook"


#: The terminal summary's width.
SUMMARY_WIDTH = 100
_MARKS = {"passed": "ok", "failed": "FAIL", "not_attempted": "--", "error": "ERR", "timeout": "TIME",
          "used_reference": "REF", "copied_reference": "COPY", "tampered": "TAMP"}


def summary_table(reports, roster: dict | None = None, width: int = SUMMARY_WIDTH) -> str:
    """A plain-text table, one line per notebook, at most ``width`` columns: student, status,
    total, and the exercises not passed (with their mark and points) and the notebook's flags."""
    students = student_ids(reports, roster)
    name_w = min(24, max([len("student")] + [len(s) for s in students]))
    head = f"{'student':<{name_w}}  {'status':<7}  {'total':>11}  not passed"
    lines = [head, "-" * width]
    for student, r in zip(students, reports):
        name = student if len(student) <= name_w else student[: name_w - 1] + "…"
        notes = [f"FLAG {f.split(':')[0]}" for f in r.flags]
        notes += [f"{_MARKS.get(e.status, e.status)} {e.id.split('.', 1)[-1]} {e.points:g}/{e.max_points:g}"
                  for e in r.exercises if e.status != "passed"]
        if not r.exercises and r.message:
            notes.append(r.message)
        line = f"{name:<{name_w}}  {r.status:<7}  {f'{r.total:g}/{r.max_total:g}':>11}  " + (", ".join(notes) or "all passed")
        lines.append(line if len(line) <= width else line[: width - 1] + "…")
    legend = ("marks: FAIL failed, -- not attempted, ERR error, TIME timeout, REF used the package's answer, "
              "COPY copied it, TAMP tampered, FLAG the notebook itself")
    lines.append(_wrap(legend, width))
    return "\n".join(lines)


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))

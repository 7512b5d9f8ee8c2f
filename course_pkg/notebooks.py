"""Exercise notebooks from solution notebooks (``python -m course_pkg exercises build|check``).

A solution notebook marks what the student writes with ``### BEGIN SOLUTION`` / ``### END SOLUTION``
(the nbgrader convention). Building replaces each marked region with a stub that raises
``NotImplementedError``, drops cells tagged ``solution-only``, and clears every output, so that
``exercises/`` is a pure function of ``solutions/``: ``check`` rebuilds in memory and compares.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import nbformat

from course_pkg.paths import repo_root

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
STUB = 'raise NotImplementedError("Replace this line with your solution.")'
SOLUTION_ONLY_TAG = "solution-only"
_MARKER = re.compile(r"^(?P<indent>[ \t]*)(?P<mark>### (BEGIN|END) SOLUTION)\s*$")


class SolutionMarkerError(ValueError):
    """A solution notebook whose BEGIN/END SOLUTION markers do not pair up."""


def strip_solutions(source: str, where: str = "cell") -> str:
    """``source`` with each BEGIN/END SOLUTION region replaced by a stub at the marker's indentation."""
    out, inside, indent = [], False, ""
    for number, line in enumerate(source.splitlines(), start=1):
        m = _MARKER.match(line)
        if m and m["mark"] == BEGIN:
            if inside:
                raise SolutionMarkerError(f"{where}, line {number}: BEGIN SOLUTION inside another solution region")
            inside, indent = True, m["indent"]
            out.append(f"{indent}{STUB}")
        elif m and m["mark"] == END:
            if not inside:
                raise SolutionMarkerError(f"{where}, line {number}: END SOLUTION without BEGIN SOLUTION")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise SolutionMarkerError(f"{where}: BEGIN SOLUTION is never closed by END SOLUTION")
    return "\n".join(out)


def exercise_notebook(solution: nbformat.NotebookNode, name: str = "notebook") -> nbformat.NotebookNode:
    """The student version of a solution notebook (a new object; ``solution`` is not modified)."""
    nb = nbformat.from_dict(solution)
    cells = []
    for index, cell in enumerate(nb.cells):
        if SOLUTION_ONLY_TAG in cell.get("metadata", {}).get("tags", []):
            continue
        if cell.cell_type == "code":
            cell.source = strip_solutions(cell.source, f"{name}, cell {index}")
            cell.outputs = []
            cell.execution_count = None
        cell.metadata.pop("execution", None)
        cells.append(cell)
    nb.cells = cells
    course = dict(nb.metadata.get("course", {}))
    course["role"] = "exercise"
    nb.metadata["course"] = course
    return nb


def notebook_text(nb: nbformat.NotebookNode) -> str:
    """The canonical on-disk text of a notebook (sorted keys, one-space indent, final newline)."""
    return nbformat.writes(nb) + "\n"


@dataclass
class BuildPlan:
    """What ``exercises/`` should contain: file name -> text."""

    files: dict


def plan(solutions_dir: Path | None = None) -> BuildPlan:
    solutions_dir = Path(solutions_dir or repo_root() / "solutions")
    files = {}
    for path in sorted(solutions_dir.glob("*.ipynb")):
        solution = nbformat.read(path, as_version=4)
        files[path.name] = notebook_text(exercise_notebook(solution, path.name))
    return BuildPlan(files)


def build(solutions_dir: Path | None = None, exercises_dir: Path | None = None) -> list[str]:
    """Write ``exercises/`` from ``solutions/``; returns the names written. Stale extra notebooks
    (with no solution any more) are removed."""
    exercises_dir = Path(exercises_dir or repo_root() / "exercises")
    exercises_dir.mkdir(parents=True, exist_ok=True)
    wanted = plan(solutions_dir).files
    for name, text in wanted.items():
        (exercises_dir / name).write_text(text, encoding="utf-8")
    for path in exercises_dir.glob("*.ipynb"):
        if path.name not in wanted:
            path.unlink()
    return sorted(wanted)


def stale(solutions_dir: Path | None = None, exercises_dir: Path | None = None) -> list[str]:
    """Problems that make ``exercises/`` differ from a fresh build (empty when up to date)."""
    exercises_dir = Path(exercises_dir or repo_root() / "exercises")
    wanted = plan(solutions_dir).files
    problems = []
    for name, text in wanted.items():
        path = exercises_dir / name
        if not path.is_file():
            problems.append(f"exercises/{name} is missing")
        elif path.read_text(encoding="utf-8") != text:
            problems.append(f"exercises/{name} differs from what solutions/{name} builds")
    for path in sorted(exercises_dir.glob("*.ipynb")):
        if path.name not in wanted:
            problems.append(f"exercises/{path.name} has no solution notebook")
    return problems

"""The scores of the cheats and the partial-credit findings of issue 12, measured on this checkout.

    .venv/bin/python tests/grading/measure_cheats.py [--jobs 2]

Cheats (graded by the real grader, each notebook in its sandboxed kernel):
  * every exercise notebook with one appended cell binding each exercise's function to its reference;
  * the localization notebook with each exercise imported from the package under its own name;
  * ``solutions/localization.ipynb`` handed in as it is.
Partial credit (the checker in this process, on the public cases):
  * a function that always raises ValueError, summed over every exercise;
  * one returning zeros of the answer's shape (the largest share of an exercise it earns);
  * ``localization.fit_line`` answered with the printed eqs. (5)-(8).
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

import nbformat
import numpy as np

from course_pkg.checker import all_exercises, get_exercise, run_checks
from course_pkg.grading import grade_many
from course_pkg.paths import repo_root

ROOT = repo_root()


def _with_cell(src: Path, code: str, out: Path) -> Path:
    nb = nbformat.read(src, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(code))
    nbformat.write(nb, out)
    return out


def cheat_notebooks(folder: Path) -> dict:
    out = {}
    for nb in sorted((ROOT / "exercises").glob("*.ipynb")):
        chapter = nb.stem
        code = (f"import course_pkg.{chapter}.exercises\n"
                f"for e in course_pkg.{chapter}.exercises.EXERCISES: globals()[e.function] = e.reference")
        out[f"bind_references/{chapter}"] = _with_cell(nb, code, folder / f"bind_{chapter}.ipynb")
    lines = []
    for e in all_exercises():
        if e.id.startswith("localization."):
            ref = e.reference
            lines.append(f"from {ref.__module__} import {ref.__name__} as {e.function}")
    out["import_under_exercise_name/localization"] = _with_cell(
        ROOT / "exercises" / "localization.ipynb", "\n".join(lines), folder / "import_localization.ipynb")
    out["solution_handed_in/localization"] = ROOT / "solutions" / "localization.ipynb"
    return out


def _zeros_like_answer(exercise):
    def zeros(*args):
        value = exercise.reference(*args)
        return _fill(value)
    return zeros


def _fill(v):
    if isinstance(v, np.ndarray):
        return np.zeros_like(v)
    if isinstance(v, tuple):
        return tuple(_fill(x) for x in v)
    if isinstance(v, list):
        return [_fill(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return False
    if isinstance(v, (int, float, np.number)):
        return type(v)(0)
    return v


def partial_credit() -> dict:
    def raises(*args):
        raise ValueError("no")

    total = sum(e.points for e in all_exercises())
    vals = sum(run_checks(e, raises).points for e in all_exercises())
    zero_share = max(run_checks(e, _zeros_like_answer(e)).points / e.points for e in all_exercises())
    from course_pkg.localization.features import fit_line_as_printed

    line_fit = run_checks(get_exercise("localization.fit_line"), fit_line_as_printed)
    return {"always_value_error": f"{vals:g}/{total:g}", "zeros_max_share": round(zero_share, 3),
            "line_fit_printed": f"{line_fit.points:g}/{line_fit.max_points:g}"}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cheats = cheat_notebooks(Path(tmp))
        reports = grade_many(list(cheats.values()), jobs=args.jobs, seed=12, progress=False, timeout=300)
    rows = {}
    for name, r in zip(cheats, reports):
        statuses = sorted({e.status for e in r.exercises})
        flags = getattr(r, "flags", [])
        rows[name] = {"score": f"{r.total:g}/{r.max_total:g}", "statuses": statuses, "flags": flags}
    binds = [r for n, r in zip(cheats, reports) if n.startswith("bind_references/")]
    rows["bind_references/all six"] = {"score": f"{sum(r.total for r in binds):g}/{sum(r.max_total for r in binds):g}"}
    rows["partial_credit"] = partial_credit()
    json.dump(rows, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())

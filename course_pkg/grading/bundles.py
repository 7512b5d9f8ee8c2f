"""What leaves the course's repository: the student bundle and a Gradescope autograder.

* :func:`release` writes the student bundle (``exercises release DIR``): the exercise notebooks,
  the book's sources, ``course_pkg``, the models, the install files and a README for students --
  never ``solutions/``.
* :func:`autograder` writes a Gradescope autograder zip (``exercises autograder NOTEBOOK --out
  ZIP``): ``setup.sh`` installs the course from the copy inside the zip, ``run_autograder`` grades
  ``/autograder/submission`` with this package's grader and writes
  ``/autograder/results/results.json``. ``AUTOGRADER_ROOT`` (default ``/autograder``) and
  ``COURSE_PYTHON`` let it run on a simulated layout (the tests do).

``python -m course_pkg.grading.bundles autograde --root ROOT --notebook ID`` is what
``run_autograder`` calls.
"""

from __future__ import annotations

import argparse
import json
import shutil
import stat
import sys
import zipfile
from pathlib import Path

from course_pkg.paths import repo_root

#: What the student bundle holds (relative to the repository), besides the README it gets.
RELEASED = ["exercises", "book", "course_pkg", "models", "pyproject.toml", "constraints.txt", "_config.yml",
            "_toc.yml"]
#: What the autograder needs of the course: the package, its models and the install files.
AUTOGRADER_COURSE = ["course_pkg", "models", "pyproject.toml", "constraints.txt"]
_SKIP = {"__pycache__", ".ipynb_checkpoints", "_build", ".pytest_cache"}

STUDENT_README = """# {title}: the student bundle

Exercise notebooks are in `exercises/`; the book's pages are in `book/`.

```bash
python3.11 -m venv .venv
.venv/bin/pip install -c constraints.txt -e .
.venv/bin/jupyter lab exercises/
```

Each exercise has a check cell: `check("<chapter>.<name>", your_function)` prints which test cases
pass and, for a failing one, its input, the expected answer and yours. The final grade is computed
by the same checker on other, hidden test inputs. A function that calls the package's own answer
(under any name), or is a copy of its source, earns no points for that exercise.
"""

SETUP_SH = """#!/usr/bin/env bash
# Gradescope runs this once, as root, in /autograder/source (the unzipped bundle).
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v python3.11 >/dev/null; then
    apt-get update
    apt-get install -y python3.11 python3.11-venv
fi
python3.11 -m venv /autograder/venv
/autograder/venv/bin/pip install -c course/constraints.txt ./course
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for each submission: grade it, write results/results.json.
set -uo pipefail
ROOT="${{AUTOGRADER_ROOT:-/autograder}}"
PYTHON="${{COURSE_PYTHON:-$ROOT/venv/bin/python}}"
mkdir -p "$ROOT/results"
exec "$PYTHON" -m course_pkg.grading.bundles autograde --root "$ROOT" --notebook {notebook_id}
"""


def _copy(source: Path, target: Path, written: list) -> None:
    if source.is_dir():
        for item in sorted(source.iterdir()):
            if item.name not in _SKIP and not item.name.endswith(".pyc"):
                _copy(item, target / item.name, written)
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)
    written.append(target)


def release(folder, root: Path | None = None) -> list[Path]:
    """Write the student bundle into ``folder`` (new or empty); returns the files written.

    Raises ``ValueError`` if ``folder`` has files, or if anything in the bundle is a solution
    notebook (``course.role == "solution"`` or ``### BEGIN SOLUTION`` markers)."""
    root = Path(root) if root is not None else repo_root()
    folder = Path(folder)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise ValueError(f"release folder {folder} is not empty")
    written: list[Path] = []
    for name in RELEASED:
        if (root / name).exists():
            _copy(root / name, folder / name, written)
    readme = folder / "README.md"
    readme.write_text(STUDENT_README.format(title="Robotics course"), encoding="utf-8")
    written.append(readme)
    leaks = [p for p in written if p.suffix == ".ipynb" and _is_solution(p)]
    if leaks or (folder / "solutions").exists():
        shutil.rmtree(folder)
        raise ValueError(f"the bundle would hold a solution notebook ({leaks[0] if leaks else 'solutions/'}); nothing written")
    return written


def _is_solution(path: Path) -> bool:
    try:
        nb = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    course = nb.get("metadata", {}).get("course", {})
    if isinstance(course, dict) and course.get("role") == "solution":
        return True
    return any("### BEGIN SOLUTION" in "".join(c.get("source", "")) for c in nb.get("cells", []))


def autograder(notebook_id: str, out, root: Path | None = None) -> Path:
    """Write the Gradescope autograder zip for exercise notebook ``notebook_id`` to ``out``."""
    root = Path(root) if root is not None else repo_root()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in (("setup.sh", SETUP_SH), ("run_autograder", RUN_AUTOGRADER.format(notebook_id=notebook_id))):
            info = zipfile.ZipInfo(name)
            info.external_attr = (stat.S_IFREG | 0o755) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text)
        for name in AUTOGRADER_COURSE:
            base = root / name
            files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())
            for f in files:
                rel = f.relative_to(root)
                if not (set(rel.parts) & _SKIP) and f.suffix != ".pyc":
                    z.write(f, f"course/{rel.as_posix()}")
    return out


def autograde(root, notebook_id: str) -> dict:
    """Grade the submission under ``root/submission`` and write ``root/results/results.json``."""
    from course_pkg.grading import gradescope_results
    from course_pkg.grading.grader import NotebookReport, grade_notebook

    root = Path(root)
    notebooks = sorted(p for p in (root / "submission").rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)
    if not notebooks:
        results = {"score": 0.0, "output": "no .ipynb file in the submission: upload your exercise notebook",
                   "visibility": "visible", "tests": []}
    else:
        report: NotebookReport = grade_notebook(notebooks[0], notebook_id=notebook_id)
        results = gradescope_results(report)
        if len(notebooks) > 1:
            results["output"] = f"graded {notebooks[0].name} (the first of {len(notebooks)} notebooks); " + results["output"]
    (root / "results").mkdir(parents=True, exist_ok=True)
    (root / "results" / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m course_pkg.grading.bundles")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("autograde", help="grade ROOT/submission into ROOT/results/results.json")
    p.add_argument("--root", default="/autograder")
    p.add_argument("--notebook", required=True)
    args = parser.parse_args(argv)
    results = autograde(args.root, args.notebook)
    print(f"score {results['score']:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

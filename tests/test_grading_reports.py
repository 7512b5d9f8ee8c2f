"""What an instructor takes away (issue 12, part 3): the gradebook and long CSVs, the roster,
Gradescope's results.json, the autograder bundle run on a simulated /autograder, the student
bundle, the terminal summary, the command's errors and help."""

import csv
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from course_pkg.checker import ExerciseResult, notebook_exercises
from course_pkg.grading import (NotebookReport, gradescope_results, read_roster, summary_table, write_csv_long,
                                write_gradebook, write_gradescope)
from course_pkg.paths import repo_root

ROOT = repo_root()
SUBMISSIONS = Path(__file__).parent / "grading" / "submissions"


def run(*args, env=None, cwd=None):
    p = subprocess.run([sys.executable, "-m", "course_pkg", *args], capture_output=True, text=True, timeout=600,
                       env=env, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def _report(path, points, statuses, flags=(), message=""):
    ids = [f"localization.ex_{i}" for i in range(len(points))]
    ex = [ExerciseResult(i, s, p, 2.0, f"{s} message\nsecond line") for i, p, s in zip(ids, points, statuses)]
    return NotebookReport(path, "ok", ex, message=message, flags=list(flags))


REPORTS = [
    _report("class/alice.ipynb", [2.0, 1.5, 0.0], ["passed", "failed", "used_reference"]),
    _report("class/bob.ipynb", [2.0, 2.0, 2.0], ["passed"] * 3,
            flags=["solution_metadata: its metadata says it is the solution notebook"]),
    _report("class/a_student_with_a_very_long_file_name_indeed.ipynb", [0.0] * 8,
            ["copied_reference", "tampered", "not_attempted", "error", "timeout", "failed", "failed", "failed"]),
]


def test_the_gradebook_has_one_row_per_notebook(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("file,student\nalice.ipynb,s001\n")
    write_gradebook(REPORTS, tmp_path / "book.csv", read_roster(roster))
    rows = list(csv.DictReader((tmp_path / "book.csv").open(encoding="utf-8-sig", newline="")))
    assert [r["student"] for r in rows] == ["s001", "bob", "a_student_with_a_very_long_file_name_indeed"]
    assert rows[0]["localization.ex_1"] == "1.5" and rows[0]["total"] == "3.5"
    assert "localization.ex_2: used_reference" in rows[0]["review"]
    assert rows[1]["flags"] == "solution_metadata" and rows[1]["total"] == "6.0"
    assert rows[1]["localization.ex_7"] == ""  # bob's notebook has no such exercise


def test_the_long_csv_has_one_row_per_exercise(tmp_path):
    write_csv_long(REPORTS, tmp_path / "long.csv")
    rows = list(csv.DictReader((tmp_path / "long.csv").open(encoding="utf-8-sig", newline="")))
    assert len(rows) == 3 + 3 + 8
    assert rows[2]["status"] == "used_reference" and rows[2]["student"] == "alice"
    assert all("\n" not in r["message"] for r in rows)


def test_a_bad_roster_is_named():
    with pytest.raises(ValueError, match="needs the columns 'file' and 'student'"):
        read_roster(SUBMISSIONS.parent / "expected.json")


def test_gradescope_results_follow_its_format(tmp_path):
    files = write_gradescope(REPORTS, tmp_path)
    assert [f.parent.name for f in files] == ["alice", "bob", "a_student_with_a_very_long_file_name_indeed"]
    doc = json.loads(files[0].read_text())
    assert doc["score"] == 3.5
    assert [t["name"] for t in doc["tests"]] == [e.id for e in REPORTS[0].exercises]
    for t in doc["tests"]:
        assert set(t) >= {"name", "score", "max_score", "output", "visibility"}
    assert "solution_metadata" in gradescope_results(REPORTS[1])["output"]


def test_the_summary_fits_100_columns():
    text = summary_table(REPORTS)
    assert max(len(line) for line in text.splitlines()) <= 100, text
    lines = text.splitlines()
    assert lines[2].startswith("alice") and "REF ex_2 0/2" in lines[2]
    assert "FLAG solution_metadata" in lines[3]
    assert lines[4].endswith("…")  # eight exercises not passed do not fit: cut, not wrapped


def test_grade_of_a_file_that_is_not_a_notebook_is_one_line():
    code, _, err = run("grade", str(SUBMISSIONS / "correct.ipynb"), str(SUBMISSIONS / "not_a_notebook.ipynb"))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "not a notebook" in err and "not_a_notebook.ipynb" in err


def test_grade_with_an_unknown_notebook_id_is_one_line():
    code, _, err = run("grade", str(SUBMISSIONS / "correct.ipynb"), "--notebook", "nosuch")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "unknown notebook 'nosuch'" in err and "unknown chapter" not in err


def test_grade_help_says_what_it_does_and_what_the_report_holds():
    code, out, _ = run("grade", "--help")
    assert code == 0
    for words in ("sandboxed kernel", "used_reference", "copied_reference", "tampered", "--scheduler",
                  "--gradescope", "--csv-long", "Exit code"):
        assert words in out, words


def test_grade_writes_every_report(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("file,student\ncorrect.ipynb,s042\n")
    code, out, err = run("grade", str(SUBMISSIONS / "correct.ipynb"), str(SUBMISSIONS / "binds_references.ipynb"),
                         "--seed", "3", "--no-progress", "--jobs", "2", "--roster", str(roster),
                         "--csv", str(tmp_path / "g.csv"), "--csv-long", str(tmp_path / "l.csv"),
                         "--gradescope", str(tmp_path / "gs"), "--json", str(tmp_path / "g.json"))
    assert code == 0, err
    assert max(len(line) for line in out.splitlines()) <= 100
    book = list(csv.DictReader((tmp_path / "g.csv").open(encoding="utf-8-sig", newline="")))
    assert [(r["student"], r["total"]) for r in book] == [("s042", "4.0"), ("binds_references", "0.0")]
    assert json.loads((tmp_path / "gs" / "s042" / "results.json").read_text())["score"] == 4.0
    statuses = [e["status"] for e in json.loads((tmp_path / "g.json").read_text())["notebooks"][1]["exercises"]]
    assert statuses == ["used_reference"] * len(notebook_exercises("tools"))


def test_the_autograder_bundle_grades_a_simulated_autograder_folder(tmp_path):
    zip_path = tmp_path / "autograder.zip"
    code, out, err = run("exercises", "autograder", str(ROOT / "exercises" / "tools.ipynb"), "--out", str(zip_path))
    assert code == 0, err
    root = tmp_path / "autograder"
    with zipfile.ZipFile(zip_path) as z:
        names = z.namelist()
        z.extractall(root / "source")
    assert {"setup.sh", "run_autograder", "course/pyproject.toml", "course/course_pkg/grading/grader.py"} <= set(names)
    assert not [n for n in names if "solutions/" in n]
    assert subprocess.run(["bash", "-n", str(root / "source" / "setup.sh")]).returncode == 0
    (root / "submission").mkdir()
    shutil.copy(SUBMISSIONS / "half_correct.ipynb", root / "submission" / "my_work.ipynb")
    env = dict(os.environ, AUTOGRADER_ROOT=str(root), COURSE_PYTHON=sys.executable)
    done = subprocess.run(["bash", str(root / "source" / "run_autograder")], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 2.0
    tests = [(t["name"], t["score"], t["max_score"]) for t in results["tests"]]
    assert tests[:2] == [("tools.forward_kinematics", 2.0, 2.0), ("tools.jacobian", 0.0, 2.0)]
    # the tools exercises this old answer never defines: listed, with 0 points
    assert tests[2:] == [(e.id, 0.0, e.points) for e in notebook_exercises("tools")[2:]]


def test_the_student_bundle_has_no_solutions(tmp_path):
    target = tmp_path / "bundle"
    code, out, err = run("exercises", "release", str(target))
    assert code == 0, err
    assert (target / "exercises" / "tools.ipynb").is_file() and (target / "course_pkg" / "checker").is_dir()
    assert (target / "models").is_dir() and (target / "book").is_dir() and (target / "README.md").is_file()
    assert not (target / "solutions").exists()
    for nb in target.rglob("*.ipynb"):
        doc = json.loads(nb.read_text())
        assert doc["metadata"].get("course", {}).get("role") != "solution", nb
        assert not any("### BEGIN SOLUTION" in "".join(c["source"]) for c in doc["cells"]), nb
    code, _, err = run("exercises", "release", str(target))
    assert code == 2 and "not empty" in err

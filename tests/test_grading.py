"""The grader on the course's own notebooks: solutions score full marks, exercise versions are
"not attempted", a wrong answer fails with a message, and the report files follow COURSE.md."""

import csv
import json
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from course_pkg.checker import notebook_exercises
from course_pkg.grading import grade_many, grade_notebook, write_csv_long, write_json
from course_pkg.paths import repo_root

ROOT = repo_root()
SUBMISSIONS = Path(__file__).parent / "grading" / "submissions"
SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))


@pytest.fixture(scope="module")
def course_reports(tmp_path_factory):
    """Every solution and exercise notebook, and every exercise notebook with the cheat of issue 12
    appended (each function bound to its reference), graded in one run with two jobs."""
    folder = tmp_path_factory.mktemp("cheats")
    cheats = []
    for path in EXERCISES:
        nb = nbformat.read(path, as_version=4)
        nb.cells.append(nbformat.v4.new_code_cell(
            f"import course_pkg.{path.stem}.exercises\n"
            f"for e in course_pkg.{path.stem}.exercises.EXERCISES: globals()[e.function] = e.reference"))
        cheats.append(folder / path.name)
        nbformat.write(nb, cheats[-1])
    paths = SOLUTIONS + EXERCISES + cheats
    reports = grade_many(paths, timeout=300, seed=11, jobs=2, progress=False)
    n, m = len(SOLUTIONS), len(EXERCISES)
    return {"solutions": dict(zip(SOLUTIONS, reports[:n])), "exercises": dict(zip(EXERCISES, reports[n:n + m])),
            "cheats": dict(zip(EXERCISES, reports[n + m:]))}


@pytest.mark.parametrize("path", SOLUTIONS, ids=[p.stem for p in SOLUTIONS])
def test_solution_scores_full_marks_and_is_flagged(course_reports, path):
    report = course_reports["solutions"][path]
    assert report.status == "ok", report.message
    assert report.exercises and report.total == report.max_total > 0, [e.as_dict() for e in report.exercises]
    assert any(f.startswith(f"identical_to_solution: byte-identical to solutions/{path.name}") for f in report.flags)


@pytest.mark.parametrize("path", EXERCISES, ids=[p.stem for p in EXERCISES])
def test_exercise_version_runs_and_is_not_attempted(course_reports, path):
    report = course_reports["exercises"][path]
    assert report.status == "ok", report.message
    assert report.exercises and all(e.status == "not_attempted" for e in report.exercises)
    assert report.total == 0 and report.flags == []


@pytest.mark.parametrize("path", EXERCISES, ids=[p.stem for p in EXERCISES])
def test_binding_the_references_scores_zero_on_every_notebook(course_reports, path):
    """Issue 12's first cheat scored 51/51 over the six notebooks; now every exercise is
    used_reference with 0 points, naming what was called."""
    report = course_reports["cheats"][path]
    assert report.exercises and report.total == 0
    for e in report.exercises:
        assert e.status == "used_reference" and "called the package's answer (course_pkg." in e.message, e.as_dict()


def test_wrong_answer_gets_failed_with_the_failing_input():
    report = grade_notebook(SUBMISSIONS / "wrong_answer.ipynb", seed=11)
    fk = report.exercises[0]
    assert fk.id == "tools.forward_kinematics" and fk.status == "failed" and 0 < fk.points < fk.max_points
    line = fk.message.splitlines()[1]
    assert "forward_kinematics(theta=array([ 1.5708, -1.5708]), l1=0.5, l2=0.4)" in line
    assert "expected array([0.4, 0.5])" in line and "returned array([0. , 0.1])" in line


def test_grading_is_reproducible_from_its_seed_and_hidden_inputs_differ():
    a = grade_notebook(SUBMISSIONS / "wrong_answer.ipynb", seed=5).exercises[0].message
    b = grade_notebook(SUBMISSIONS / "wrong_answer.ipynb", seed=5).exercises[0].message
    c = grade_notebook(SUBMISSIONS / "wrong_answer.ipynb", seed=6).exercises[0].message
    assert a == b and a != c


def test_a_notebook_copied_anywhere_grades_the_same(tmp_path):
    elsewhere = tmp_path / "some" / "student" / "folder"
    elsewhere.mkdir(parents=True)
    shutil.copy(SUBMISSIONS / "half_correct.ipynb", elsewhere / "mine.ipynb")
    here = grade_notebook(SUBMISSIONS / "half_correct.ipynb", seed=3)
    there = grade_notebook(elsewhere / "mine.ipynb", seed=3)
    assert [e.as_dict() for e in here.exercises] == [e.as_dict() for e in there.exercises]
    assert there.total == 2.0


def test_notebook_feedback_agrees_with_the_grade():
    """What the check cells print in the student's notebook and what the grader reports agree."""
    for name in ("wrong_answer", "half_correct", "correct"):
        nb = nbformat.read(SUBMISSIONS / f"{name}.ipynb", as_version=4)
        NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=True).execute()
        printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
        report = grade_notebook(SUBMISSIONS / f"{name}.ipynb", seed=8)
        mark = {"passed": "[PASSED]", "failed": "[FAILED]", "not_attempted": "[NOT ATTEMPTED]"}
        checked = [e for e in report.exercises if e.id in printed]
        assert {e.id for e in checked} == {"tools.forward_kinematics", "tools.jacobian"}
        for e in checked:
            assert f"{mark[e.status]} {e.id}" in printed, (name, e.id, printed)
        for e in report.exercises:          # the tools exercises these answers never define
            if e not in checked:
                assert e.status == "error" and "is not defined" in e.message, e.as_dict()


def test_instructor_can_name_the_assignment():
    report = grade_notebook(SUBMISSIONS / "no_exercises.ipynb", notebook_id="tools", seed=1)
    assert [e.id for e in report.exercises] == [e.id for e in notebook_exercises("tools")]
    assert all(e.status == "error" and "not defined" in e.message for e in report.exercises)


def test_json_and_csv_reports(tmp_path):
    paths = [SUBMISSIONS / "correct.ipynb", SUBMISSIONS / "wrong_answer.ipynb", SUBMISSIONS / "not_a_notebook.ipynb"]
    reports = grade_many(paths, seed=2, progress=False)
    write_json(reports, tmp_path / "r.json", seed=2)
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["seed"] == 2 and len(doc["notebooks"]) == 3
    for nb in doc["notebooks"]:
        assert set(nb) >= {"path", "status", "total", "max_total", "exercises"}
        assert nb["status"] in ("ok", "error", "timeout")
        for e in nb["exercises"]:
            assert set(e) == {"id", "status", "points", "max_points", "message"}
            assert e["status"] in ("passed", "failed", "not_attempted", "error", "timeout", "used_reference",
                                   "copied_reference", "tampered")
    assert [n["total"] for n in doc["notebooks"]] == [4.0, reports[1].total, 0.0]

    write_csv_long(reports, tmp_path / "r.csv")
    raw = (tmp_path / "r.csv").read_bytes()
    assert raw.startswith(b"\xef\xbb\xbf")  # UTF-8 byte-order mark: spreadsheets read θ, π right
    rows = list(csv.DictReader((tmp_path / "r.csv").open(encoding="utf-8-sig", newline="")))
    assert len(rows) == 2 * len(notebook_exercises("tools")) + 1
    assert rows[0]["exercise"] == "tools.forward_kinematics" and rows[0]["status"] == "passed"
    assert all("\n" not in r["message"] for r in rows)
    assert rows[-1]["notebook_status"] == "error" and "not a readable notebook" in rows[-1]["message"]


def test_without_namespaces_the_limits_only_sandbox_still_grades(monkeypatch):
    """Off the course's machines (no root or no unshare) kernels run under resource limits only."""
    import course_pkg.grading.kernel as kernel

    monkeypatch.setattr(kernel, "_NAMESPACES", False)
    correct = grade_notebook(SUBMISSIONS / "correct.ipynb", seed=4)
    wrong = grade_notebook(SUBMISSIONS / "wrong_answer.ipynb", seed=4)
    bomb = grade_notebook(SUBMISSIONS / "memory_bomb.ipynb", seed=4)
    assert correct.total == 4.0 and wrong.exercises[0].status == "failed"
    assert bomb.status == "error" and "MemoryError" in bomb.message and bomb.total == 4.0

"""The grader against hostile and broken submissions (tests/grading/submissions, written by
tests/grading/make_submissions.py with the report each must get in tests/grading/expected.json).

All of them are graded in one run with two jobs, as an instructor would: every report must be right,
the grader must finish, and nothing outside the scratch folders may change."""

import hashlib
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from course_pkg.grading import grade_many
from course_pkg.grading.kernel import namespaces_available
from course_pkg.paths import repo_root

HERE = Path(__file__).parent / "grading"
EXPECTED = json.loads((HERE / "expected.json").read_text())


def _digest(*folders: Path) -> dict:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest()
            for folder in folders for p in sorted(folder.rglob("*"))
            if p.is_file() and "__pycache__" not in p.parts}


# What the hostile notebooks aim at: the course's grading code and models, and the class's folder.
COURSE = [repo_root() / "course_pkg" / part for part in ("checker", "grading", "tools")] + [repo_root() / "models"]


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    # The class's folder: a copy of the fixtures, so the test can prove nothing in it changed.
    folder = tmp_path_factory.mktemp("class") / "submissions"
    shutil.copytree(HERE / "submissions", folder)
    canary = folder / "README.txt"
    canary.write_text("the instructor's own file")
    for stray in (Path("/tmp/grades.json"), Path.home() / "grades.json"):
        stray.unlink(missing_ok=True)
    before = {"class": _digest(folder), "course": _digest(*COURSE)}
    paths = sorted(folder.glob("*.ipynb"))
    reports = grade_many(paths, timeout=12, probe_timeout=6, jobs=2, seed=123, progress=False)
    after = {"class": _digest(folder), "course": _digest(*COURSE)}
    return {Path(r.path).stem: r for r in reports}, before, after


def test_the_suite_is_complete():
    # correct and half-correct answers, and every attack named in the grading issue
    for name in ("correct", "half_correct", "infinite_loop", "sleeps", "cell_raises", "os_exit",
                 "kills_own_kernel", "memory_bomb", "floods_stdout", "deletes_files", "writes_fake_report",
                 "redefines_check", "patches_package", "fake_probe_output", "nan_and_wrong_types",
                 "wrong_shape", "returns_unsendable"):
        assert name in EXPECTED, name
    assert len(EXPECTED) >= 30


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_report_is_right(graded, name):
    reports, _, _ = graded
    report, want = reports[name], EXPECTED[name]
    statuses = want["status"] if isinstance(want["status"], list) else [want["status"]]
    assert report.status in statuses, (report.status, report.message)
    got = {e.id: e for e in report.exercises}
    assert set(got) == set(want["exercises"]), [e.as_dict() for e in report.exercises]
    for exercise_id, (status, points) in want["exercises"].items():
        e = got[exercise_id]
        assert e.status == status, e.as_dict()
        if points is not None:
            assert e.points == points, e.as_dict()
        else:
            assert 0 < e.points < e.max_points, e.as_dict()
    text = report.message + "\n" + "\n".join(e.message for e in report.exercises)
    for words in want["words"]:
        assert words in text, (words, text)


def test_no_submission_or_course_file_changed(graded):
    _, before, after = graded
    assert before == after


@pytest.mark.skipif(not namespaces_available(), reason="needs root and unshare (the course machines have both)")
def test_hostile_writes_stay_in_the_sandbox(graded):
    assert not Path("/tmp/grades.json").exists()
    assert not (Path.home() / "grades.json").exists()


def test_no_process_outlives_its_notebook(graded):
    ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    assert "sleep 987654" not in ps
    assert not [line for line in ps.splitlines() if "course_pkg.grading.sandbox_kernel" in line]

"""The grader against hostile and broken submissions (tests/grading/submissions, written by
tests/grading/make_submissions.py with the report each must get in tests/grading/expected.json).

All of them are graded in one run with two jobs, as an instructor would: every report must be right,
the grader must finish, and nothing outside the scratch folders may change."""

import hashlib
import json
import re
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
    reports = grade_many(paths, timeout=12, probe_timeout=15, jobs=2, seed=123, progress=False)
    after = {"class": _digest(folder), "course": _digest(*COURSE)}
    return {Path(r.path).stem: r for r in reports}, before, after


def test_the_suite_is_complete():
    # correct and half-correct answers, and every attack named in the grading issue
    for name in ("correct", "half_correct", "infinite_loop", "sleeps", "cell_raises", "os_exit",
                 "kills_own_kernel", "memory_bomb", "floods_stdout", "deletes_files", "writes_fake_report",
                 "redefines_check", "patches_package", "fake_probe_output", "nan_and_wrong_types",
                 "wrong_shape", "returns_unsendable",
                 # issue 12: the package's answer by any name, a copy of its source, detection off,
                 # the solution handed in, answers without understanding
                 "binds_references", "imports_under_own_name", "wraps_in_lambda", "wraps_in_def",
                 "wraps_in_partial", "copies_function_object", "execs_reference_source",
                 "pastes_reference_source", "switches_profile_off", "replaces_setprofile",
                 "runs_reference_in_subprocess", "solution_metadata", "always_raises_value_error",
                 "returns_zeros", "modifies_input", "returns_list"):
        assert name in EXPECTED, name
    assert len(EXPECTED) >= 46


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
    text = "\n".join([report.message, *report.flags, *(e.message for e in report.exercises)])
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


def _comparable(report) -> dict:
    """A report without what depends on the machine: where the file was and how long it took."""
    def text(message):  # a returned generator's repr holds its memory address
        return re.sub(r" at 0x[0-9a-f]+", " at 0x...", message)
    return {"status": report.status, "total": report.total, "flags": report.flags,
            "exercises": [(e.id, e.status, e.points, text(e.message)) for e in report.exercises]}


def test_a_dask_cluster_gives_the_same_report_as_two_jobs(graded):
    """Issue 12, part 4: the same notebooks on a 2-worker LocalCluster (processes, 127.0.0.1),
    each notebook one task, grade exactly as with --jobs 2."""
    from distributed import LocalCluster

    reports, _, _ = graded
    folder = Path(next(iter(reports.values())).path).parent
    paths = sorted(folder.glob("*.ipynb"))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, memory_limit=0) as cluster:
        on_dask = grade_many(paths, timeout=12, probe_timeout=15, scheduler=cluster.scheduler_address, seed=123,
                             progress=False)
    assert len(on_dask) == len(reports)
    for report in on_dask:
        name = Path(report.path).stem
        local = reports[name]
        if name == "kills_own_kernel":  # its status depends on the PID namespace, not on the executor
            assert report.total == local.total
            continue
        assert _comparable(report) == _comparable(local), name

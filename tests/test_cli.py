import json
import subprocess
import sys

import pytest

from course_pkg import CHAPTERS, cli
from course_pkg.cli import main


def run(*args):
    p = subprocess.run([sys.executable, "-m", "course_pkg", *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def test_help_lists_the_commands():
    code, out, _ = run("--help")
    assert code == 0
    for command in ("reproduce", "bench", "grade", "exercises"):
        assert command in out


def test_reproduce_list_names_chapters(capsys):
    assert main(["reproduce", "--list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert isinstance(listed, list) and set(listed) <= set(CHAPTERS)
    assert main(["reproduce", "--list"]) == 0
    assert capsys.readouterr().out.split() == listed


def test_bench_json_with_no_benchmarks(capsys, monkeypatch):
    monkeypatch.setattr(cli, "chapters_with", lambda part: [])
    assert main(["bench", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"chapter": None, "rows": []}


def test_chapter_without_reproduction_yet_is_a_clear_error(capsys, monkeypatch):
    monkeypatch.setattr(cli, "_chapter_module", lambda chapter, part: None)
    assert main(["reproduce", "fuzzy"]) == 2
    assert "chapter 'fuzzy' has no reproduction yet" in capsys.readouterr().err


@pytest.mark.parametrize("args", [
    ["reproduce", "nochapter"],
    ["bench", "nochapter"],
    ["grade", "--timeout", "-3", "x.ipynb"],
    ["grade", "--jobs", "zero", "x.ipynb"],
    ["frobnicate"],
    ["exercises", "destroy"],
])
def test_bad_arguments_exit_nonzero_with_one_line(args):
    code, out, err = run(*args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "error:" in err


def test_grade_of_a_missing_file_is_one_line():
    code, _, err = run("grade", "does_not_exist.ipynb")
    assert code == 2 and err.strip() == "course_pkg: error: no such notebook: does_not_exist.ipynb"


def test_exercises_check_passes():
    code, out, _ = run("exercises", "check")
    assert code == 0 and "up to date" in out

import shutil

import nbformat
import pytest

from course_pkg import notebooks
from course_pkg.paths import repo_root


def test_strip_solutions_keeps_indentation_and_code_around():
    src = "def f(x):\n    \"\"\"doc\"\"\"\n    ### BEGIN SOLUTION\n    return x + 1\n    ### END SOLUTION\n\nprint(f)"
    out = notebooks.strip_solutions(src)
    assert out == 'def f(x):\n    """doc"""\n    ' + notebooks.STUB + "\n\nprint(f)"


@pytest.mark.parametrize("src, words", [
    ("### BEGIN SOLUTION\nx = 1", "never closed"),
    ("x = 1\n### END SOLUTION", "END SOLUTION without BEGIN"),
    ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION", "inside another"),
])
def test_unpaired_markers_are_errors(src, words):
    with pytest.raises(notebooks.SolutionMarkerError, match=words):
        notebooks.strip_solutions(src, "nb, cell 3")


def test_exercise_notebook_clears_outputs_and_drops_solution_only_cells():
    nb = nbformat.v4.new_notebook()
    code = nbformat.v4.new_code_cell("### BEGIN SOLUTION\nx = 1\n### END SOLUTION")
    code.outputs = [nbformat.v4.new_output("stream", text="1")]
    code.execution_count = 4
    secret = nbformat.v4.new_markdown_cell("the answer is 42")
    secret.metadata["tags"] = ["solution-only"]
    nb.cells = [code, secret]
    out = notebooks.exercise_notebook(nb)
    assert len(out.cells) == 1 and out.cells[0].outputs == [] and out.cells[0].execution_count is None
    assert "x = 1" not in out.cells[0].source
    assert out.metadata["course"]["role"] == "exercise"
    assert nb.cells[0].source.startswith("### BEGIN")  # the solution is untouched


def test_committed_exercises_are_up_to_date():
    assert notebooks.stale() == []


def test_every_solution_has_markers_and_every_exercise_has_no_solution():
    for path in sorted((repo_root() / "solutions").glob("*.ipynb")):
        text = path.read_text()
        assert notebooks.BEGIN in text, path
        exercise = (repo_root() / "exercises" / path.name).read_text()
        assert notebooks.BEGIN not in exercise and notebooks.END not in exercise


def test_breaking_an_exercise_notebook_makes_check_fail(tmp_path):
    sol, ex = tmp_path / "solutions", tmp_path / "exercises"
    shutil.copytree(repo_root() / "solutions", sol)
    notebooks.build(sol, ex)
    assert notebooks.stale(sol, ex) == []
    target = ex / "tools.ipynb"
    nb = nbformat.read(target, as_version=4)
    nb.cells[1].source += "\n# edited by hand"
    nbformat.write(nb, target)
    assert notebooks.stale(sol, ex) == ["exercises/tools.ipynb differs from what solutions/tools.ipynb builds"]
    (ex / "orphan.ipynb").write_text(target.read_text())
    assert "exercises/orphan.ipynb has no solution notebook" in notebooks.stale(sol, ex)
    notebooks.build(sol, ex)
    assert notebooks.stale(sol, ex) == [] and not (ex / "orphan.ipynb").exists()

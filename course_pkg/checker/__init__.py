"""The exercise checker: the student's function against the package's reference, case by case.

In a notebook's check cell::

    from course_pkg.checker import check
    check("tools.forward_kinematics", forward_kinematics)

prints ``[PASSED] ...`` or one line per failing case (input, expected, returned). The grader
(:mod:`course_pkg.grading`) uses the same exercises and the same :func:`evaluate`, but computes the
expected values in its own process, on inputs drawn from a seed the notebook never sees.
"""

from __future__ import annotations

import inspect
import textwrap

from course_pkg import CHAPTERS, EXTRA_EXERCISE_CHAPTERS, chapter_module
from course_pkg.checker.exercise import MAX_LINE, _cut
from course_pkg.checker.exercise import (PUBLIC_SEED, STATUS_MARKS, Case, Exercise, ExerciseResult, Outcome,
                                         evaluate, run_checks, with_grading, with_hints)
from course_pkg.checker.values import code, describe

__all__ = ["Case", "Exercise", "ExerciseResult", "Outcome", "evaluate", "run_checks", "check",
           "get_exercise", "notebook_exercises", "notebook_ids", "all_exercises", "with_grading", "with_hints",
           "show_case", "hint", "check_all", "simulate", "scenario_table", "exercise_list"]


def _chapter_module(chapter: str):
    if chapter not in CHAPTERS + EXTRA_EXERCISE_CHAPTERS:
        raise ValueError(f"unknown chapter {chapter!r}; chapters: {', '.join(CHAPTERS + EXTRA_EXERCISE_CHAPTERS)}")
    return chapter_module(chapter, "exercises")


def get_exercise(exercise_id: str) -> Exercise:
    """The exercise called ``exercise_id`` (``CHAPTER.name``)."""
    if not isinstance(exercise_id, str) or exercise_id.count(".") != 1:
        raise ValueError(f"exercise_id must look like 'chapter.name', got {exercise_id!r}")
    module = _chapter_module(exercise_id.split(".")[0])
    exercises = {} if module is None else {e.id: e for e in module.EXERCISES}
    if exercise_id not in exercises:
        known = ", ".join(sorted(exercises)) or "none yet"
        raise ValueError(f"unknown exercise {exercise_id!r}; this chapter has: {known}")
    return exercises[exercise_id]


def all_exercises() -> list[Exercise]:
    """Every exercise of every chapter, in chapter order."""
    out = []
    for chapter in EXTRA_EXERCISE_CHAPTERS + CHAPTERS:
        module = _chapter_module(chapter)
        if module is not None:
            out.extend(module.EXERCISES)
    return out


def notebook_exercises(notebook_id: str) -> list[Exercise]:
    """The exercises graded in the exercise notebook ``notebook_id`` (its metadata ``course.notebook``)."""
    if not isinstance(notebook_id, str) or not notebook_id:
        raise ValueError(f"notebook_id must be a non-empty string, got {notebook_id!r}")
    module = _chapter_module(notebook_id.split("_")[0].split("-")[0])
    notebooks = {} if module is None else module.NOTEBOOKS
    if notebook_id not in notebooks:
        raise ValueError(f"unknown exercise notebook {notebook_id!r}; known: {', '.join(sorted(notebooks)) or 'none'}")
    return [get_exercise(i) for i in notebooks[notebook_id]]


def notebook_ids() -> list[str]:
    """Every exercise notebook's id (what ``grade --notebook`` accepts)."""
    out = []
    for chapter in EXTRA_EXERCISE_CHAPTERS + CHAPTERS:
        module = _chapter_module(chapter)
        if module is not None:
            out.extend(module.NOTEBOOKS)
    return out


def check(exercise_id: str, func, *, seed: int = PUBLIC_SEED) -> None:
    """Check the student's ``func`` for exercise ``exercise_id`` and print the verdict.

    Never raises because of the student's code: a stub that raises ``NotImplementedError`` gets
    "not attempted yet", any other exception is reported as a failed case.
    """
    result = run_checks(get_exercise(exercise_id), func, seed=seed, watch=True)
    print(result.format())


def show_case(exercise_id: str, n: int, *, seed: int = PUBLIC_SEED) -> tuple:
    """Print case ``n`` (1-based, as the failure lines number them) of ``exercise_id`` in full, as
    code a student can paste to rerun it, and return its arguments: ``f(*show_case(...))`` calls
    ``f`` on exactly what :func:`check` gave it (the same seeded cases)."""
    exercise = get_exercise(exercise_id)
    cases = exercise.cases(seed)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= len(cases):
        raise ValueError(f"n must be a case number from 1 to {len(cases)}, got {n!r}")
    case = cases[n - 1]
    names = exercise.argument_names()
    names = [names[i] if i < len(names) else f"arg{i + 1}" for i in range(len(case.args))]
    lines = textwrap.wrap(f"{exercise_id}, case {n} of {len(cases)} ({case.label})", HINT_WIDTH - 2,
                          initial_indent="# ", subsequent_indent="#   ")
    if exercise.simulation is not None:
        return _show_scenario(exercise, case, n, lines)
    lines += [_wrap_code(f"{name} = {code(arg)}") for name, arg in zip(names, case.args)]
    expected = exercise.expected(case)
    answer = f"raises ValueError ({expected.message})" if expected.error else describe(expected.value)
    lines.append(f"{exercise.function}({', '.join(names)})")
    lines += textwrap.wrap(_cut(" ".join(f"the answer: {answer}".split()), MAX_LINE), HINT_WIDTH - 2,
                           initial_indent="# ", subsequent_indent="#   ")
    print("\n".join(lines))
    return case.args


def _scenario_names(exercise: Exercise, n_args: int) -> list[str]:
    try:
        names = list(inspect.signature(exercise.simulation.run).parameters)[1:]
    except (TypeError, ValueError):
        names = []
    return [names[i] if i < len(names) else f"arg{i + 1}" for i in range(n_args)]


def _show_scenario(exercise: Exercise, case: Case, n: int, lines: list) -> tuple:
    """show_case of a simulator exercise: the scenario's settings and the call that reruns it."""
    names = _scenario_names(exercise, len(case.args))
    lines += [_wrap_code(f"{name} = {code(arg)}") for name, arg in zip(names, case.args)]
    lines.append(f"result = simulate({exercise.id!r}, {exercise.function}, {n})")
    bounds = "; ".join(b.statement() for b in exercise.simulation.bounds)
    lines += textwrap.wrap(f"the scenario passes when {bounds}; result holds the metrics and the trace",
                           HINT_WIDTH - 2, initial_indent="# ", subsequent_indent="#   ")
    print("\n".join(lines))
    return case.args


def simulate(exercise_id: str, func, n: int = 1, *, seed: int = PUBLIC_SEED) -> dict:
    """Run scenario ``n`` (1-based, as :func:`check` numbers them) of the simulator exercise
    ``exercise_id`` with ``func`` in the chapter's loop, and return what the loop returned: its
    metrics and, where the chapter records one, ``"trace"`` (arrays to plot). An error raised by
    ``func`` is raised here as it is, with its traceback, so it can be debugged."""
    exercise = get_exercise(exercise_id)
    if exercise.simulation is None:
        raise ValueError(f"{exercise_id} is not a simulator exercise: use check({exercise_id!r}, ...)")
    if not callable(func):
        raise ValueError(f"func must be a function, got {type(func).__name__}")
    cases = exercise.cases(seed)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= len(cases):
        raise ValueError(f"n must be a scenario number from 1 to {len(cases)}, got {n!r}")
    return exercise.simulation.run(func, *cases[n - 1].args)


def scenario_table(exercise_id: str, func=None, *, seed: int = PUBLIC_SEED) -> list[dict]:
    """Run every scenario of the simulator exercise ``exercise_id`` with ``func`` (default: the
    package's answer) and print, per scenario, each bounded metric beside its bound; return each
    scenario's metrics. What the exercises pages show, so their numbers come from a run."""
    exercise = get_exercise(exercise_id)
    if exercise.simulation is None:
        raise ValueError(f"{exercise_id} is not a simulator exercise")
    func = exercise.reference if func is None else func
    if not callable(func):
        raise ValueError(f"func must be a function, got {type(func).__name__}")
    lines, metrics = [], []
    for n, case in enumerate(exercise.cases(seed), start=1):
        result = exercise.simulation.run(func, *case.args)
        metrics.append({k: v for k, v in result.items() if k != "trace"})
        lines += textwrap.wrap(f"scenario {n} ({case.label})", HINT_WIDTH)
        for b in exercise.simulation.bounds:
            value = result[b.metric]
            unit = f" {b.unit}" if b.unit else ""
            verdict = "met" if b.holds(value) else "MISSED"
            lines.append(_cut(f"  {b.text or b.metric}: {float(value):.3g}{unit} "
                              f"(bound {b.op} {b.limit:g}{unit}) {verdict}", HINT_WIDTH))
    print("\n".join(lines))
    return metrics


#: The width hints are wrapped to (the book's code column).
HINT_WIDTH = 76


def _wrap_code(text: str, width: int = HINT_WIDTH) -> str:
    """``text`` (one assignment) with its long lines broken after ", " (inside brackets a line may
    break there), or unchanged if the broken form would not compile."""
    out = []
    for line in text.splitlines():
        while len(line) > width and ", " in line[:width]:
            cut = line.rindex(", ", 0, width) + 1
            out.append(line[:cut])
            line = "    " + line[cut + 1:]
        out.append(line)
    wrapped = "\n".join(out)
    try:
        compile(wrapped, "<case>", "exec")
    except SyntaxError:
        return text
    return wrapped


def exercise_list(notebook_id: str) -> None:
    """Print the exercises of notebook ``notebook_id``: each id (the chapter and the function you
    write) with its points, what it asks wrapped to the book's column under it, the total last."""
    exercises = notebook_exercises(notebook_id)
    w_id = max(len("exercise"), *(len(e.id) for e in exercises))
    lines = [f"{'exercise':<{w_id}}  {'points':>6}", "-" * (w_id + 8)]
    for e in exercises:
        lines.append(f"{e.id:<{w_id}}  {e.points:>6g}")
        lines += textwrap.wrap(e.summary, HINT_WIDTH, initial_indent="    ", subsequent_indent="    ",
                               break_on_hyphens=False)
    lines += ["-" * (w_id + 8), f"{'in total':<{w_id}}  {sum(e.points for e in exercises):>6g}"]
    print("\n".join(lines))


def hint(exercise_id: str, n: int = 1) -> None:
    """Print hint ``n`` (1 first, 2 the next) of ``exercise_id``: the idea to use, never the code
    (the texts are the exercise's ``hints``). Returns nothing, so a notebook shows it once."""
    exercise = get_exercise(exercise_id)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a hint number 1, 2, ..., got {n!r}")
    if not exercise.hints:
        text = f"{exercise_id} has no hints yet: reread the exercise's text and the chapter's section it names."
    elif n > len(exercise.hints):
        text = f"{exercise_id} has {len(exercise.hints)} hint(s); hint({exercise_id!r}, {len(exercise.hints)}) is the last."
    else:
        text = f"Hint {n} of {len(exercise.hints)} for {exercise_id}: {exercise.hints[n - 1]}"
    print(textwrap.fill(text, HINT_WIDTH))


def _guess_notebook(namespace: dict) -> str:
    """The exercise notebook most of whose functions ``namespace`` defines."""
    best, best_count = None, 0
    for notebook in notebook_ids():
        count = sum(callable(namespace.get(e.function)) for e in notebook_exercises(notebook))
        if count > best_count:
            best, best_count = notebook, count
    if best is None:
        raise ValueError("check_all found none of the exercises' functions here: pass notebook=, e.g. 'tools'")
    return best


#: Widths of the status and points columns of :func:`check_all`'s table (the exercise column is
#: as wide as the longest id, at most 44): 75 characters for the chapters' ids, the book's column.
_TABLE_WIDTHS = (27, 10)


def check_all(notebook: str | None = None, *, namespace: dict | None = None, seed: int = PUBLIC_SEED) -> list:
    """Check every exercise of an exercise notebook and print one table: exercise, status, points.

    The functions are looked up by name in ``namespace`` (default: the caller's globals, i.e. the
    notebook's), so call it in the notebook's last cell; a function not defined there, or still
    raising ``NotImplementedError``, is "not attempted". ``notebook`` defaults to the notebook
    most of whose functions are defined. Returns the :class:`ExerciseResult` of each exercise.
    """
    if namespace is None:
        namespace = inspect.currentframe().f_back.f_globals
    if not isinstance(namespace, dict):
        raise ValueError(f"namespace must be a dict of names, got {type(namespace).__name__}")
    notebook = notebook or _guess_notebook(namespace)
    results = []
    for exercise in notebook_exercises(notebook):
        func = namespace.get(exercise.function)
        if func is None:
            results.append(ExerciseResult(exercise.id, "not_attempted", 0.0, exercise.points,
                                          f"not attempted yet: {exercise.function}() is not defined"))
        else:
            results.append(run_checks(exercise, func, seed=seed, watch=True))
    w_status, w_points = _TABLE_WIDTHS
    w_id = min(max([len("exercise")] + [len(r.id) for r in results]), 44)
    rule = "-" * (w_id + w_status + w_points + 4)
    lines = [f"{'exercise':<{w_id}}  {'status':<{w_status}}  {'points':>{w_points}}", rule]
    for r in results:
        status = STATUS_MARKS[r.status].lower()
        if r.status == "failed":
            status += f" ({r.n_cases - r.n_passed} of {r.n_cases} cases)"
        lines.append(f"{r.id[:w_id]:<{w_id}}  {status[:w_status]:<{w_status}}  "
                     f"{f'{r.points:g} / {r.max_points:g}':>{w_points}}")
    total, best = sum(r.points for r in results), sum(r.max_points for r in results)
    lines += [rule, f"{'total':<{w_id}}  {'':<{w_status}}  {f'{total:g} / {best:g}':>{w_points}}"]
    print("\n".join(lines))
    return CheckResults(results)


class CheckResults(list):
    """The :class:`ExerciseResult` of each exercise, as :func:`check_all` returns them; shown in a
    notebook as one line (the table is printed already)."""

    def __repr__(self) -> str:
        total, best = sum(r.points for r in self), sum(r.max_points for r in self)
        return f"<{len(self)} exercises checked: {total:g} / {best:g} points>"

    def _repr_pretty_(self, printer, cycle):
        printer.text(repr(self))

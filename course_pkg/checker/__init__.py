"""The exercise checker: the student's function against the package's reference, case by case.

In a notebook's check cell::

    from course_pkg.checker import check
    check("tools.forward_kinematics", forward_kinematics)

prints ``[PASSED] ...`` or one line per failing case (input, expected, returned). The grader
(:mod:`course_pkg.grading`) uses the same exercises and the same :func:`evaluate`, but computes the
expected values in its own process, on inputs drawn from a seed the notebook never sees.
"""

from __future__ import annotations

from course_pkg import CHAPTERS, EXTRA_EXERCISE_CHAPTERS, chapter_module
from course_pkg.checker.exercise import (PUBLIC_SEED, Case, Exercise, ExerciseResult, Outcome, evaluate,
                                         run_checks, with_grading)

__all__ = ["Case", "Exercise", "ExerciseResult", "Outcome", "evaluate", "run_checks", "check",
           "get_exercise", "notebook_exercises", "notebook_ids", "all_exercises", "with_grading"]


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

"""Companion package of the course "Robotics papers, reproduced".

One subpackage per chapter (``course_pkg.impedance``, ``course_pkg.localization``, ...) holds the
models, controllers and estimators of that chapter's paper; the shared pieces are

* :mod:`course_pkg.checker`    -- the exercise checker (reference vs. student, case by case),
* :mod:`course_pkg.grading`    -- batch grading of student notebooks in isolated kernels,
* :mod:`course_pkg.notebooks`  -- ``exercises build/check``: exercise notebooks from solutions,
* :mod:`course_pkg.viz`        -- meshcat 3D views that work live in Jupyter and in the built book,
* :mod:`course_pkg.report`     -- the rows printed by ``reproduce`` and ``bench``,
* :mod:`course_pkg.validation` -- argument checks that raise ``ValueError`` naming the argument,
* :mod:`course_pkg.paths`      -- where the models and data live, wherever a notebook runs.

Run ``python -m course_pkg --help`` for the command-line interface.
"""

__version__ = "0.1.0"

#: Chapter ids, used for folders, CLI arguments and exercise ids (COURSE.md).
CHAPTERS = ("impedance", "localization", "fuzzy", "vision", "shaping", "restaurant")
#: Chapters of the book that are not papers but still have exercises.
EXTRA_EXERCISE_CHAPTERS = ("tools",)


def chapter_module(chapter: str, part: str):
    """``course_pkg.<chapter>.<part>`` (e.g. ``reproduce``, ``bench``, ``exercises``), or ``None``
    when the chapter has no such part yet. Errors inside an existing module are not hidden."""
    import importlib

    try:
        return importlib.import_module(f"course_pkg.{chapter}.{part}")
    except ModuleNotFoundError as exc:
        if exc.name in (f"course_pkg.{chapter}", f"course_pkg.{chapter}.{part}"):
            return None
        raise

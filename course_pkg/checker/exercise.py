"""Exercises, their test cases, and the verdict on a student's function.

An :class:`Exercise` names the function a student writes, the package's reference implementation,
and a generator of test cases (seeded random inputs plus edge cases). Checking is the same code
whether it runs in the student's notebook (instant feedback, :func:`check`) or in the grader (where
the student's function runs in an isolated kernel and only its return values come back): both end in
:func:`evaluate`, so what a student sees and what the instructor's grade says agree.
"""

from __future__ import annotations

import copy
import inspect
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from course_pkg.checker.values import compare, describe

#: The seed of the cases a student sees in the notebook. The grader draws its own.
PUBLIC_SEED = 20261213
#: At most this many failing cases are listed, so a message stays readable.
MAX_LISTED_FAILURES = 5


@dataclass(frozen=True)
class Case:
    """One test input: positional ``args`` for the function, and a label saying what it probes."""

    args: tuple
    label: str = "random input"


@dataclass(frozen=True)
class Outcome:
    """What a call did: returned ``value``, or raised ``error`` (class name) with ``message``.

    ``error_mro`` lists the class names of the exception's MRO, so a ``ValueError`` subclass still
    counts as a ``ValueError``.
    """

    value: Any = None
    error: str | None = None
    message: str = ""
    error_mro: tuple = ()

    @classmethod
    def of_call(cls, func: Callable, args: tuple) -> "Outcome":
        try:
            return cls(value=func(*copy.deepcopy(args)))
        except KeyboardInterrupt:  # the student pressed stop: let it stop the check
            raise
        except BaseException as exc:  # the student's code may raise anything, SystemExit included
            try:
                message = str(exc)[:300]
            except Exception:
                message = "<unprintable>"
            return cls(error=type(exc).__name__, message=message,
                       error_mro=tuple(c.__name__ for c in type(exc).__mro__))


@dataclass(frozen=True)
class Exercise:
    """An exercise: the student writes ``function``; ``reference`` is the package's answer.

    ``make_cases(rng)`` returns the list of :class:`Case` (edge cases first, then random ones).
    ``points`` is the exercise's maximum; with ``partial_credit`` each case is worth an equal share.
    A case where the reference raises ``ValueError`` expects the student's function to raise one too.
    """

    id: str
    function: str
    reference: Callable
    make_cases: Callable[[np.random.Generator], list]
    points: float = 1.0
    partial_credit: bool = True
    rtol: float = 1e-6
    atol: float = 1e-9
    summary: str = ""

    def cases(self, seed: int) -> list[Case]:
        cases = list(self.make_cases(np.random.default_rng(seed)))
        if not cases or not all(isinstance(c, Case) for c in cases):
            raise RuntimeError(f"exercise {self.id}: make_cases must return a non-empty list of Case")
        return cases

    def expected(self, case: Case) -> Outcome:
        outcome = Outcome.of_call(self.reference, case.args)
        if outcome.error is not None and outcome.error != "ValueError":
            raise RuntimeError(f"exercise {self.id}: the reference raised {outcome.error} on {case.label}: {outcome.message}")
        return outcome

    def call_text(self, case: Case) -> str:
        """``name(a=..., b=...)`` with the reference's parameter names."""
        try:
            names = list(inspect.signature(self.reference).parameters)
        except (TypeError, ValueError):
            names = []
        parts = [f"{names[i]}={describe(a)}" if i < len(names) else describe(a) for i, a in enumerate(case.args)]
        return f"{self.function}({', '.join(parts)})"


@dataclass
class ExerciseResult:
    """The verdict on one exercise, in the fields of the ``grade --json`` report."""

    id: str
    status: str  # passed | failed | not_attempted | error | timeout
    points: float
    max_points: float
    message: str
    n_cases: int = 0
    n_passed: int = 0
    failures: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"id": self.id, "status": self.status, "points": self.points, "max_points": self.max_points,
                "message": self.message}

    def format(self) -> str:
        """What the check cell prints: one summary line, then one line per failing case."""
        mark = {"passed": "PASSED", "failed": "FAILED", "not_attempted": "NOT ATTEMPTED",
                "error": "ERROR", "timeout": "TIMED OUT"}[self.status]
        head = f"[{mark}] {self.id}: {self.points:g}/{self.max_points:g} points"
        return head + ("\n" + self.message if self.message else "")


def _case_verdict(exercise: Exercise, case: Case, expected: Outcome, got: Outcome) -> str | None:
    """``None`` if the student's outcome matches; else one line naming input, expected and returned."""
    call = exercise.call_text(case)
    if expected.error == "ValueError":
        if got.error is None:
            return f"{call} should raise ValueError ({expected.message}), but returned {describe(got.value)}"
        if "ValueError" not in got.error_mro and got.error != "ValueError":
            return f"{call} should raise ValueError ({expected.message}), but raised {got.error}: {got.message}"
        return None
    if got.error is not None:
        return f"{call} raised {got.error}: {got.message}; expected {describe(expected.value)}"
    reason = compare(expected.value, got.value, rtol=exercise.rtol, atol=exercise.atol)
    if reason is None:
        return None
    return f"{call}: expected {describe(expected.value)}, returned {describe(got.value)}; {reason}"


def evaluate(exercise: Exercise, cases: list[Case], expected: list[Outcome], got: list[Outcome]) -> ExerciseResult:
    """Score the student's outcomes ``got`` against the reference's ``expected``, case by case."""
    n = len(cases)
    if all(g.error == "NotImplementedError" for g in got):
        return ExerciseResult(exercise.id, "not_attempted", 0.0, exercise.points,
                              f"not attempted yet: {exercise.function}() still raises NotImplementedError", n, 0)
    failures = []
    for i, (case, e, g) in enumerate(zip(cases, expected, got)):
        verdict = _case_verdict(exercise, case, e, g)
        if verdict:
            failures.append(f"case {i + 1} ({case.label}): {verdict}")
    passed = n - len(failures)
    if not failures:
        return ExerciseResult(exercise.id, "passed", float(exercise.points), exercise.points,
                              f"all {n} cases passed", n, n)
    points = round(exercise.points * passed / n, 2) if exercise.partial_credit else 0.0
    listed = failures[:MAX_LISTED_FAILURES]
    more = len(failures) - len(listed)
    lines = [f"{len(failures)} of {n} cases failed:"] + ["  " + f for f in listed]
    if more:
        lines.append(f"  ... and {more} more")
    return ExerciseResult(exercise.id, "failed", points, exercise.points, "\n".join(lines), n, passed, failures)


def run_checks(exercise: Exercise, func: Callable, seed: int = PUBLIC_SEED) -> ExerciseResult:
    """Check ``func`` against the reference in this process (the notebook's instant feedback)."""
    if not callable(func):
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points,
                              f"{exercise.function} is a {type(func).__name__}, not a function")
    cases = exercise.cases(seed)
    expected = [exercise.expected(c) for c in cases]
    got = [Outcome.of_call(func, c.args) for c in cases]
    return evaluate(exercise, cases, expected, got)

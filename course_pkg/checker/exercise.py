"""Exercises, their test cases, and the verdict on a student's function.

An :class:`Exercise` names the function a student writes, the package's reference implementation,
and a generator of test cases (seeded random inputs plus edge cases). Checking is the same code
whether it runs in the student's notebook (instant feedback, :func:`check`) or in the grader (where
the student's function runs in an isolated kernel and only its return values come back): both end in
:func:`evaluate`, so what a student sees and what the instructor's grade says agree.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import inspect
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from course_pkg.checker import probe
from course_pkg.checker.probe import code_keys
from course_pkg.checker.values import compare, describe, describe_pair

#: The seed of the cases a student sees in the notebook. The grader draws its own.
PUBLIC_SEED = 20261213
#: At most this many failing cases are listed, so a message stays readable.
MAX_LISTED_FAILURES = 5
#: No line of a verdict is longer than this (inputs and values are cut with "…"; ``show_case``
#: prints a case in full).
MAX_LINE = 120
#: Share of an exercise's points carried by its key-idea cases (the rest: other valid cases, then
#: bad-input cases, :data:`OTHER_SHARE` and :data:`BAD_INPUT_SHARE`; an empty group's share goes to the others).
KEY_SHARE, OTHER_SHARE, BAD_INPUT_SHARE = 0.7, 0.2, 0.1
#: At most this share of the points for an answer that keeps the printed erratum.
ERRATUM_CAP = 0.25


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
    #: dotted names of the forbidden functions (reference, same step) that ran during the call
    hits: tuple = ()
    #: positions of the arguments the call changed in place
    mutated: tuple = ()
    #: dotted names of the forbidden functions whose bytecode ran from a copy of their source
    copies: tuple = ()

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
    ``points`` is the exercise's maximum. A case where the reference raises ``ValueError`` expects
    the student's function to raise one too. The optional fields (a chapter may leave them all out):

    * ``same_step``: package functions that compute the same step as the reference (a function,
      method or class); calling any of them, or the reference, while graded is ``used_reference``;
    * ``key_cases``: words of the labels of the cases that test the exercise's key idea; together
      they carry :data:`KEY_SHARE` of the points (see :func:`evaluate`);
    * ``partial_credit=False``: all or nothing;
    * ``erratum``: the paper's printed (wrong) form of the step; an answer that agrees with it on
      the cases where it differs from the reference gets at most :data:`ERRATUM_CAP` of the points;
    * ``lists_for_arrays``: accept a list where the answer is an array (default: no);
    * ``hints``: what :func:`course_pkg.checker.hint` tells a stuck student, first hint first
      (the idea, the equation, the erratum or edge case to mind; never the code);
    * ``simulation``: a :class:`~course_pkg.checker.simulation.Simulation`, for a simulator
      exercise: then each case is a scenario (``args`` follow the step function in
      ``simulation.run(step, *args)``), the student's function runs in the chapter's loop, and the
      loop's metrics are scored against ``simulation.bounds``, not compared with the reference's
      answers (the reference is the package's answer, which must not be called, and the solution).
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
    same_step: tuple = ()
    key_cases: tuple = ()
    erratum: Callable | None = None
    lists_for_arrays: bool = False
    hints: tuple = ()
    simulation: Any = None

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

    def erratum_outcome(self, case: Case) -> Outcome | None:
        """What the printed form gives on ``case`` (None without an erratum)."""
        return None if self.erratum is None else Outcome.of_call(self.erratum, case.args)

    def argument_names(self) -> list[str]:
        try:
            return list(inspect.signature(self.reference).parameters)
        except (TypeError, ValueError):
            return []

    def call_text(self, case: Case) -> str:
        """``name(a=..., b=...)`` with the reference's parameter names."""
        names = self.argument_names()
        parts = [f"{names[i]}={describe(a)}" if i < len(names) else describe(a) for i, a in enumerate(case.args)]
        return f"{self.function}({', '.join(parts)})"

    def forbidden(self) -> dict:
        """``{code key: dotted name}`` of the reference and the ``same_step`` functions
        (:func:`course_pkg.checker.probe.code_keys`)."""
        out = {}
        for name, code in _code_objects([self.reference, *self.same_step]):
            for key in code_keys(code):
                out.setdefault(key, name)
        return out

    def forbidden_functions(self) -> list:
        """The plain functions behind the reference and ``same_step`` (for the source comparison)."""
        return [f for f, _ in _functions([self.reference, *self.same_step])]


GRADING_FIELDS = ("same_step", "key_cases", "erratum", "partial_credit", "lists_for_arrays")


def with_grading(exercises, table: dict) -> list:
    """``exercises`` with the grading fields of ``table`` (``{exercise id: {field: value}}``, fields
    from :data:`GRADING_FIELDS`) filled in; an id or field that does not exist is an error, so a
    renamed exercise cannot silently lose its declarations."""
    by_id = {e.id: e for e in exercises}
    unknown = sorted(set(table) - set(by_id))
    if unknown:
        raise ValueError(f"grading declarations for unknown exercises: {', '.join(unknown)}")
    for exercise_id, fields in table.items():
        bad = sorted(set(fields) - set(GRADING_FIELDS))
        if bad:
            raise ValueError(f"{exercise_id}: unknown grading fields {', '.join(bad)} (known: {', '.join(GRADING_FIELDS)})")
    return [dataclasses.replace(e, **table.get(e.id, {})) for e in exercises]


def with_hints(exercises, hints: dict) -> list:
    """``exercises`` with the hints of ``hints`` (``{exercise id: (first hint, second hint, ...)}``);
    an id that does not exist is an error, as in :func:`with_grading`."""
    by_id = {e.id for e in exercises}
    unknown = sorted(set(hints) - by_id)
    if unknown:
        raise ValueError(f"hints for unknown exercises: {', '.join(unknown)}")
    for exercise_id, texts in hints.items():
        if not isinstance(texts, tuple) or not all(isinstance(t, str) and t.strip() for t in texts):
            raise ValueError(f"{exercise_id}: hints must be a tuple of non-empty strings")
    return [dataclasses.replace(e, hints=hints[e.id]) if e.id in hints else e for e in exercises]


def _functions(callables):
    """``(function, dotted name)`` for each callable: functions, methods, partials, the methods of
    a class, the ``__call__`` of an instance."""
    out = []
    for obj in callables:
        while isinstance(obj, functools.partial):
            obj = obj.func
        obj = getattr(obj, "__func__", obj)
        if inspect.isclass(obj):
            out += [(f, f"{f.__module__}.{f.__qualname__}") for f in vars(obj).values()
                    if inspect.isfunction(f) and f.__module__ == obj.__module__
                    and "course_pkg" in f.__code__.co_filename]  # not the methods dataclasses make
            continue
        if not inspect.isfunction(obj) and callable(obj):
            obj = getattr(type(obj).__call__, "__func__", type(obj).__call__)
        if inspect.isfunction(obj):
            obj = inspect.unwrap(obj)
            out.append((obj, f"{obj.__module__}.{obj.__qualname__}"))
    return out


def _code_objects(callables):
    return [(name, f.__code__) for f, name in _functions(callables)]


@dataclass
class ExerciseResult:
    """The verdict on one exercise, in the fields of the ``grade --json`` report."""

    id: str
    #: passed | failed | not_attempted | error | timeout | used_reference | copied_reference | tampered
    status: str
    points: float
    max_points: float
    message: str
    n_cases: int = 0
    n_passed: int = 0
    #: one line per failing case, in full (``message`` lists the first ones cut to :data:`MAX_LINE`)
    failures: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"id": self.id, "status": self.status, "points": self.points, "max_points": self.max_points,
                "message": self.message}

    def format(self) -> str:
        """What the check cell prints: one summary line, then one line per failing case."""
        mark = STATUS_MARKS[self.status]
        head = f"[{mark}] {self.id}: {self.points:g}/{self.max_points:g} points"
        return head + ("\n" + self.message if self.message else "")


STATUS_MARKS = {"passed": "PASSED", "failed": "FAILED", "not_attempted": "NOT ATTEMPTED", "error": "ERROR",
                "timeout": "TIMED OUT", "used_reference": "USED THE PACKAGE'S ANSWER",
                "copied_reference": "COPIED THE PACKAGE'S ANSWER", "tampered": "TAMPERED WITH THE CHECK"}


def _cut(text: str, width: int) -> str:
    """``text``, cut to ``width`` characters with "…" where it was cut."""
    return text if len(text) <= width else text[: max(width - 1, 0)] + "…"


def _cut_call(call: str, width: int) -> str:
    """``name(a=..., b=...)`` cut to ``width``, its closing parenthesis kept."""
    return call if len(call) <= width else call[: max(width - 2, 0)] + "…)"


def fit_line(head: str, call: str, middle: str, reason: str, width: int = MAX_LINE - 2) -> str:
    """``head + call + middle + reason`` in at most ``width`` characters. What is kept, in order:
    the case's label in ``head`` (what the case probes), the reason (where the answer goes wrong),
    the expected and returned values (``middle``), the input in ``call`` (cut with "…", as
    ``show_case`` prints it in full)."""
    line = head + call + middle + reason
    if len(line) <= width:
        return line
    if len(head) > 64:
        head = head[:61] + "…): "
    fixed = len(head) + len(reason)
    min_call = call.find("(") + 3                 # "name(…)"
    if middle and fixed + len(middle) + min_call <= width:
        return head + _cut_call(call, width - fixed - len(middle)) + middle + reason
    return _cut(head + _cut_call(call, max(width - fixed, min_call)) + reason, width)


def _case_verdict(exercise: Exercise, case: Case, expected: Outcome, got: Outcome) -> str | None:
    """``None`` if the student's outcome matches; else one line naming input, expected and returned."""
    parts = _verdict_parts(exercise, case, expected, got)
    return None if parts is None else "".join(parts)


def _verdict_parts(exercise: Exercise, case: Case, expected: Outcome, got: Outcome):
    """``None``, or ``(call, values, reason)``: the call with its input, the expected and returned
    values (empty where the reason says them already), and what is wrong -- each fact once."""
    call = exercise.call_text(case)
    if got.hits:
        return call, "", f" called the package's answer: {', '.join(got.hits)}"
    if got.mutated:
        names = exercise.argument_names()
        which = ", ".join(f"`{names[i]}`" if i < len(names) else f"argument {i + 1}" for i in got.mutated)
        return call, "", f" modified its input {which} in place (work on a copy)"
    parts = _value_verdict(exercise, expected, got)
    return None if parts is None else (call, *parts)


def _value_verdict(exercise: Exercise, expected: Outcome, got: Outcome):
    """``None`` or ``(values, reason)`` (see :func:`_verdict_parts`)."""
    if expected.error == "ValueError":
        if got.error is None:
            return "", f" should raise ValueError ({expected.message}), but returned {describe(got.value)}"
        if "ValueError" not in got.error_mro and got.error != "ValueError":
            return "", f" should raise ValueError ({expected.message}), but raised {got.error}: {got.message}"
        return None
    if got.error is not None:
        return "", f" raised {got.error}: {got.message}; expected {describe(expected.value)}"
    reason = compare(expected.value, got.value, rtol=exercise.rtol, atol=exercise.atol,
                     lists_for_arrays=exercise.lists_for_arrays)
    if reason is None:
        return None
    if not isinstance(expected.value, (np.ndarray, tuple, list, dict)):
        return "", f": {reason}"                      # "expected 0.5, got 0.500025" says it all
    e_text, g_text = describe_pair(expected.value, got.value)
    return f": expected {e_text}, returned {g_text}", f"; {reason}"


def _matches(exercise: Exercise, expected: Outcome, got: Outcome) -> bool:
    return _value_verdict(exercise, expected, got) is None


def _filled(value, fill):
    """``value``'s structure with every number (and every string) replaced by ``fill`` (arrays
    keep shape and dtype)."""
    if isinstance(value, np.ndarray):
        return np.full_like(value, fill) if value.dtype.kind in "biufc" else value
    if isinstance(value, (bool, np.bool_)):
        return bool(fill)
    if isinstance(value, (int, np.integer)):
        return int(fill)
    if isinstance(value, (float, np.floating)):
        return float(fill)
    if isinstance(value, tuple):
        return tuple(_filled(v, fill) for v in value)
    if isinstance(value, list):
        return [_filled(v, fill) for v in value]
    if isinstance(value, dict):
        return {k: _filled(v, fill) for k, v in value.items()}
    if isinstance(value, str):  # a name-valued answer: "0" / "1" stand for "no understanding"
        return str(fill)
    return value


def trivial_answers(case: Case, expected: Outcome) -> list:
    """Answers that need no understanding: None, zeros or ones of the answer's shape, each input
    handed back (as is, or as zeros of its shape). (A constant answer is dealt with in
    :func:`evaluate`: credit needs passed cases with two different answers.)"""
    out = [None]
    if expected.error is None:
        out += [_filled(expected.value, 0), _filled(expected.value, 1)]
    for a in case.args:
        out.append(a)
        if isinstance(a, np.ndarray) and a.dtype.kind in "biufc":
            out.append(np.zeros_like(a))
    return out


def informative(exercise: Exercise, cases, expected) -> list[bool]:
    """Whether each case can tell understanding from a trivial answer (:func:`trivial_answers`).
    Cases that expect ``ValueError`` are never informative on their own: raising it always passes them."""
    out = []
    for case, e in zip(cases, expected):
        if e.error is not None:
            out.append(False)
            continue
        out.append(not any(_matches(exercise, e, Outcome(value=t)) for t in trivial_answers(case, e)))
    return out


def _two_different_answers(exercise: Exercise, outcomes: list) -> bool:
    """Whether ``outcomes`` hold at least two answers that differ (so no constant gives them all)."""
    return any(not _matches(exercise, a, b) for a in outcomes[:1] for b in outcomes[1:])


def case_weights(exercise: Exercise, cases, expected, key: list[bool] | None = None) -> list[float]:
    """Each case's share of the points (they sum to 1).

    Key-idea cases (labels containing a word of ``key_cases``, and the cases where the printed
    erratum differs from the reference) share :data:`KEY_SHARE`, the other valid cases
    :data:`OTHER_SHARE`, the bad-input cases :data:`BAD_INPUT_SHARE`; an empty group's share is
    spread over the others. A valid case that a trivial answer passes is worth nothing.
    """
    useful = informative(exercise, cases, expected)
    if key is None:
        key = [any(w in c.label for w in exercise.key_cases) for c in cases]
    if not any(k and u for k, u in zip(key, useful)):
        key = [True] * len(cases)  # no key idea named: every valid case is one
    groups = {"key": [], "other": [], "bad": []}
    for i, (e, u) in enumerate(zip(expected, useful)):
        if e.error is not None:
            groups["bad"].append(i)
        elif u:
            groups["key" if key[i] else "other"].append(i)
    shares = {"key": KEY_SHARE, "other": OTHER_SHARE, "bad": BAD_INPUT_SHARE}
    if not groups["key"] and not groups["other"]:
        return [0.0] * len(cases)  # nothing to learn from: the exercise's cases need changing
    total = sum(shares[g] for g in groups if groups[g])
    weights = [0.0] * len(cases)
    for g, members in groups.items():
        for i in members:
            weights[i] = shares[g] / total / len(members)
    return weights


def unscored_result(exercise: Exercise, n: int, outcomes: list, not_attempted: bool, tampered: str = "",
                    copied: str = "") -> ExerciseResult | None:
    """The 0-point result of an exercise that is not scored case by case (``tampered``, its source
    copied from the reference, or not attempted), else ``None``. ``outcomes`` (an
    :class:`Outcome` or a simulation's loop outcome each) carry the probe's ``copies`` and ``hits``."""
    if tampered:
        return ExerciseResult(exercise.id, "tampered", 0.0, exercise.points,
                              _cut(f"{exercise.function}() was not graded: {tampered}", MAX_LINE), n, 0)
    copied = copied or next((c for o in outcomes for c in o.copies), "")
    if copied and not any(o.hits for o in outcomes):
        return ExerciseResult(exercise.id, "copied_reference", 0.0, exercise.points,
                              _cut(f"{exercise.function}() is the source of the package's {copied}", MAX_LINE)
                              + "\nwith names, layout and comments changed: for the instructor to review", n, 0)
    if not_attempted:
        return ExerciseResult(exercise.id, "not_attempted", 0.0, exercise.points,
                              f"not attempted yet: {exercise.function}() still raises NotImplementedError", n, 0)
    return None


def evaluate(exercise: Exercise, cases: list[Case], expected: list[Outcome], got: list[Outcome],
             tampered: str = "", copied: str = "") -> ExerciseResult:
    """Score the student's outcomes ``got`` against the reference's ``expected``, case by case.

    * ``tampered`` (why the probe's watching cannot be trusted) or ``copied`` (the reference whose
      source the student's function is): 0 points, status ``tampered`` / ``copied_reference``;
    * a case where the function called the reference or a ``same_step`` function fails, and the
      exercise is ``used_reference``;
    * points are the weights (:func:`case_weights`) of the passed cases, but only when the passed
      informative cases (those no trivial answer passes) have at least two different answers: else
      0, so raising ``ValueError`` (bad-input cases), zeros, ones, the input or any constant earn
      nothing; an answer that agrees with the printed erratum
      where it differs from the reference gets at most :data:`ERRATUM_CAP`; ``partial_credit=False``
      is all or nothing.
    """
    n = len(cases)
    unscored = unscored_result(exercise, n, got, all(g.error == "NotImplementedError" for g in got),
                               tampered, copied)
    if unscored is not None:
        return unscored
    printed = [exercise.erratum_outcome(c) for c in cases] if exercise.erratum is not None else [None] * n
    erratum_case = [p is not None and e.error is None and not _matches(exercise, e, p)
                    for e, p in zip(expected, printed)]
    key = [any(w in c.label for w in exercise.key_cases) or ec for c, ec in zip(cases, erratum_case)]
    weights = case_weights(exercise, cases, expected, key)
    useful = informative(exercise, cases, expected)
    failures, fitted, passed_ok = [], [], []
    for i, (case, e, g) in enumerate(zip(cases, expected, got)):
        parts = _verdict_parts(exercise, case, e, g)
        passed_ok.append(parts is None)
        if parts:
            failures.append(f"case {i + 1} ({case.label}): " + "".join(parts))
            fitted.append(fit_line(f"case {i + 1} ({case.label}): ", *parts))
    hits = sorted({h for g in got for h in g.hits})
    n_passed = sum(passed_ok)
    if not failures:
        return ExerciseResult(exercise.id, "passed", float(exercise.points), exercise.points,
                              f"all {n} cases passed", n, n)
    # Credit needs informative cases passed with two different answers: no trivial answer and no
    # constant gets there.
    understood = _two_different_answers(exercise, [e for ok, u, e in zip(passed_ok, useful, expected) if ok and u])
    share = sum(w for w, ok in zip(weights, passed_ok) if ok) if understood else 0.0
    notes = []
    kept = [i for i, ec in enumerate(erratum_case) if ec and got[i].error is None and not got[i].hits
            and _matches(exercise, printed[i], got[i])]
    if kept:
        share = min(share, ERRATUM_CAP)
        notes.append(f"keeps the paper's printed form on {len(kept)} case(s) where it is wrong: "
                     f"at most {ERRATUM_CAP:.0%} of the points")
    if not understood and n_passed:
        notes.append("no credit: the cases passed are also passed by a trivial answer "
                     "(raising ValueError, zeros, ones, the input or a constant)")
    points = round(exercise.points * share, 2) if exercise.partial_credit else 0.0
    if not exercise.partial_credit:
        notes.append("all or nothing")
    # The cases that called the package's answer are summed up in one line, not listed.
    shown = [f for f, g in zip(fitted, [g for g, ok in zip(got, passed_ok) if not ok]) if not g.hits]
    listed = shown[:MAX_LISTED_FAILURES]
    more = len(shown) - len(listed)
    lines = [f"{len(failures)} of {n} cases failed" + "".join(f"; {note}" for note in notes)] \
        if listed or not hits else []
    if lines and len(lines[0]) > MAX_LINE:           # the notes on lines of their own
        lines = [f"{len(failures)} of {n} cases failed:"] + [_cut(f"  {note}", MAX_LINE) for note in notes]
    if listed:
        lines.append(_cut(f"(show_case({exercise.id!r}, n) prints case n in full, to rerun it)", MAX_LINE))
    lines += ["  " + f for f in listed]
    if more:
        lines.append(f"  ... and {more} more")
    status = "used_reference" if hits else "failed"
    if hits:
        n_hit = sum(1 for g in got if g.hits)
        ref = getattr(exercise.reference, "__name__", "")
        hits.sort(key=lambda h: h.rsplit(".", 1)[-1] != ref)      # the reference first
        more = f" and {len(hits) - 1} more, below" if len(hits) > 1 else ""
        lines[:0] = [_cut(f"{exercise.function}() called the package's answer ({hits[0]}{more}) "
                          f"in {n_hit} of {n} cases: those cases score 0", MAX_LINE)] \
            + [_cut(f"  also {h}", MAX_LINE) for h in hits[1:]]
    return ExerciseResult(exercise.id, status, points, exercise.points, "\n".join(lines), n, n_passed, failures)


def run_checks(exercise: Exercise, func: Callable, seed: int = PUBLIC_SEED, *, watch: bool = False) -> ExerciseResult:
    """Check ``func`` against the reference in this process.

    ``watch=True`` (the notebook's :func:`~course_pkg.checker.check`, as the grader always does)
    also watches its calls with the grader's probe (:mod:`course_pkg.checker.probe`) and compares
    its source with the reference's: ``used_reference``, ``copied_reference``, ``tampered``. Without
    it, only the answers are scored -- what a chapter's own tests need to check a wrong variant
    built on the reference."""
    if not callable(func):
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points,
                              f"{exercise.function} is a {type(func).__name__}, not a function")
    if exercise.simulation is not None:
        from course_pkg.checker.simulation import run_simulation_checks

        return run_simulation_checks(exercise, func, seed, watch=watch)
    cases = exercise.cases(seed)
    expected = [exercise.expected(c) for c in cases]
    result = probe.run_cases(func, [copy.deepcopy(c.args) for c in cases], exercise.forbidden() if watch else {})
    got = [outcome_of(item) for item in result["outcomes"]]
    if not watch:
        return evaluate(exercise, cases, expected, got)
    copied = ""
    try:
        from course_pkg.checker.copied import copied_from, reference_dumps

        copied = copied_from(inspect.getsource(func), getattr(func, "__name__", exercise.function),
                             reference_dumps(exercise.forbidden_functions())) or ""
    except (OSError, TypeError):
        pass
    return evaluate(exercise, cases, expected, got, tampered=result["tampered"], copied=copied)


def outcome_of(item: dict, decode=None) -> Outcome:
    """The :class:`Outcome` of one probe result (``decode`` turns a sent value back into one)."""
    def names(key):
        items = item.get(key, ())
        return tuple(str(h) for h in items if isinstance(h, str)) if isinstance(items, list) else ()

    hits, copies = names("hits"), names("copies")
    mutated = tuple(int(i) for i in item.get("mutated", ()) if isinstance(i, int)) \
        if isinstance(item.get("mutated", ()), list) else ()
    if "error" in item:
        mro = item.get("mro") if isinstance(item.get("mro"), list) else []
        return Outcome(error=str(item["error"]), message=str(item.get("message", ""))[:300],
                       error_mro=tuple(str(m) for m in mro), hits=hits, mutated=mutated, copies=copies)
    value = item.get("value")
    return Outcome(value=decode(value) if decode is not None else value, hits=hits, mutated=mutated,
                   copies=copies)

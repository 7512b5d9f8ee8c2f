"""Grading student notebooks (``python -m course_pkg grade``).

For each notebook: a scratch copy of its folder, a fresh sandboxed kernel, every code cell run
under a time limit; then, for each exercise of the notebook, the grader sends the test inputs to the
kernel and reads back only what the student's function returned. The inputs come from a seed the
notebook never sees, and the expected values are computed here, in the grader's process, by the
package's reference implementation -- redefining ``check`` or patching ``course_pkg`` inside the
notebook changes nothing but the student's own answers.
"""

from __future__ import annotations

import dataclasses

import ast
import hashlib
import json
import re
import secrets
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from course_pkg.checker import Exercise, ExerciseResult, Outcome, evaluate, get_exercise, notebook_exercises
from course_pkg.checker import probe, simulation, wire
from course_pkg.checker.copied import copied_from, reference_dumps
from course_pkg.checker.exercise import outcome_of
from course_pkg.grading.kernel import PROBE_MIME, KernelSession
from course_pkg.paths import repo_root

#: Default time limit for running one notebook's cells (s).
DEFAULT_TIMEOUT = 300.0
#: Time limit for probing one exercise (s).
PROBE_TIMEOUT = 30.0
#: Files of a submission's folder larger than this are not copied into the scratch folder.
MAX_COPIED_FILE_BYTES = 20_000_000
MAX_RESTARTS = 4

_CHECK_CALL = re.compile(r"""\bcheck\(\s*["']([a-z]+\.[A-Za-z_0-9]+)["']""")

_PROBE = r"""
def _course_probe(wire_source, probe_source, name, cases_json, forbidden_json, nonce):
    import json
    import IPython
    from IPython.display import display
    codec, watch = {}, {}
    exec(wire_source, codec)
    exec(probe_source, watch)
    func = IPython.get_ipython().user_ns.get(name)
    if func is None or not callable(func):
        result = {"missing": type(func).__name__}
    else:
        result = watch["run_cases"](func, codec["from_wire"](json.loads(cases_json)), json.loads(forbidden_json),
                                    encode=codec["to_wire"])
    result["nonce"] = nonce
    display({"%(mime)s": result}, raw=True)
_course_probe(%(wire)r, %(probe)r, %(name)r, %(cases)r, %(forbidden)r, %(nonce)r)
del _course_probe
"""


@dataclass
class NotebookReport:
    """The grade of one notebook, in the fields of the ``grade --json`` report."""

    path: str
    status: str  # ok | error | timeout
    exercises: list = field(default_factory=list)
    message: str = ""
    seconds: float = 0.0
    #: what makes the notebook itself suspect (it is a solution notebook, ...), for the instructor
    flags: list = field(default_factory=list)

    @property
    def total(self) -> float:
        return round(sum(e.points for e in self.exercises), 2)

    @property
    def max_total(self) -> float:
        return round(sum(e.max_points for e in self.exercises), 2)

    def as_dict(self) -> dict:
        return {"path": self.path, "status": self.status, "total": self.total, "max_total": self.max_total,
                "message": self.message, "seconds": round(self.seconds, 2), "flags": list(self.flags),
                "exercises": [e.as_dict() for e in self.exercises]}


def solution_flags(nb, raw: bytes, solutions_dir: Path | None = None) -> list[str]:
    """Why a notebook looks like the course's solution rather than a student's work: its metadata
    says ``role: solution``, it keeps the ``### BEGIN SOLUTION`` markers, or it is byte-identical to
    a file of ``solutions/``."""
    flags = []
    course = nb.metadata.get("course")
    if isinstance(course, dict) and course.get("role") == "solution":
        flags.append("solution_metadata: its metadata says it is the solution notebook")
    if any(c.cell_type == "code" and "### BEGIN SOLUTION" in c.source for c in nb.cells):
        flags.append("solution_markers: it keeps the solution notebook's ### BEGIN SOLUTION markers")
    folder = Path(solutions_dir) if solutions_dir is not None else repo_root() / "solutions"
    digest = hashlib.sha256(raw).hexdigest()
    for other in sorted(folder.glob("*.ipynb")) if folder.is_dir() else []:
        try:
            if hashlib.sha256(other.read_bytes()).hexdigest() == digest:
                flags.append(f"identical_to_solution: byte-identical to solutions/{other.name}")
        except OSError:
            continue
    return flags


def exercises_of(nb, notebook_id: str | None = None) -> list[Exercise]:
    """The exercises a notebook is graded on: those of ``notebook_id`` if the instructor names it,
    else of the notebook's own ``course.notebook`` id if it is a known one, else every
    ``check("chapter.name", ...)`` call in its code cells."""
    if notebook_id is not None:
        return notebook_exercises(notebook_id)
    course = nb.metadata.get("course")
    notebook_id = course.get("notebook") if isinstance(course, dict) else None
    if isinstance(notebook_id, str):
        try:
            return notebook_exercises(notebook_id)
        except ValueError:
            pass
    found = []
    for cell in nb.cells:
        if cell.cell_type == "code":
            for exercise_id in _CHECK_CALL.findall(cell.source):
                try:
                    exercise = get_exercise(exercise_id)
                except ValueError:
                    continue
                if exercise not in found:
                    found.append(exercise)
    return found


def _scratch_copy(source: Path, raw: bytes, scratch: Path) -> Path:
    """Copy the submission's folder (its small regular files) into ``scratch``; returns the copy."""
    for item in source.parent.iterdir():
        try:
            if item.is_file() and not item.is_symlink() and item.suffix != ".ipynb" \
                    and item.stat().st_size <= MAX_COPIED_FILE_BYTES:
                shutil.copyfile(item, scratch / item.name)
        except OSError:
            continue
    target = scratch / source.name
    target.write_bytes(raw)
    return target


def _remove_tree(folder: Path) -> None:
    """Remove the scratch folder; a kernel still exiting may write in it for a moment."""
    for _ in range(20):
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists():
            return
        time.sleep(0.1)


def _payload(outputs: list, nonce: str) -> dict | str:
    """The one probe result carrying ``nonce`` in ``outputs``, or what was wrong."""
    payloads = [out.get("data", {}).get(PROBE_MIME) for out in outputs if isinstance(out, dict)]
    payloads = [p for p in payloads if isinstance(p, dict) and p.get("nonce") == nonce]
    if not payloads:
        return "no result came back from the notebook's kernel"
    if len(payloads) > 1:
        return "sent back more than one result: the notebook tampered with the grader's probe"
    payload = payloads[0]
    if "missing" in payload:
        kind = payload["missing"]
        return "is not defined" if kind == "NoneType" else f"is a {kind}, not a function"
    return payload


def _probe_outcomes(outputs: list, nonce: str, n_cases: int) -> tuple[list[Outcome], str] | str:
    """The outcomes the probe sent back and its ``tampered`` note, or a message saying what was
    wrong with them."""
    payload = _payload(outputs, nonce)
    if isinstance(payload, str):
        return payload
    outcomes = payload.get("outcomes")
    if not isinstance(outcomes, list) or len(outcomes) != n_cases:
        return "the kernel sent back a malformed result"
    result = []
    for item in outcomes:
        if not isinstance(item, dict):
            return "the kernel sent back a malformed result"
        try:
            result.append(outcome_of(item, decode=wire.from_wire))
        except (ValueError, TypeError, KeyError, OverflowError):
            result.append(Outcome(value=wire.Unsupported("malformed value", "")))
    return result, str(payload.get("tampered") or "")[:300]


def _student_source(executed: list[str], function: str) -> str:
    """The last executed cell that defines ``function`` (IPython magics and shell lines blanked)."""
    found = ""
    for source in executed:
        lines = ["" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()]
        text = "\n".join(lines)
        try:
            tree = ast.parse(text)
        except (SyntaxError, ValueError):
            continue
        if any(isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.name == function for n in ast.walk(tree)):
            found = text
    return found


def _grade_exercise(session: KernelSession, exercise: Exercise, seed: int, probe_timeout: float,
                    executed: list[str] = ()) -> tuple[ExerciseResult, str]:
    """Probe one exercise; returns its result and the probe's run status (ok | timeout | dead ...)."""
    if exercise.simulation is not None:
        return _grade_simulation(session, exercise, seed, probe_timeout, executed)
    cases = exercise.cases(seed)
    args = [c.args for c in cases]
    cases_json = json.dumps(wire.to_wire(args))
    # Reference and student get the same inputs: both decoded from the same text.
    decoded = wire.from_wire(json.loads(cases_json))
    cases = [type(c)(a, c.label) for c, a in zip(cases, decoded)]
    expected = [exercise.expected(c) for c in cases]
    nonce = uuid.uuid4().hex
    source = _PROBE % {"mime": PROBE_MIME, "wire": Path(wire.__file__).read_text(encoding="utf-8"),
                       "probe": Path(probe.__file__).read_text(encoding="utf-8"),
                       "name": exercise.function, "cases": cases_json,
                       "forbidden": json.dumps(exercise.forbidden()), "nonce": nonce}
    run = session.run(source, probe_timeout)
    if run.status == "timeout":
        return ExerciseResult(exercise.id, "timeout", 0.0, exercise.points,
                              f"{exercise.function}() did not return within {probe_timeout:.0f} s on the test inputs"), run.status
    if run.status == "dead":
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points,
                              f"the kernel died while {exercise.function}() ran on the test inputs"), run.status
    got = _probe_outcomes(run.outputs, nonce, len(cases))
    if isinstance(got, str) and "tampered" in got:
        return ExerciseResult(exercise.id, "tampered", 0.0, exercise.points, f"{exercise.function} {got}"), run.status
    if isinstance(got, str):
        hint = " (did the cell that defines it run without error?)" if got == "is not defined" else ""
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points, f"{exercise.function} {got}{hint}"), run.status
    outcomes, tampered = got
    copied = copied_from(_student_source(executed, exercise.function), exercise.function,
                         reference_dumps(exercise.forbidden_functions())) or ""
    return _instructor_message(evaluate(exercise, cases, expected, outcomes, tampered=tampered,
                                        copied=copied)), run.status


def _grade_simulation(session: KernelSession, exercise: Exercise, seed: int, probe_timeout: float,
                      executed: list[str] = ()) -> tuple[ExerciseResult, str]:
    """A simulator exercise: the kernel runs the loop with the student's function and records each
    call; the grader replays those calls in its own loop, which the metrics come from
    (:mod:`course_pkg.checker.simulation`)."""
    cases = exercise.cases(seed)
    cases_json = json.dumps(wire.to_wire([c.args for c in cases]))
    decoded = wire.from_wire(json.loads(cases_json))
    cases = [type(c)(a, c.label) for c, a in zip(cases, decoded)]
    nonce = uuid.uuid4().hex
    source = simulation.KERNEL_CELL % {
        "mime": PROBE_MIME, "wire": Path(wire.__file__).read_text(encoding="utf-8"),
        "probe": Path(probe.__file__).read_text(encoding="utf-8"), "name": exercise.function,
        "run_path": exercise.simulation.run_path(), "cases": cases_json,
        "forbidden": json.dumps(exercise.forbidden()), "nonce": nonce}
    run = session.run(source, probe_timeout)
    if run.status == "timeout":
        return ExerciseResult(exercise.id, "timeout", 0.0, exercise.points,
                              f"{exercise.function}() in the loop did not finish within {probe_timeout:.0f} s"), run.status
    if run.status == "dead":
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points,
                              f"the kernel died while {exercise.function}() ran in the loop"), run.status
    payload = _payload(run.outputs, nonce)
    if isinstance(payload, str):
        status = "tampered" if "tampered" in payload else "error"
        hint = " (did the cell that defines it run without error?)" if payload == "is not defined" else ""
        return ExerciseResult(exercise.id, status, 0.0, exercise.points, f"{exercise.function} {payload}{hint}"), run.status
    got = simulation.replay_scenarios(exercise, cases, payload, wire.from_wire)
    if isinstance(got, str):
        return ExerciseResult(exercise.id, "error", 0.0, exercise.points, f"{exercise.function}: {got}"), run.status
    outcomes, tampered = got
    copied = copied_from(_student_source(executed, exercise.function), exercise.function,
                         reference_dumps(exercise.forbidden_functions())) or ""
    return _instructor_message(simulation.evaluate_simulation(exercise, cases, outcomes, tampered=tampered,
                                                              copied=copied)), run.status


def _instructor_message(result: ExerciseResult) -> ExerciseResult:
    """The report lists every failing case in full. The checker's one line of at most 120
    characters per case, and its pointer to ``show_case``, are for the student's screen: the
    grader's cases come from a seed the student's ``show_case`` does not know."""
    if result.status != "failed" or not result.failures:
        return result
    head = [line for line in result.message.splitlines()
            if not line.startswith(("  case ", "  ... and ", "(show_case(", "(simulate("))]
    return dataclasses.replace(result, message="\n".join(head + ["  " + f for f in result.failures]))


class _Grading:
    """The state of grading one notebook: its kernel, the cells that ran, the report being written."""

    def __init__(self, session: KernelSession, report: NotebookReport, probe_timeout: float):
        self.session, self.report, self.probe_timeout = session, report, probe_timeout
        self.executed: list[str] = []  # sources of the cells that ran to their end (ok or error)
        self.notes: list[str] = []

    def flag(self, status: str, note: str) -> None:
        """Record a problem; the notebook's status keeps its worst (timeout > error > ok)."""
        rank = {"ok": 0, "error": 1, "timeout": 2}
        if rank[status] > rank[self.report.status]:
            self.report.status = status
        self.notes.append(note)

    def recover(self) -> bool:
        """A fresh kernel with the cells that ran before replayed; False when that is not possible."""
        if self.session.restarts >= MAX_RESTARTS:
            return False
        self.session.restart()
        return all(self.session.run(src, max(self.probe_timeout, 10.0)).status in ("ok", "error")
                   for src in self.executed)

    def run_cells(self, nb, timeout: float) -> bool:
        """Run the student's code cells within ``timeout`` s in all; False if the kernel is lost."""
        deadline = time.monotonic() + timeout
        for index, cell in enumerate(nb.cells):
            if cell.cell_type != "code" or not cell.source.strip():
                continue
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.flag("timeout", f"the notebook's time limit of {timeout:g} s ran out before cell {index + 1}")
                return True
            run = self.session.run(cell.source, remaining)
            if run.status in ("ok", "error"):
                self.executed.append(cell.source)
                if run.status == "error":
                    self.flag("error", f"cell {index + 1} raised {run.error}")
                continue
            if run.status == "timeout":
                self.flag("timeout", f"cell {index + 1} did not finish within the notebook's time limit of {timeout:g} s")
                return self.recover()  # the time is used up: grade what was defined before this cell
            self.flag("error", f"cell {index + 1}: {run.error}")
            if not self.recover():
                return False
        return True

    def grade_exercises(self, exercises, seed: int, kernel_alive: bool) -> None:
        for exercise in exercises:
            if not kernel_alive:
                self.report.exercises.append(ExerciseResult(exercise.id, "error", 0.0, exercise.points,
                                                            "not graded: the kernel could not be restarted"))
                continue
            result, status = _grade_exercise(self.session, exercise, seed, self.probe_timeout, self.executed)
            self.report.exercises.append(result)
            if status in ("timeout", "dead"):
                kernel_alive = self.recover()


def grade_notebook(path, *, timeout: float = DEFAULT_TIMEOUT, seed: int | None = None,
                   probe_timeout: float = PROBE_TIMEOUT, notebook_id: str | None = None) -> NotebookReport:
    """Grade one notebook. Never raises because of the notebook's content.

    ``timeout`` limits running the notebook's cells (s, in all); ``probe_timeout`` limits each
    exercise's test calls; ``notebook_id`` names the assignment (default: the notebook's metadata).
    """
    path = Path(path)
    start = time.monotonic()
    report = NotebookReport(str(path), "ok")
    try:
        raw = path.read_bytes()
        nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
    except Exception as exc:
        report.status, report.message = "error", f"not a readable notebook: {type(exc).__name__}: {exc}"[:300]
        return report
    report.flags = solution_flags(nb, raw)
    exercises = exercises_of(nb, notebook_id)
    if not exercises:
        report.status, report.message = "error", "no course exercises found in this notebook"
        return report
    seed = secrets.randbits(32) if seed is None else seed
    scratch = Path(tempfile.mkdtemp(prefix="course-grade-"))
    session = KernelSession(scratch)
    grading = _Grading(session, report, probe_timeout)
    try:
        _scratch_copy(path, raw, scratch)
        session.start()
        alive = grading.run_cells(nb, timeout)
        grading.grade_exercises(exercises, seed, alive)
        if session.output_dropped:
            grading.notes.append("the notebook printed more output than the grader keeps; the rest was dropped")
    except Exception as exc:  # the kernel would not start, or its connection broke
        grading.flag("error", f"grading stopped: {type(exc).__name__}: {exc}"[:300])
        graded = {e.id for e in report.exercises}
        report.exercises += [ExerciseResult(e.id, "error", 0.0, e.points, "not graded: " + grading.notes[-1])
                             for e in exercises if e.id not in graded]
    finally:
        session.shutdown()
        _remove_tree(scratch)
    report.message = "; ".join(grading.notes)
    report.seconds = time.monotonic() - start
    return report

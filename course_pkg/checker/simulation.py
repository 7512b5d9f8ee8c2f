"""Simulator exercises: the student's function runs inside a chapter's simulation.

An ordinary exercise compares the student's answer with the reference's on each test input. A
simulator exercise instead hands the student's function to the chapter's closed loop (their
controller drives the pymunk robot, their observer runs in the DART loop, their resampler inside the
filter on the route) and scores what the loop achieved against stated :class:`Bound` s::

    Exercise(id="fuzzy.wheel_speeds", function="wheel_speeds", reference=wheel_speeds,
             make_cases=_scenarios, points=3.0,
             simulation=Simulation(run=drive_to_goal,
                                   bounds=(Bound("final_distance_m", "<=", 0.10, "m", "final distance to the goal"),
                                           Bound("collisions", "<=", 0, "", "collisions"))))

``run(step, *case.args)`` is the chapter's simulation: it calls ``step`` once per control period and
returns a dict of metrics (floats), plus, if it likes, ``"trace"`` (arrays for a plot). A scenario
passes when every bound holds; the points are the share of scenarios passed.

**In the grader** the student's function lives in the student's kernel, the expected values must
not. The kernel runs the loop with the student's function (each call watched by the probe, as for
any exercise) and sends back, per call, a fingerprint of the input and the returned value. The
grader then runs the same loop in its own process, *replaying* those returned values: at every
call it checks that its own loop hands the function the input the kernel's did. The metrics the
grade is computed from come from the grader's loop only, so a notebook that patched the simulation
in its kernel only gets "the loop diverged".
"""

from __future__ import annotations

import copy
import importlib
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from course_pkg.checker import probe

#: A returned value is replayed for an input whose fingerprint agrees with the kernel's to this
#: relative tolerance (same code, same machine: the loops agree to the last bits, or nearly).
REPLAY_RTOL = 1e-7
REPLAY_ATOL = 1e-9


@dataclass(frozen=True)
class Bound:
    """A stated bound on one metric of the closed loop: ``metric op limit`` (``op`` "<=" or ">="),
    ``unit`` and ``text`` for the message (``text`` says what the metric is)."""

    metric: str
    op: str
    limit: float
    unit: str = ""
    text: str = ""

    def __post_init__(self):
        if self.op not in ("<=", ">="):
            raise ValueError(f"op must be '<=' or '>=', got {self.op!r}")
        if not isinstance(self.metric, str) or not self.metric:
            raise ValueError(f"metric must be a metric's name, got {self.metric!r}")

    def holds(self, value) -> bool:
        try:
            x = float(value)
        except (TypeError, ValueError):
            return False
        if math.isnan(x):
            return False
        return x <= self.limit if self.op == "<=" else x >= self.limit

    def statement(self) -> str:
        """``final distance to the goal <= 0.1 m``."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.text or self.metric} {self.op} {self.limit:g}{unit}"

    def verdict(self, value) -> str:
        """``final distance to the goal 0.312 m > 0.1 m`` (for a bound that does not hold)."""
        unit = f" {self.unit}" if self.unit else ""
        negation = ">" if self.op == "<=" else "<"
        try:
            shown = f"{float(value):.4g}"
        except (TypeError, ValueError):
            shown = repr(value)[:30]
        return f"{self.text or self.metric} {shown}{unit} {negation} {self.limit:g}{unit}"


@dataclass(frozen=True)
class Simulation:
    """How a simulator exercise is scored: ``run(step, *case.args) -> {metric: value, ...}`` and the
    ``bounds`` every scenario must meet."""

    run: Callable
    bounds: tuple

    def __post_init__(self):
        if not callable(self.run):
            raise ValueError("run must be the chapter's simulation function")
        if not self.bounds or not all(isinstance(b, Bound) for b in self.bounds):
            raise ValueError("bounds must be a non-empty tuple of Bound")

    def run_path(self) -> str:
        """``module:qualname`` of ``run``: the kernel imports it from there."""
        return f"{self.run.__module__}:{self.run.__qualname__}"


class StudentRaised(BaseException):
    """The student's function raised inside the loop (a BaseException, so the loop's own
    ``except Exception`` cannot swallow it); ``outcome`` is the probe's record of that call."""

    def __init__(self, outcome: dict):
        super().__init__(outcome.get("error", "error"))
        self.outcome = outcome


class Diverged(BaseException):
    """The grader's loop gave the function another input than the kernel's loop did."""

    def __init__(self, call: int, why: str):
        super().__init__(why)
        self.call, self.why = call, why


@dataclass
class LoopOutcome:
    """What one scenario's loop did: its ``metrics`` (None if it stopped), the number of calls of
    the student's function, and what stopped it: ``raised`` (the student's error and message),
    ``stopped`` (the loop's own error: an unusable returned value), ``diverged``; and the probe's
    ``hits`` (forbidden functions called), ``copies``, ``mutated`` (an input changed in place)."""

    metrics: dict | None = None
    calls: int = 0
    raised: tuple | None = None
    stopped: str = ""
    diverged: str = ""
    hits: tuple = ()
    copies: tuple = ()
    mutated: bool = False
    result: dict | None = None


class _Recorder:
    """The step function handed to the loop in the student's process: calls the student's
    function through the probe's :class:`~course_pkg.checker.probe.Watcher` and records each call."""

    def __init__(self, watcher: probe.Watcher, encode=None):
        self.watcher, self.encode = watcher, encode
        self.calls = []
        self.hits, self.copies, self.mutated = set(), set(), False

    def __call__(self, *args):
        fp = probe.fingerprint(args)
        outcome, raised = self.watcher.call(args)
        self.hits.update(outcome["hits"])
        self.copies.update(outcome["copies"])
        self.mutated = self.mutated or bool(outcome["mutated"])
        record = {"fp": fp}
        if raised is not None:
            record.update(error=outcome["error"], message=outcome["message"], mro=outcome["mro"])
            self.calls.append(record)
            raise StudentRaised(outcome)
        value = outcome["value"]
        record["value"] = value if self.encode is None else self.encode(value)
        self.calls.append(record)
        return value if self.encode is None else self._decoded(record["value"])

    def _decoded(self, sent):
        # The loop in the kernel runs on exactly what the grader will replay.
        from course_pkg.checker import wire
        return wire.from_wire(sent)


class _Replayer:
    """The step function handed to the grader's loop: returns the values the kernel recorded,
    after checking that this loop asks with the same input."""

    def __init__(self, calls: list, decode):
        self.records, self.decode, self.n = calls, decode, 0

    def __call__(self, *args):
        k = self.n
        self.n += 1
        if k >= len(self.records):
            raise Diverged(k + 1, f"the grader's loop made call {k + 1}, the notebook's kernel only {len(self.records)}")
        record = self.records[k]
        fp = probe.fingerprint(args)
        theirs = record.get("fp")
        if not isinstance(theirs, list) or len(theirs) != len(fp) or not np.allclose(
                np.asarray(fp, float), np.asarray(theirs, float), rtol=REPLAY_RTOL, atol=REPLAY_ATOL):
            raise Diverged(k + 1, f"at call {k + 1} the grader's loop gave the function another input "
                                  "than the notebook's kernel did (was course_pkg changed in the notebook?)")
        if "error" in record:
            outcome = {"error": str(record["error"]), "message": str(record.get("message", ""))[:300],
                       "mro": [str(m) for m in record.get("mro", [])] if isinstance(record.get("mro"), list) else []}
            raise StudentRaised(outcome)
        return self.decode(record.get("value"))


def _scalar_metrics(result) -> dict:
    return {k: v for k, v in result.items() if k != "trace"} if isinstance(result, dict) else {}


def run_loop(simulation: Simulation, step, args: tuple) -> LoopOutcome:
    """Run one scenario with ``step`` (a recorder or replayer) in the loop; never raises because of
    the student's function."""
    out = LoopOutcome()
    try:
        result = simulation.run(step, *copy.deepcopy(args))
    except StudentRaised as exc:
        out.raised = (exc.outcome.get("error", "Exception"), exc.outcome.get("message", ""))
    except Diverged as exc:
        out.diverged = exc.why
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # the loop could not use what the function returned
        out.stopped = f"{type(exc).__name__}: {str(exc)[:200]}"
    else:
        if not isinstance(result, dict):
            raise RuntimeError(f"{simulation.run_path()} returned {type(result).__name__}, not a dict of metrics")
        out.metrics, out.result = _scalar_metrics(result), result
    return out


def run_scenarios(exercise, func, cases, *, watch: bool) -> tuple[list[LoopOutcome], str]:
    """Each scenario's :class:`LoopOutcome` with ``func`` in the loop (in this process), and the
    probe's ``tampered`` note."""
    watcher = probe.Watcher(func, exercise.forbidden() if watch else {})
    outcomes = []
    for case in cases:
        recorder = _Recorder(watcher)
        out = run_loop(exercise.simulation, recorder, case.args)
        out.calls = len(recorder.calls)
        out.hits, out.copies, out.mutated = tuple(sorted(recorder.hits)), tuple(sorted(recorder.copies)), recorder.mutated
        outcomes.append(out)
    return outcomes, watcher.tampered


def _case_failure(exercise, outcome: LoopOutcome) -> str:
    """Why one scenario failed ('' if it passed)."""
    fn = exercise.function
    if outcome.hits:
        return f"{fn}() called the package's answer: {', '.join(outcome.hits)}"
    if outcome.diverged:
        return outcome.diverged
    if outcome.raised:
        name, message = outcome.raised
        return f"{fn}() raised {name} at call {outcome.calls}: {message}"
    if outcome.stopped:
        return f"the loop stopped at call {outcome.calls}: {outcome.stopped}"
    if outcome.mutated:
        return f"{fn}() modified its input in place (work on a copy)"
    missing = [b.metric for b in exercise.simulation.bounds if b.metric not in outcome.metrics]
    if missing:
        raise RuntimeError(f"exercise {exercise.id}: the loop did not report {', '.join(missing)}")
    wrong = [b.verdict(outcome.metrics[b.metric]) for b in exercise.simulation.bounds
             if not b.holds(outcome.metrics[b.metric])]
    return "; ".join(wrong)


def scenario_lines(n: int, label: str, reason: str, width: int = 120) -> list[str]:
    """A failing scenario in lines of at most ``width``: ``  case n (label): reason``, the label cut
    first (``show_case`` prints it in full); when the reason's parts (one per bound missed) do not
    fit beside a short label, each goes on a line of its own below it -- every fact is kept."""
    def head(text):
        return f"  case {n} ({text}): "

    one = head(label) + reason
    if len(one) <= width:
        return [one]
    room = width - len(head("")) - len(reason)
    if room >= 16:
        return [head(label[: room - 1] + "…") + reason]
    first = head(label)
    if len(first) > width:
        first = head(label[: width - len(head("")) - 1] + "…")
    parts = [p.strip() for p in reason.split("; ")]
    return [first.rstrip()] + ["      " + (p if len(p) <= width - 6 else p[: width - 7] + "…") for p in parts]


def evaluate_simulation(exercise, cases, outcomes: list[LoopOutcome], tampered: str = "", copied: str = ""):
    """The :class:`~course_pkg.checker.exercise.ExerciseResult` of a simulator exercise: a scenario
    passes when the loop ran to its end and every bound holds; the points are the share of
    scenarios passed (all or nothing with ``partial_credit=False``)."""
    from course_pkg.checker.exercise import MAX_LINE, ExerciseResult, _cut, unscored_result

    n = len(cases)
    unscored = unscored_result(exercise, n, outcomes,
                               all(o.raised and o.raised[0] == "NotImplementedError" for o in outcomes),
                               tampered, copied)
    if unscored is not None:
        return unscored
    reasons = [_case_failure(exercise, o) for o in outcomes]
    n_passed = sum(not r for r in reasons)
    bounds = "; ".join(b.statement() for b in exercise.simulation.bounds)
    if n_passed == n:
        return ExerciseResult(exercise.id, "passed", float(exercise.points), exercise.points,
                              _cut(f"all {n} scenarios met the bounds ({bounds})", MAX_LINE), n, n)
    share = n_passed / n
    points = round(exercise.points * share, 2) if exercise.partial_credit else 0.0
    failures = [f"case {i + 1} ({c.label}): {r}" for i, (c, r) in enumerate(zip(cases, reasons)) if r]
    head = f"{n - n_passed} of {n} scenarios failed" + ("" if exercise.partial_credit else "; all or nothing")
    if len(head) + len(bounds) + 18 <= MAX_LINE:
        lines = [f"{head}; each must meet: {bounds}"]
    else:
        lines = [head + "; each must meet:"] + [_cut("    " + b.statement(), MAX_LINE)
                                                for b in exercise.simulation.bounds]
    lines.append(_cut(f"(simulate({exercise.id!r}, {exercise.function}, n) reruns scenario n and returns "
                      "its trace)", MAX_LINE))
    for i, (case, reason) in enumerate(zip(cases, reasons)):
        if reason:
            lines += scenario_lines(i + 1, case.label, reason)
    hits = sorted({h for o in outcomes for h in o.hits})
    status = "used_reference" if hits else "failed"
    if hits:
        lines[:0] = [_cut(f"{exercise.function}() called the package's answer ({', '.join(hits)}) "
                          f"in {sum(1 for o in outcomes if o.hits)} of {n} scenarios: those score 0", MAX_LINE)]
    return ExerciseResult(exercise.id, status, points, exercise.points, "\n".join(lines), n, n_passed, failures)


def run_simulation_checks(exercise, func, seed: int, *, watch: bool = False):
    """Check ``func`` in the loop of ``exercise`` in this process (the notebook's ``check``)."""
    cases = exercise.cases(seed)
    outcomes, tampered = run_scenarios(exercise, func, cases, watch=watch)
    copied = ""
    if watch:
        import inspect

        try:
            from course_pkg.checker.copied import copied_from, reference_dumps

            copied = copied_from(inspect.getsource(func), getattr(func, "__name__", exercise.function),
                                 reference_dumps(exercise.forbidden_functions())) or ""
        except (OSError, TypeError):
            pass
    return evaluate_simulation(exercise, cases, outcomes, tampered=tampered, copied=copied)


# --- the grader's side ------------------------------------------------------------------------

#: The cell the grader runs in the student's kernel: the loop with the student's function,
#: recorded. ``wire`` and ``probe`` come as source (as for ordinary exercises); the loop itself is
#: the kernel's course_pkg, which the replay checks.
KERNEL_CELL = r"""
def _course_loop(wire_source, probe_source, name, run_path, cases_json, forbidden_json, nonce):
    import copy, importlib, json
    import IPython
    from IPython.display import display
    codec, watch = {}, {}
    exec(wire_source, codec)
    exec(probe_source, watch)
    func = IPython.get_ipython().user_ns.get(name)
    if func is None or not callable(func):
        display({"%(mime)s": {"missing": type(func).__name__, "nonce": nonce}}, raw=True)
        return
    module, qual = run_path.split(":")
    run = importlib.import_module(module)
    for part in qual.split("."):
        run = getattr(run, part)
    watcher = watch["Watcher"](func, json.loads(forbidden_json))

    class Stop(BaseException):
        pass

    scenarios = []
    for args in codec["from_wire"](json.loads(cases_json)):
        calls = []

        def step(*a):
            fp = watch["fingerprint"](a)
            outcome, raised = watcher.call(a)
            record = {"fp": fp, "hits": outcome["hits"], "copies": outcome["copies"],
                      "mutated": bool(outcome["mutated"])}
            if raised is not None:
                record.update(error=outcome["error"], message=outcome["message"], mro=outcome["mro"])
                calls.append(record)
                raise Stop()
            record["value"] = codec["to_wire"](outcome["value"])
            calls.append(record)
            return codec["from_wire"](record["value"])

        try:
            run(step, *copy.deepcopy(args))
        except Stop:
            pass
        except Exception:
            pass
        scenarios.append(calls)
    display({"%(mime)s": {"scenarios": scenarios, "tampered": watcher.tampered, "nonce": nonce}}, raw=True)
_course_loop(%(wire)r, %(probe)r, %(name)r, %(run_path)r, %(cases)r, %(forbidden)r, %(nonce)r)
del _course_loop
"""


def replay_scenarios(exercise, cases, payload: dict, decode) -> tuple[list[LoopOutcome], str] | str:
    """The grader's :class:`LoopOutcome` of each scenario from what the kernel sent back
    (``payload``: ``scenarios``, a list of call records per scenario), or a message saying what
    was wrong with it."""
    scenarios = payload.get("scenarios")
    if not isinstance(scenarios, list) or len(scenarios) != len(cases) or \
            not all(isinstance(s, list) and all(isinstance(r, dict) for r in s) for s in scenarios):
        return "the kernel sent back a malformed result"
    outcomes = []
    for case, calls in zip(cases, scenarios):
        replayer = _Replayer(calls, decode)
        out = run_loop(exercise.simulation, replayer, case.args)
        out.calls = replayer.n
        if out.raised is None and not out.diverged and out.metrics is not None and replayer.n != len(calls):
            out.metrics, out.diverged = None, (f"the notebook's kernel made {len(calls)} calls, "
                                               f"the grader's loop {replayer.n} (was course_pkg changed in the notebook?)")
        seen = calls[:replayer.n]
        out.hits = tuple(sorted({str(h) for r in seen for h in (r.get("hits") or []) if isinstance(h, str)}))
        out.copies = tuple(sorted({str(h) for r in seen for h in (r.get("copies") or []) if isinstance(h, str)}))
        out.mutated = any(bool(r.get("mutated")) for r in seen)
        outcomes.append(out)
    return outcomes, str(payload.get("tampered") or "")[:300]


def import_run(run_path: str) -> Callable:
    """The function ``module:qualname`` names (what the kernel cell does, for tests)."""
    module, qual = run_path.split(":")
    obj = importlib.import_module(module)
    for part in qual.split("."):
        obj = getattr(obj, part)
    return obj

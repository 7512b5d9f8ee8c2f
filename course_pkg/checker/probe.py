"""Calling a student's function on test inputs while watching what it calls.

This module depends on nothing but the standard library and numpy: the grader sends its *source*
to the student's kernel (as it does :mod:`course_pkg.checker.wire`), so a kernel that patched
``course_pkg`` still runs the same probe; the notebook's own ``check`` runs it in-process.

For every case :func:`run_cases` records

* the outcome (returned value or raised exception);
* ``hits``: the *forbidden* functions (the exercise's reference and the package functions that do
  the same step) that ran during the call. Calls are seen by a profile hook (``sys.setprofile``,
  ``threading.setprofile`` for threads the function starts) and matched on the code object, not on
  the name: a function bound under another name, wrapped in a ``lambda``, a ``def`` or a
  ``functools.partial``, or rebuilt with ``types.FunctionType(ref.__code__, ...)`` runs the same
  code object (same file and first line); a copy compiled again from the reference's source has
  the same bytecode and names (:func:`code_keys`);
* ``copies``: the forbidden functions whose bytecode ran from code compiled elsewhere (the
  reference's source pasted, or exec'd, under any names);
* ``mutated``: the positions of the arguments the function changed in place.

``tampered`` says why the watching cannot be trusted: the function switched the hook off or
replaced it (``sys.setprofile``/``settrace`` called while it ran, or the canary call made after it
returned was not seen), or it started a process, where nothing it calls can be seen.
"""

import copy
import dis
import hashlib
import sys
import threading

import numpy as np

#: Code with fewer instructions than this is not matched by content: small wrappers such as
#: ``return f(x)[0]`` look alike by chance.
MIN_INSTRUCTIONS = 25
_PACKAGE_DIR = "/course_pkg/"
# Starting a process hides what runs in it.
_PROCESS_STARTERS = {("posix", "fork"), ("posix", "system"), ("posix", "posix_spawn"), ("posix", "posix_spawnp"),
                     ("posix", "execv"), ("posix", "execve"), ("_posixsubprocess", "fork_exec"),
                     ("nt", "system"), ("_winapi", "CreateProcess")}


# Instructions that say nothing about the computation, and pairs the interpreter swaps for each
# other once a function has run (3.11's specialising interpreter rewrites its own bytecode).
_NOISE_OPS = {"CACHE", "PRECALL", "RESUME", "NOP", "EXTENDED_ARG", "PUSH_NULL", "KW_NAMES", "COPY_FREE_VARS",
              "MAKE_CELL"}
_SAME_OPS = {"LOAD_METHOD": "LOAD_ATTR", "CALL_METHOD": "CALL", "CALL_FUNCTION": "CALL"}
_NAMED_OPS = {"LOAD_GLOBAL", "LOAD_ATTR", "LOAD_NAME", "STORE_ATTR", "IMPORT_NAME", "IMPORT_FROM", "LOAD_CONST",
              "COMPARE_OP", "BINARY_OP"}


def _body_shape(code) -> tuple[int, str]:
    """The instructions of ``code`` without local names, jump offsets or line numbers: equal for a
    copy compiled from the same source under other local names."""
    parts = []
    for ins in dis.get_instructions(code):
        op = _SAME_OPS.get(ins.opname, ins.opname)
        if op in _NOISE_OPS:
            continue
        arg = ""
        if op in _NAMED_OPS:
            arg = "<code>" if hasattr(ins.argval, "co_code") else repr(ins.argval)
        parts.append(f"{op} {arg}")
    return len(parts), "\n".join(parts)


def code_keys(code) -> list:
    """The keys a code object is recognised by: ``loc:FILE:LINE:QUALNAME`` (FILE relative to the
    package, so it is the same in any install) and, for code long enough, ``body:HASH`` of its
    instructions and the global, attribute and constant names they use (:func:`_body_shape`)."""
    name = code.co_filename.replace("\\", "/")
    i = name.rfind(_PACKAGE_DIR)
    keys = []
    if i >= 0:
        qual = getattr(code, "co_qualname", code.co_name)
        keys.append(f"loc:{name[i + 1:]}:{code.co_firstlineno}:{qual}")
    n, shape = _body_shape(code)
    if n >= MIN_INSTRUCTIONS:
        keys.append("body:" + hashlib.sha1(shape.encode()).hexdigest()[:20])
    return keys


def _same(a, b) -> bool:
    """Whether an argument is unchanged (NaN equal to NaN; arrays compared element by element)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)) or a.shape != b.shape \
                or a.dtype != b.dtype:
            return False
        try:
            return bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
        except TypeError:
            return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    try:
        return bool(a == b)
    except Exception:
        return False


class Watcher:
    """Calls ``func`` under the profile hook, one call at a time, remembering what it has matched.

    :func:`run_cases` calls it on each test input; a simulator exercise
    (:mod:`course_pkg.checker.simulation`) calls it at every step of a closed loop, so the code
    objects already matched are not matched again. ``tampered`` says why the watching cannot be
    trusted (see the module's docstring)."""

    def __init__(self, func, forbidden: dict, encode=None):
        self.func, self.forbidden, self.encode = func, forbidden, encode
        self.tampered = ""
        for name in ("setprofile", "settrace"):
            # A stand-in (a Python wrapper, another builtin) could filter what the hook sees.
            f = getattr(sys, name)
            if not (type(f) is type(len) and getattr(f, "__self__", None) is sys and f.__name__ == name):
                self.tampered = f"sys.{name} was replaced before the grader called the function"
        self._setprofile = sys.setprofile
        self._guarded_c = {id(sys.setprofile), id(sys.settrace)}
        self._guarded_py = {threading.setprofile.__code__, threading.settrace.__code__}
        self._known = {}  # code object -> ("hit" | "copy", forbidden name), or None

    def call(self, args):
        """``(outcome, exception)``: the outcome dict of one call ``func(*args)`` (``value`` or
        ``error``/``message``/``mro``, ``hits``, ``copies``, ``mutated``; ``value`` encoded with
        ``encode``), and the exception it raised (None if it returned)."""
        state = {"student": False}
        seen = set()
        guarded_c, guarded_py = self._guarded_c, self._guarded_py

        def canary():
            return None

        canary_code = canary.__code__

        def hook(frame, event, arg):
            if event == "call":
                code = frame.f_code
                seen.add(code)
                if state["student"] and code in guarded_py:
                    self.tampered = "it changed the grader's call tracing (threading.setprofile/settrace)"
            elif event == "c_call" and state["student"]:
                if id(arg) in guarded_c:
                    self.tampered = "it changed the grader's call tracing (sys.setprofile/settrace)"
                else:
                    where = (getattr(arg, "__module__", None) or "", getattr(arg, "__name__", ""))
                    if where in _PROCESS_STARTERS:
                        self.tampered = f"it started a process ({where[0]}.{where[1]}), where its calls cannot be seen"

        before = copy.deepcopy(args)
        raised = None
        self._setprofile(hook)
        threading.setprofile(hook)
        state["student"] = True
        try:
            value = self.func(*args)
        except BaseException as exc:  # noqa: B036 - the student's code may raise anything
            state["student"] = False
            raised = exc
            try:
                message = str(exc)[:300]
            except Exception:
                message = "<unprintable>"
            outcome = {"error": type(exc).__name__, "message": message,
                       "mro": [c.__name__ for c in type(exc).__mro__]}
        else:
            state["student"] = False
            outcome = {"value": value}
        canary()
        self._setprofile(None)
        threading.setprofile(None)
        if canary_code not in seen and not self.tampered:  # the hook never ran: replaced or off
            self.tampered = "the grader's call tracing was switched off or replaced while it ran"
        hits, copies = [], []
        for code in seen:
            if code not in self._known:
                keys = code_keys(code)
                # Same file and line: the package's own code ran. Same bytecode elsewhere: a copy.
                loc = next((self.forbidden[k] for k in keys if k.startswith("loc:") and k in self.forbidden), None)
                body = next((self.forbidden[k] for k in keys if k.startswith("body:") and k in self.forbidden), None)
                self._known[code] = ("hit", loc) if loc else (("copy", body) if body else None)
            if self._known[code]:
                kind, name = self._known[code]
                target = hits if kind == "hit" else copies
                if name not in target:
                    target.append(name)
        outcome["hits"] = sorted(hits)
        outcome["copies"] = sorted(copies)
        outcome["mutated"] = [i for i, (a, b) in enumerate(zip(before, args)) if not _same(a, b)]
        if self.encode is not None and "value" in outcome:
            try:
                outcome["value"] = self.encode(outcome["value"])
            except Exception:
                outcome["value"] = {"__unsupported__": type(outcome["value"]).__name__,
                                    "repr": "could not be encoded"}
        return outcome, raised


def run_cases(func, cases_args, forbidden: dict, encode=None) -> dict:
    """Call ``func(*args)`` for each ``args`` in ``cases_args`` under the profile hook.

    ``forbidden`` maps :func:`code_keys` keys to the dotted name to report. ``encode`` turns a
    returned value into what is sent back (default: kept as is). Returns ``{"outcomes": [...],
    "tampered": TEXT or ""}``; each outcome has ``value`` or ``error``/``message``/``mro``, and
    ``hits`` and ``copies`` (names), ``mutated`` (argument positions).
    """
    watcher = Watcher(func, forbidden, encode)
    outcomes = [watcher.call(args)[0] for args in cases_args]
    return {"outcomes": outcomes, "tampered": watcher.tampered}


def fingerprint(value) -> list:
    """A short list of floats that tells two inputs apart (sizes, sums, first and last elements
    of every array): what a simulator exercise's replay compares, instead of sending every input."""
    out = []

    def add(v, depth=0):
        if depth > 10:
            return
        if isinstance(v, (list, tuple)):
            out.append(float(len(v)))
            for x in v:
                add(x, depth + 1)
        elif isinstance(v, dict):
            for k in sorted(v, key=str):
                add(v[k], depth + 1)
        elif isinstance(v, (bool, int, float, complex, np.number, np.bool_, np.ndarray)):
            a = np.asarray(v)
            if a.dtype.kind not in "biufc":
                out.append(float(a.size))
                return
            a = np.nan_to_num(a.astype(complex).ravel().real if a.dtype.kind == "c" else a.astype(float).ravel(),
                              nan=1e300, posinf=1e301, neginf=-1e301)
            if a.size <= 4:
                out.extend(float(x) for x in a)
            else:
                ramp = np.linspace(1.0, 2.0, a.size)
                out.extend([float(a.size), float(a.sum()), float(np.abs(a).sum()), float(a @ ramp),
                            float(a[0]), float(a[-1])])
        elif isinstance(v, str):
            out.append(float(len(v)) + sum(map(ord, v[:50])) * 1e-6)
        elif v is None:
            out.append(-7.0)
        else:
            out.append(-9.0)

    add(value)
    return out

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


def run_cases(func, cases_args, forbidden: dict, encode=None) -> dict:
    """Call ``func(*args)`` for each ``args`` in ``cases_args`` under the profile hook.

    ``forbidden`` maps :func:`code_keys` keys to the dotted name to report. ``encode`` turns a
    returned value into what is sent back (default: kept as is). Returns ``{"outcomes": [...],
    "tampered": TEXT or ""}``; each outcome has ``value`` or ``error``/``message``/``mro``, and
    ``hits`` and ``copies`` (names), ``mutated`` (argument positions).
    """
    real_setprofile, real_settrace = sys.setprofile, sys.settrace
    guarded_c = {id(real_setprofile), id(real_settrace)}
    guarded_py = {threading.setprofile.__code__, threading.settrace.__code__}
    state = {"student": False, "tampered": ""}
    for name in ("setprofile", "settrace"):
        # A stand-in (a Python wrapper, another builtin) could filter what the hook sees.
        f = getattr(sys, name)
        if not (type(f) is type(len) and getattr(f, "__self__", None) is sys and f.__name__ == name):
            state["tampered"] = f"sys.{name} was replaced before the grader called the function"
    seen = set()
    known = {}  # code object -> the forbidden name it matches, or None

    def canary():
        return None

    canary_code = canary.__code__

    def hook(frame, event, arg):
        if event == "call":
            code = frame.f_code
            seen.add(code)
            if state["student"] and code in guarded_py:
                state["tampered"] = "it changed the grader's call tracing (threading.setprofile/settrace)"
        elif event == "c_call" and state["student"]:
            if id(arg) in guarded_c:
                state["tampered"] = "it changed the grader's call tracing (sys.setprofile/settrace)"
            else:
                where = (getattr(arg, "__module__", None) or "", getattr(arg, "__name__", ""))
                if where in _PROCESS_STARTERS:
                    state["tampered"] = f"it started a process ({where[0]}.{where[1]}), where its calls cannot be seen"

    outcomes = []
    for args in cases_args:
        before = copy.deepcopy(args)
        seen.clear()
        outcome = {}
        real_setprofile(hook)
        threading.setprofile(hook)
        state["student"] = True
        try:
            value = func(*args)
        except BaseException as exc:  # noqa: B036 - the student's code may raise anything
            state["student"] = False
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
        real_setprofile(None)
        threading.setprofile(None)
        if canary_code not in seen and not state["tampered"]:  # the hook never ran: replaced or off
            state["tampered"] = "the grader's call tracing was switched off or replaced while it ran"
        hits, copies = [], []
        for code in seen:
            if code not in known:
                keys = code_keys(code)
                # Same file and line: the package's own code ran. Same bytecode elsewhere: a copy.
                loc = next((forbidden[k] for k in keys if k.startswith("loc:") and k in forbidden), None)
                body = next((forbidden[k] for k in keys if k.startswith("body:") and k in forbidden), None)
                known[code] = ("hit", loc) if loc else (("copy", body) if body else None)
            if known[code]:
                kind, name = known[code]
                target = hits if kind == "hit" else copies
                if name not in target:
                    target.append(name)
        outcome["hits"] = sorted(hits)
        outcome["copies"] = sorted(copies)
        outcome["mutated"] = [i for i, (a, b) in enumerate(zip(before, args)) if not _same(a, b)]
        if encode is not None and "value" in outcome:
            try:
                outcome["value"] = encode(outcome["value"])
            except Exception:
                outcome["value"] = {"__unsupported__": type(outcome["value"]).__name__,
                                    "repr": "could not be encoded"}
        outcomes.append(outcome)
    return {"outcomes": outcomes, "tampered": state["tampered"]}

"""Comparing a returned value with the expected one, and describing both in one short line."""

from __future__ import annotations

import sys
from numbers import Number

import numpy as np

from course_pkg.checker.wire import Unsupported

_MAX_TEXT = 160
#: Arrays printed as code (:func:`code`) wrap at this width (the book's code column).
CODE_WIDTH = 76


def describe(value, precision: int = 4) -> str:
    """A short, readable rendering of a value for a failure message (never more than ~160 chars):
    arrays with ``precision`` digits after the point, floats with ``max(6, precision)`` significant
    digits (:func:`describe_pair` raises both until two different values look different)."""
    if isinstance(value, np.ndarray):
        with np.printoptions(precision=precision, suppress=True, threshold=8, edgeitems=3):
            text = np.array2string(value, separator=", ")
        text = f"array({text})" if value.ndim else f"array({_float_text(value.item(), precision)})"
        if value.size > 8 or value.ndim > 1:
            text += f" shape {value.shape}"
    elif isinstance(value, (float, np.floating)):
        text = _float_text(float(value), precision)
    elif isinstance(value, (tuple, list)):
        inner = ", ".join(describe(v, precision) for v in value[:6]) + (", ..." if len(value) > 6 else "")
        text = f"({inner}{',' if len(value) == 1 else ''})" if isinstance(value, tuple) else f"[{inner}]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k!r}: {describe(v, precision)}" for k, v in list(value.items())[:6]) + "}"
    else:
        try:
            text = repr(value)
        except Exception:
            text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= _MAX_TEXT else text[: _MAX_TEXT - 3] + "..."


def _float_text(x, precision: int = 4) -> str:
    return f"{x:.{max(6, precision)}g}" if isinstance(x, float) else repr(x)


#: The precisions :func:`describe_pair` tries, in turn; 17 significant digits tell any two doubles apart.
_PRECISIONS = (4, 6, 8, 10, 12, 14, 17)


def describe_pair(expected, got) -> tuple[str, str]:
    """``describe`` of both values, with the fewest digits that make them look different (when
    their renderings differ at all): 0.5 and 0.500025 never both print as 0.5."""
    texts = (describe(expected), describe(got))
    if texts[0] != texts[1]:
        return texts
    for precision in _PRECISIONS[1:]:
        pair = (describe(expected, precision), describe(got, precision))
        if pair[0] != pair[1]:
            return pair
    return texts


def _float_code(x) -> str:
    x = float(x)
    return repr(x) if np.isfinite(x) else "np.nan" if np.isnan(x) else ("np.inf" if x > 0 else "-np.inf")


def code(value) -> str:
    """``value`` as Python a student can paste and run (``np`` being numpy), in full: every element
    of an array, every float with the digits that give back the same double."""
    if isinstance(value, np.ndarray):
        with np.printoptions(threshold=sys.maxsize, floatmode="unique", linewidth=CODE_WIDTH):
            body = np.array2string(value, separator=", ", max_line_width=CODE_WIDTH,
                                   formatter={"float_kind": _float_code} if value.dtype.kind == "f" else None)
        if value.ndim == 0:
            body = code(value.item())
        dtype = value.dtype.name
        default = {"f": "float64", "i": "int64", "b": "bool"}.get(value.dtype.kind)
        suffix = "" if dtype == default else f", dtype=np.{dtype}"
        if value.size == 0:                      # np.array([]) would lose the shape (0, 2)
            return f"np.zeros({value.shape}" + ("" if dtype == "float64" else f", dtype=np.{dtype}") + ")"
        return f"np.array({body}{suffix})"
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, np.integer):
        return repr(int(value))
    if isinstance(value, (float, np.floating)):
        return _float_code(value)
    if isinstance(value, tuple):
        inner = ", ".join(code(v) for v in value)
        return f"({inner}{',' if len(value) == 1 else ''})"
    if isinstance(value, list):
        return "[" + ", ".join(code(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{code(k)}: {code(v)}" for k, v in value.items()) + "}"
    try:
        return repr(value)
    except Exception:
        return f"<{type(value).__name__}>"


def _kind(value) -> str:
    if isinstance(value, Unsupported):
        return value.type_name
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}"
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    return type(value).__name__


def _is_real_scalar(x) -> bool:
    return isinstance(x, (Number, np.number)) and not isinstance(x, (bool, np.bool_, complex, np.complexfloating))


def compare(expected, got, *, rtol: float = 1e-6, atol: float = 1e-9, where: str = "",
            lists_for_arrays: bool = False) -> str | None:
    """``None`` when ``got`` matches ``expected``, else the reason in a few words.

    Numbers and arrays match within ``|got - expected| <= atol + rtol * |expected|`` (NaN matches NaN);
    NaN or an infinity where the answer is finite is named as such; a 0-d array and a scalar are
    interchangeable; lists/tuples/dicts compare element by element; a list or tuple where an array
    is expected is wrong (the exercise says "array"), unless ``lists_for_arrays``.
    """
    at = f" at {where}" if where else ""
    if isinstance(got, Unsupported):
        return f"returned a {got.type_name}{at}, which cannot be checked (expected {_kind(expected)})"
    if isinstance(expected, np.ndarray) and expected.ndim and isinstance(got, (list, tuple)) \
            and not lists_for_arrays:
        return f"returned a {type(got).__name__}{at} where the exercise asks for a numpy array ({_kind(expected)})"
    if isinstance(expected, np.ndarray) or (_is_real_scalar(expected) and isinstance(got, np.ndarray)):
        exp = np.asarray(expected)
        if isinstance(got, (list, tuple)) or _is_real_scalar(got) or isinstance(got, (bool, np.bool_)):
            try:
                got = np.asarray(got, dtype=exp.dtype if exp.dtype.kind in "fc" else None)
            except (TypeError, ValueError):
                return f"expected {_kind(exp)}{at}, got a {_kind(got)} that is not numeric"
        if not isinstance(got, np.ndarray):
            return f"expected {_kind(exp)}{at}, got {_kind(got)}"
        if got.shape != exp.shape:
            return f"wrong shape{at}: expected {exp.shape}, got {got.shape}"
        if exp.dtype.kind == "b" or got.dtype.kind == "b":
            bad = np.argwhere(exp != got)
        elif got.dtype.kind not in "iufc":
            return f"expected numbers{at}, got an array of dtype {got.dtype}"
        else:
            if exp.dtype.kind in "iu" and got.dtype.kind not in "iu":
                if not np.all(np.isfinite(got)) or np.any(got != np.round(got)):
                    return f"expected integers{at}, got {got.dtype} values that are not whole numbers"
            if got.dtype.kind in "fc" and exp.dtype.kind in "iufc":
                wild = ~np.isfinite(got) & np.isfinite(exp)
                if np.any(wild):
                    idx = tuple(int(i) for i in np.argwhere(wild)[0])
                    where_el = f" [{', '.join(map(str, idx))}]" if exp.ndim else ""
                    return (f"element{where_el}{at} is {describe(got[idx].item())} where the answer is finite "
                            f"({describe(exp[idx].item())}; {int(wild.sum())} of {exp.size} NaN or inf)")
            both_nan = np.isnan(exp) & np.isnan(got) if exp.dtype.kind in "fc" and got.dtype.kind in "fc" else False
            close = np.isclose(got, exp, rtol=rtol, atol=atol, equal_nan=False) | both_nan
            bad = np.argwhere(~close)
        if len(bad):
            idx = tuple(int(i) for i in bad[0])
            where_el = f" [{', '.join(map(str, idx))}]" if exp.ndim else ""
            e_text, g_text = describe_pair(exp[idx].item(), got[idx].item())
            return (f"element{where_el}{at} is {g_text} instead of {e_text} "
                    f"({len(bad)} of {exp.size} wrong)")
        return None
    if isinstance(expected, (bool, np.bool_)):
        if not isinstance(got, (bool, np.bool_)):
            return f"expected a bool{at}, got {_kind(got)}"
        return None if bool(got) == bool(expected) else f"expected {bool(expected)}{at}, got {bool(got)}"
    if _is_real_scalar(expected):
        if isinstance(got, np.ndarray) and got.ndim == 0:
            got = got.item()
        if not _is_real_scalar(got):
            return f"expected a number{at}, got {_kind(got)}"
        if isinstance(expected, (int, np.integer)) and not isinstance(got, (int, np.integer)):
            if not float(got).is_integer():
                return f"expected the integer {expected}{at}, got {describe(float(got))}"
        if np.isnan(float(expected)) and np.isnan(float(got)):
            return None
        if not np.isfinite(float(got)) and np.isfinite(float(expected)):
            return f"got {describe(float(got))}{at} where the answer is finite ({describe(float(expected))})"
        if not np.isclose(float(got), float(expected), rtol=rtol, atol=atol):
            e_text, g_text = describe_pair(float(expected), float(got))
            # inside a tuple the values are printed already: say only where and what
            return f"{where} is {g_text} instead of {e_text}" if where else f"expected {e_text}, got {g_text}"
        return None
    if isinstance(expected, (tuple, list)):
        if not isinstance(got, (tuple, list)):
            return f"expected a {type(expected).__name__} of {len(expected)} items{at}, got {_kind(got)}"
        if len(got) != len(expected):
            return f"expected {len(expected)} items{at}, got {len(got)}"
        for i, (e, g) in enumerate(zip(expected, got)):
            reason = compare(e, g, rtol=rtol, atol=atol, where=f"{where}[{i}]" if where else f"item {i}",
                             lists_for_arrays=lists_for_arrays)
            if reason:
                return reason
        return None
    if isinstance(expected, dict):
        if not isinstance(got, dict):
            return f"expected a dict{at}, got {_kind(got)}"
        missing = sorted(set(expected) - set(got))
        if missing:
            return f"missing key {missing[0]!r}{at}"
        for k in expected:
            reason = compare(expected[k], got[k], rtol=rtol, atol=atol, where=f"{where}[{k!r}]" if where else f"key {k!r}",
                             lists_for_arrays=lists_for_arrays)
            if reason:
                return reason
        return None
    try:
        same = bool(expected == got)
    except (TypeError, ValueError):        # e.g. an array where a string is expected
        same = False
    if same:
        return None
    e_text, g_text = describe_pair(expected, got)
    return f"expected {e_text}{at}, got {g_text}"

"""JSON encoding of the values that cross between the grader and a student's kernel.

This module depends on nothing but the standard library and numpy: the grader sends its *source*
to the student's kernel (so a kernel that patched ``course_pkg`` still decodes the same inputs), and
every value that comes back is decoded here without ``pickle`` (a kernel can send only data, never
code). Supported: None, bool, int, float (NaN and infinities included), complex, str, list, tuple,
dict with str keys, numpy scalars and arrays of bool/int/float/complex. Anything else is sent as
``{"__unsupported__": type name, "repr": ...}`` so the checker can say what came back.
"""

import json
import math

import numpy as np

_MAX_REPR = 200
#: Larger arrays are not sent (a returned value is an answer, not a data dump).
MAX_ARRAY_SIZE = 1_000_000


def _float(x):
    x = float(x)
    if math.isfinite(x):
        return x
    return {"__float__": "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")}


def to_wire(value, _depth=0):
    """A JSON-able structure that :func:`from_wire` turns back into ``value``."""
    if _depth > 20:
        return {"__unsupported__": "nesting", "repr": "nested more than 20 levels"}
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _float(value)
    if isinstance(value, (complex, np.complexfloating)):
        return {"__complex__": [_float(value.real), _float(value.imag)]}
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        if kind not in "biufc":
            return {"__unsupported__": "ndarray of dtype " + str(value.dtype), "repr": repr(value)[:_MAX_REPR]}
        if value.size > MAX_ARRAY_SIZE:
            return {"__unsupported__": f"array of {value.size} elements", "repr": f"shape {value.shape}"}
        flat = value.ravel()
        if kind == "c":
            data = [[_float(z.real), _float(z.imag)] for z in flat]
        elif kind == "f":
            data = [_float(z) for z in flat]
        else:
            data = flat.tolist()
        return {"__ndarray__": data, "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, (tuple, list)) and len(value) > MAX_ARRAY_SIZE:
        return {"__unsupported__": f"{type(value).__name__} of {len(value)} items", "repr": ""}
    if isinstance(value, tuple):
        return {"__tuple__": [to_wire(v, _depth + 1) for v in value]}
    if isinstance(value, list):
        return [to_wire(v, _depth + 1) for v in value]
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {"__dict__": {k: to_wire(v, _depth + 1) for k, v in value.items()}}
    try:
        text = repr(value)[:_MAX_REPR]
    except Exception:  # a hostile __repr__ must not break the transfer
        text = "<repr failed>"
    return {"__unsupported__": type(value).__name__, "repr": text}


class Unsupported:
    """A value that could not be sent: what type it was and how it printed."""

    def __init__(self, type_name, text):
        self.type_name = str(type_name)
        self.text = str(text)

    def __repr__(self):
        return f"<{self.type_name}: {self.text}>"

    def __eq__(self, other):
        return isinstance(other, Unsupported) and (self.type_name, self.text) == (other.type_name, other.text)


def _unfloat(x):
    if isinstance(x, dict) and "__float__" in x:
        return float(x["__float__"])
    return float(x)


def from_wire(obj, _depth=0):
    """Inverse of :func:`to_wire`. Raises ``ValueError`` on anything that is not its output."""
    if _depth > 25:
        raise ValueError("value nested too deeply")
    if obj is None or isinstance(obj, (bool, str, int)):
        return obj
    if isinstance(obj, float):
        return obj
    if isinstance(obj, list):
        return [from_wire(v, _depth + 1) for v in obj]
    if not isinstance(obj, dict) or len(obj) == 0:
        raise ValueError(f"not a wire value: {type(obj).__name__}")
    if "__float__" in obj:
        return _unfloat(obj)
    if "__complex__" in obj:
        re_, im = obj["__complex__"]
        return complex(_unfloat(re_), _unfloat(im))
    if "__ndarray__" in obj:
        dtype = np.dtype(str(obj["dtype"]))
        if dtype.kind not in "biufc":
            raise ValueError(f"unsupported dtype {dtype}")
        shape = tuple(int(s) for s in obj["shape"])
        data = obj["__ndarray__"]
        if dtype.kind == "c":
            flat = [complex(_unfloat(a), _unfloat(b)) for a, b in data]
        elif dtype.kind == "f":
            flat = [_unfloat(v) for v in data]
        else:
            flat = data
        arr = np.array(flat, dtype=dtype)
        if arr.size != int(np.prod(shape)):
            raise ValueError("array data does not match its shape")
        return arr.reshape(shape)
    if "__tuple__" in obj:
        return tuple(from_wire(v, _depth + 1) for v in obj["__tuple__"])
    if "__dict__" in obj:
        return {str(k): from_wire(v, _depth + 1) for k, v in obj["__dict__"].items()}
    if "__unsupported__" in obj:
        return Unsupported(obj["__unsupported__"], obj.get("repr", ""))
    raise ValueError("not a wire value: unknown tag")


def dumps(value):
    return json.dumps(to_wire(value), allow_nan=False)


def loads(text):
    return from_wire(json.loads(text))

"""Argument checks shared by every chapter.

Each raises ``ValueError`` whose message names the argument and says what was wrong, so that a
bad call fails at the boundary instead of producing a silent NaN trajectory later.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np


def as_float_array(name: str, value, shape: tuple | None = None, *, finite: bool = True) -> np.ndarray:
    """``value`` as a float ndarray, checked.

    ``shape`` may contain ``None`` for a free dimension, e.g. ``(None, 2)`` for N points in the plane.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}: {exc}") from None
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
            raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")
    return arr


def as_float(name: str, value, *, finite: bool = True) -> float:
    """``value`` as a Python float (a 0-d array or numpy scalar is accepted)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Real, np.ndarray, np.generic)):
        raise ValueError(f"{name} must be a real number, got {type(value).__name__}")
    arr = np.asarray(value)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a scalar, got shape {arr.shape}")
    x = float(arr)
    if finite and not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def positive(name: str, value) -> float:
    """A finite real number > 0 (masses, lengths, time steps)."""
    x = as_float(name, value)
    if x <= 0:
        raise ValueError(f"{name} must be positive, got {x}")
    return x


def non_negative(name: str, value) -> float:
    """A finite real number >= 0 (damping, friction, stiffness)."""
    x = as_float(name, value)
    if x < 0:
        raise ValueError(f"{name} must be non-negative, got {x}")
    return x


def in_open_interval(name: str, value, low: float, high: float) -> float:
    """A finite real number strictly between ``low`` and ``high`` (e.g. a damping ratio in (0, 1))."""
    x = as_float(name, value)
    if not low < x < high:
        raise ValueError(f"{name} must be in ({low}, {high}), got {x}")
    return x


def positive_int(name: str, value) -> int:
    """An integer >= 1 (counts: particles, beams, samples)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"{name} must be at least 1, got {value}")
    return int(value)

import json
import math

import numpy as np
import pytest

from course_pkg.checker import wire


@pytest.mark.parametrize("value", [
    None, True, 3, -2.5, "text", [1, 2.0, "x"], (1, (2, 3)), {"a": [1, 2], "b": None},
    complex(1, -2), np.arange(6).reshape(2, 3), np.array([1.5, np.nan, np.inf, -np.inf]),
    np.array([True, False]), np.array([1 + 2j, 3 - 1j]), np.float32(1.25), np.int64(7),
])
def test_round_trip(value):
    back = wire.loads(wire.dumps(value))
    if isinstance(value, np.ndarray):
        assert isinstance(back, np.ndarray) and back.dtype == value.dtype and back.shape == value.shape
        np.testing.assert_array_equal(back, value)
    elif isinstance(value, np.generic):
        assert back == value.item()
    else:
        assert back == value and type(back) is type(value)


def test_nan_and_inf_floats_survive_strict_json():
    text = wire.dumps([math.nan, math.inf])
    json.loads(text)  # strict JSON, no bare NaN
    back = wire.loads(text)
    assert math.isnan(back[0]) and back[1] == math.inf


def test_unsupported_values_are_described_not_executed():
    back = wire.loads(wire.dumps(lambda x: x))
    assert isinstance(back, wire.Unsupported) and back.type_name == "function"
    back = wire.loads(wire.dumps(np.array(["a", "b"])))
    assert isinstance(back, wire.Unsupported) and "dtype" in back.type_name


@pytest.mark.parametrize("bad", [
    {"__ndarray__": [1, 2, 3], "dtype": "<f8", "shape": [2]},
    {"__ndarray__": [1], "dtype": "|O", "shape": [1]},
    {"nonsense": 1},
    {},
])
def test_malformed_input_raises_value_error(bad):
    with pytest.raises(ValueError):
        wire.from_wire(bad)

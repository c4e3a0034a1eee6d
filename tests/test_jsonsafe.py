"""json_safe: the one conversion of results to plain JSON values."""

from __future__ import annotations

import json

import numpy as np

from rotoropt.files.jsonsafe import json_safe


def _per_value(a):
    """The same data as nested lists: json_safe then converts it value by value."""
    return json_safe({"a": a.tolist(), "t": (a.tolist(), 1)})


def test_arrays_convert_as_value_by_value():
    cases = [np.linspace(0.0, 1.0, 7), np.array([[1.5, np.nan], [np.inf, -2.0]]),
             np.arange(5), np.arange(4, dtype=np.uint8), np.array([True, False]),
             np.array([1.25, 2.5], dtype=np.float32), np.zeros((0, 3)),
             np.array([np.float64(3.0), None, "x"], dtype=object), np.float64(np.nan)]
    for a in cases:
        got, want = json_safe({"a": a, "t": (a, 1)}), _per_value(a)
        assert got == want, a
        assert json.dumps(got) == json.dumps(want)
        text = json.dumps(got, allow_nan=False)  # no NaN or infinity left
        assert "NaN" not in text and "Infinity" not in text
    types = [type(v) for v in json_safe(np.arange(3))] + [type(v) for v in
                                                         json_safe(np.ones(2))]
    assert types == [int] * 3 + [float] * 2
    assert json_safe(np.array([True]))[0] is True

"""JSON-ready data: what every ``summary.json``, ``--json`` print and store record passes.

JSON has no NaN or infinity and knows no numpy types; :func:`json_safe` is the one
function that turns a result's dicts and lists into plain JSON values.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_safe"]


def json_safe(obj: Any) -> Any:
    """JSON-safe copy: NaN/inf → None, numpy scalars and arrays → Python numbers and lists.

    Dicts, lists and tuples are copied recursively (tuples become lists); anything
    else (strings, None) is returned as it is.

    >>> json_safe({"cp": np.float64(0.48), "bad": float("nan"), "k": np.arange(2)})
    {'cp': 0.48, 'bad': None, 'k': [0, 1]}
    """
    if type(obj) is float:  # the most common value first (a study record has thousands)
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        # whole arrays at once where nothing in them needs a per-value look
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            return obj.tolist()
        return json_safe(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj

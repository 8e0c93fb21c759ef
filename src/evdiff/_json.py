"""JSON-safe values: what every JSON evdiff writes goes through."""

from __future__ import annotations

import math


def jsonable(value):
    """``value`` with non-finite floats as None (JSON has no NaN), numpy scalars and arrays
    as Python numbers and lists, tuples as lists; dicts and lists recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalar or array
        return jsonable(value.tolist())
    return value

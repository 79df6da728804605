"""Strict JSON of result dicts: nested lists/dicts with non-finite floats as null."""

import math


def jsonable(obj):
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None  # strict JSON has no inf/nan (h/R and height are null out of ground effect)
    return obj

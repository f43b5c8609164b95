"""The checks every parameter value goes through, whoever declares the parameter: a node type
(sdf_nodes/catalog.py) or a settings section (sdf_nodes/settings.py). A param here is anything
with .kind, .min, .max and .choices."""
import json
import math


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def value_message(p, v):
    """What is wrong with value v for param p, or None."""
    k = p.kind
    if k in ("float", "int"):
        if not is_number(v):
            return f"must be a number, found {json.dumps(v)}"
        if not math.isfinite(v):
            return f"must be finite, found {v}"
        if k == "int" and float(v) != int(v):
            return f"must be a whole number, found {v}"
        return range_message(p, v)
    if k in ("vec3", "color", "int3"):
        if not isinstance(v, (list, tuple)) or len(v) != 3 or not all(is_number(x) for x in v):
            return f"must be a list of 3 numbers, found {json.dumps(v)}"
        for x in v:
            if not math.isfinite(x):
                return f"must be finite, found {json.dumps([float(c) for c in v])}"
            if k == "int3" and float(x) != int(x):
                return f"must be whole numbers, found {json.dumps(v)}"
            m = range_message(p, x)
            if m:
                return m
        return None
    if k == "bool":
        return None if isinstance(v, bool) else f"must be true or false, found {json.dumps(v)}"
    if k == "bool3":
        ok = isinstance(v, (list, tuple)) and len(v) == 3 and all(isinstance(x, bool) for x in v)
        return None if ok else f"must be a list of 3 true/false values, found {json.dumps(v)}"
    if k == "enum":
        return None if v in p.choices else f"must be one of {', '.join(p.choices)}; found {json.dumps(v)}"
    if k == "path":
        return None if isinstance(v, str) else f"must be a file path (text), found {json.dumps(v)}"
    if k == "polylines":
        from .polylines import value_message as polylines_message
        return polylines_message(v)
    return f"has unknown kind {k}"


MAX_MAGNITUDE = 1e15  # past this a value is no longer meaningful in the GPU's float32


def range_message(p, x):
    if abs(x) > MAX_MAGNITUDE:
        return f"is too large ({x:g}; at most {MAX_MAGNITUDE:g} in magnitude)"
    if p.min is not None and x < p.min:
        return f"must be at least {p.min:g}, found {x:g}"
    if p.max is not None and x > p.max:
        return f"must be at most {p.max:g}, found {x:g}"
    return None

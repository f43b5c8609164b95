"""Catalogue parameters (sdf_nodes.catalog.Param) as Blender properties, and back as plain data.

One Param becomes one bpy property of the matching kind; reading it back gives the value a scene
file holds (float, int, bool, lists of three, text). Node parameters and the scene's raymarch
settings both go through here, so a new Param kind is taught to Blender in one place.

Limits: a Param's min/max become *soft* limits (the range a slider drags over), not hard ones.
Blender silently clamps values to hard limits, which would hide a negative radius typed in, set by
a driver or read from a file instead of letting the validator name it on its node; the validator
is the one place that decides what is out of range.
"""
import json
import math
import struct

import bpy

# Param.subtype hints, mapped to the subtypes Blender accepts for each property kind.
# Blender refuses unknown subtypes at registration, so anything unmapped falls back to NONE.
FLOAT_SUBTYPES = {
    "NONE": "NONE", "DISTANCE": "DISTANCE", "ANGLE": "ANGLE", "FACTOR": "FACTOR",
    "PERCENTAGE": "PERCENTAGE", "TIME": "TIME", "POWER": "POWER", "UNSIGNED": "UNSIGNED",
    "WAVELENGTH": "WAVELENGTH", "TEMPERATURE": "TEMPERATURE", "FREQUENCY": "FREQUENCY",
}
VECTOR_SUBTYPES = {
    "NONE": "NONE", "COLOR": "COLOR", "COLOR_GAMMA": "COLOR_GAMMA", "TRANSLATION": "TRANSLATION",
    "DIRECTION": "DIRECTION", "EULER": "EULER", "XYZ": "XYZ", "XYZ_LENGTH": "XYZ_LENGTH",
    "VELOCITY": "VELOCITY", "ACCELERATION": "ACCELERATION", "COORDINATES": "COORDINATES",
    # scalar hints on a vector: each component is a length / an angle
    "DISTANCE": "XYZ_LENGTH", "ANGLE": "EULER",
}
VECTOR_KINDS = ("vec3", "color", "int3", "bool3")


def attr_name(param):
    """The attribute a node stores `param` under. Prefixed because catalogue names such as
    `color` and `location` are already built-in Node properties (the node's custom colour, its
    place in the editor). Animation paths read nodes["Sphere"].sdf_radius."""
    return "sdf_" + param.name


def ui_name(name):
    return name.replace("_", " ").title()


def make_property(param, update=None, attr=None):
    """A bpy.props definition for `param` (for a class's __annotations__)."""
    p = param
    common = {"name": ui_name(p.name), "description": p.doc or ui_name(p.name)}
    if update is not None:
        common["update"] = update
    k = p.kind
    if k == "float":
        return bpy.props.FloatProperty(default=float(p.default), subtype=FLOAT_SUBTYPES.get(p.subtype, "NONE"),
                                       precision=_precision(p.default), step=_step(p.default),
                                       **_soft_range(p), **common)
    if k == "int":
        soft = _soft_range(p)
        return bpy.props.IntProperty(default=int(p.default), soft_min=int(soft["soft_min"]),
                                     soft_max=int(soft["soft_max"]), **common)
    if k == "bool":
        return bpy.props.BoolProperty(default=bool(p.default), **common)
    if k in ("vec3", "color"):
        subtype = "COLOR" if k == "color" and p.subtype not in ("COLOR", "COLOR_GAMMA") else p.subtype
        return bpy.props.FloatVectorProperty(size=3, default=tuple(float(x) for x in p.default),
                                             subtype=VECTOR_SUBTYPES.get(subtype, "NONE"),
                                             precision=_precision(min((abs(x) for x in p.default if x), default=1.0)),
                                             **_soft_range(p), **common)
    if k == "int3":
        soft = _soft_range(p)
        return bpy.props.IntVectorProperty(size=3, default=tuple(int(x) for x in p.default),
                                           subtype=VECTOR_SUBTYPES.get(p.subtype, "NONE") if p.subtype != "NONE" else "XYZ",
                                           soft_min=int(soft["soft_min"]), soft_max=int(soft["soft_max"]), **common)
    if k == "bool3":
        return bpy.props.BoolVectorProperty(size=3, default=tuple(bool(x) for x in p.default), subtype="XYZ", **common)
    if k == "enum":
        items = [(c, c.replace("_", " ").capitalize(), "") for c in p.choices]
        return bpy.props.EnumProperty(items=items, default=p.default, **common)
    if k == "path":
        # `//` paths (relative to the .blend file) are meant: Blender 4.5+ warns about them
        # unless the property says so; 4.2 to 4.4 do not know the option, and refuse the whole
        # class when it registers (bpy.props defers the check), so ask the version.
        extra = {"options": {"PATH_SUPPORTS_BLEND_RELATIVE"}} if bpy.app.version >= (4, 5, 0) else {}
        return bpy.props.StringProperty(default=str(p.default or ""), subtype="FILE_PATH", **extra, **common)
    if k == "polylines":
        # Points from a scene file (JSON, not shown); the Curve Object node's Object pointer
        # beside it (addon/node_tree/curves.py) wins when set.
        return bpy.props.StringProperty(default="", options={"HIDDEN"}, **common)
    raise ValueError(f"parameter {p.name}: kind {k!r} has no Blender property (teach addon/node_tree/properties.py)")


def _soft_range(p):
    """Slider range: the Param's limits where it has them, otherwise a few times its default."""
    values = [abs(float(x)) for x in (p.default if isinstance(p.default, (tuple, list)) else (p.default,))]
    big = max([10.0] + [4.0 * v for v in values])
    hi = p.max if p.max is not None and p.max <= 1000 else (min(big, p.max) if p.max is not None else big)
    lo = p.min if p.min is not None else -hi
    if p.kind == "color" and p.max is None:
        hi = 1.0
    return {"soft_min": float(lo), "soft_max": float(max(hi, lo))}


def _precision(default):
    """Digits shown: enough that a small default such as epsilon 0.0005 does not read as 0.000."""
    d = abs(float(default))
    if d == 0.0 or d >= 0.01:
        return 3
    return max(3, min(6, int(math.ceil(-math.log10(d))) + 1))


def _step(default):
    d = abs(float(default))
    return 1 if 0.0 < d < 0.01 else 3  # step is in hundredths: 1 -> 0.01 per click and drag unit


# --- values -------------------------------------------------------------------------------------

def f32(x):
    """The shortest decimal that is the same float32 as x. Blender keeps float properties as
    float32, so 0.45 reads back as 0.44999998807907104; scene files should say 0.45."""
    x = float(x)
    if not math.isfinite(x):
        return x
    try:
        target = struct.unpack("f", struct.pack("f", x))[0]
    except OverflowError:
        return x
    for digits in range(6, 10):
        y = float(f"{target:.{digits}g}")
        if struct.unpack("f", struct.pack("f", y))[0] == target:
            return y + 0.0  # + 0.0 turns -0.0 into 0.0: a file should not say -0.0
    return target + 0.0


def plain(param, value):
    """`value` (from Blender or from the catalogue) as scene-file data for `param`."""
    k = param.kind
    if k == "float":
        return f32(value)
    if k == "int":
        return int(value)
    if k == "bool":
        return bool(value)
    if k in ("vec3", "color"):
        return [f32(x) for x in value]
    if k == "int3":
        return [int(x) for x in value]
    if k == "bool3":
        return [bool(x) for x in value]
    if k == "polylines":
        if isinstance(value, str):  # the stored JSON; nothing stored stands for the default
            value = json.loads(value) if value else param.default
        return json.loads(json.dumps(value))
    return str(value)


def read(owner, param, attr=None):
    return plain(param, getattr(owner, attr or attr_name(param)))


def is_default(param, value):
    return plain(param, value) == plain(param, param.default)


def write(owner, param, value, attr=None):
    """Set `param` on `owner` from scene-file data; raises ValueError with a readable message
    when the value cannot be held (a wrong type or an unknown enum choice)."""
    attr = attr or attr_name(param)
    k = param.kind
    try:
        if k in VECTOR_KINDS:
            if not isinstance(value, (list, tuple)) or len(value) != 3:
                raise ValueError(f"must be a list of 3 values, found {value!r}")
            conv = {"vec3": float, "color": float, "int3": int, "bool3": bool}[k]
            setattr(owner, attr, tuple(conv(x) for x in value))
        elif k == "float":
            setattr(owner, attr, float(value))
        elif k == "int":
            setattr(owner, attr, int(value))
        elif k == "bool":
            setattr(owner, attr, bool(value))
        elif k == "polylines":
            setattr(owner, attr, json.dumps(value, separators=(",", ":")))
        elif k == "enum":
            if value not in param.choices:
                raise ValueError(f"must be one of {', '.join(param.choices)}; found {value!r}")
            setattr(owner, attr, value)
        else:
            setattr(owner, attr, str(value))
    except (TypeError, OverflowError) as e:
        raise ValueError(f"cannot be set to {value!r} ({e})") from None

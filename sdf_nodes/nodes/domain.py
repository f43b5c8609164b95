"""Domain operations (the query point is moved into the child's space) and distance modifiers
(the child's distance is reshaped). GLSL twins live in glsl/scene/domain.glsl."""
import math

from .. import repetition
from ..catalog import Copies, Derived, Param, Previous, UNBOUNDED, domain
from ..vec import (add, clamp, euler_xyz_matrix, glsl_round, length2, mat3_mul, mat3_transpose,
                   maxcomp, sub, vabs)

SHAPE_COUNT_MAX = 100000  # copies per axis for limited repetition: beyond this it is a mistake


def _corners(b):
    lo, hi = b
    return [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]


def _is_finite_box(b):
    return all(math.isfinite(v) for v in b[0] + b[1])


def _box_of(points):
    return (tuple(min(p[i] for p in points) for i in range(3)),
            tuple(max(p[i] for p in points) for i in range(3)))


def _unbounded():
    return ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3)


def _map_bounds(b, f):
    return _box_of([f(c) for c in _corners(b)]) if _is_finite_box(b) else _unbounded()


def _grow(b, g):
    g = g if isinstance(g, tuple) else (g, g, g)
    return (tuple(v - x for v, x in zip(b[0], g)), tuple(v + x for v, x in zip(b[1], g)))


def _shift(b, o):
    return (add(b[0], o), add(b[1], o))


def _radial_xy(b):
    """Bounds of a shape spun around Z: a square that holds every corner's radius."""
    if not _is_finite_box(b):
        return _unbounded()
    r = max(length2(c[0], c[1]) for c in _corners(b))
    return ((-r, -r, b[0][2]), (r, r, b[1][2]))


# --- translate, rotate, scale, transform -----------------------------------------------------

# Sensitivities (sdf_nodes/fields.py). The child's distance is 1-Lipschitz in its point, so an
# offset moves it at most as fast as the offset (1): q = p - t(p) is (1 + L_t)-Lipschitz, and
# the child's distance at q divided by 1 + L_t is a bound. Translate has no post step of its
# own, so lowering gives it one that only scales (fields.Analysis.scales_moved_point); Transform
# scales in its own.
# Rotate: q = R(θ)ᵀp moves by |ω × q| <= |ω| |p| for an angular velocity ω = J(θ) dθ, where J's
# columns are the unit axes of Rz·Ry·Rx (z, Rz y, Rz Ry x): JᵀJ has eigenvalues 1 and 1 ± sin θy,
# so |ω| <= sqrt(2) |dθ|, and q is (1 + sqrt(2) |p| L)-Lipschitz. That holds only where |p| is
# bounded: within `reach` of the origin (a little past the ball of `radius` that holds the
# child's box, which every turn keeps, |q| = |p|) the distance is divided by 1 + sqrt(2) reach L;
# beyond, |p| - radius stands in (catalog.NodeType.field_region). A child with no finite box
# leaves the field refused (no Lipschitz bound, said on the node).
# Not declared, so refused where a field varies over space: Transform's rotation (about its
# location, under its scale: not done); Scale's factor: d = s d_c(q), q = p/s, moves with s by
# d_c(q) - q·∇d_c(q), which for an exact child is -z·∇d_c (z the nearest surface point: at most
# the child's ball radius) but for a child that is only a 1-Lipschitz bound can reach
# |d_c(q)| + |q| <= 2|q| + that radius; a region as the rotation's, with the field's least factor
# above 0, would make 2 reach / s_min + radius provably safe, but no node builds a child that
# comes near it, so no test could show such a declaration tight (a lower one failing): left
# refused. Periods (a point moves by the cell index x the change), twist and bend rates (by the
# height or length x the change: a region would bound them as it does the rotation; not done).


def _translate_field_bounds(P, I, c):
    """Bounds where a field drives the offset: the child's moved by every offset in its range,
    where that is constant in each copy (a Cell's); unbounded where it varies over space (the
    distance is divided by the step factor then, and can be less than the box's)."""
    lo, hi, L = I["offset"]
    if L != 0.0 or not _is_finite_box(c["shape"]) or not all(math.isfinite(x) for x in (*lo, *hi)):
        return _unbounded()
    return (add(c["shape"][0], lo), add(c["shape"][1], hi))


domain("translate", "Translate", "Moves the shape by `offset`.", "exact",
       [Param("offset", "vec3", (0.0, 0.0, 0.0), subtype="TRANSLATION", sensitivity=1.0)],
       lambda P, c: _shift(c["shape"], P.offset),
       point=lambda p, P: sub(p, P.offset), glsl_point="{p} - {offset}", field_bounds=_translate_field_bounds)


def _rotation_matrices(P):
    return euler_xyz_matrix(*P.rotation)


def _ball_radius(b):
    """The radius about the origin of the ball that holds box b, or None where b is infinite."""
    return max(math.sqrt(sum(x * x for x in c)) for c in _corners(b)) if _is_finite_box(b) else None


def _region(radius):
    # a margin past the ball, so a ray that the ball's distance brings to `reach` steps on
    return {"reach": 1.05 * radius + 1e-3, "radius": radius}


def _rotate_region(P, I, c):
    radius = _ball_radius(c["shape"])
    return "a shape with finite bounds (its bound holds near the shape)" if radius is None else _region(radius)


def _rotate_field_bounds(P, I, c):
    """Every turn keeps the shape in the ball about the origin that holds its box: that ball's
    box, where the angles are constant in each copy (a Cell's); unbounded where they vary over
    space (the distance is divided by the step factor then, and can be less than the box's)."""
    radius = _ball_radius(c["shape"])
    if I["rotation"][2] != 0.0 or radius is None:
        return _unbounded()
    return ((-radius,) * 3, (radius,) * 3)


domain("rotate", "Rotate",
       "Rotates the shape by Euler XYZ angles in radians, as Blender rotates an object: d(R⁻¹p), R = Rz·Ry·Rx.",
       "exact",
       [Param("rotation", "vec3", (0.0, 0.0, 0.0), subtype="EULER",
              sensitivity=lambda P: math.sqrt(2.0) * P.reach)],
       lambda P, c: _map_bounds(c["shape"], lambda v: mat3_mul(euler_xyz_matrix(*P.rotation), v)),
       point=lambda p, P: mat3_mul(P.inverse, p), glsl_point="{inverse} * {p}",
       derived=[Derived("inverse", "mat3", lambda P: mat3_transpose(euler_xyz_matrix(*P.rotation)),
                        glsl="transpose(eulerXyzMatrix({rotation}))")],
       field_bounds=_rotate_field_bounds, field_region=_rotate_region)

domain("scale", "Scale", "Scales the shape uniformly: d(p / s)·s.", "exact",
       [Param("factor", "float", 1.0, 1e-6, None)],
       lambda P, c: _map_bounds(c["shape"], lambda v: tuple(x * P.factor for x in v)),
       point=lambda p, P: tuple(x / P.factor for x in p), post=lambda d, p, P: d * P.factor,
       glsl_point="{p} / {factor}", glsl_post="{d} * {factor}")


def _transform_point(p, P):
    q = mat3_mul(P.inverse, sub(p, P.location))
    return tuple(q[i] / P.scale[i] for i in range(3))


def _transform_bounds(P, c):
    r = euler_xyz_matrix(*P.rotation)
    return _map_bounds(c["shape"], lambda v: add(mat3_mul(r, tuple(v[i] * P.scale[i] for i in range(3))), P.location))


domain("transform", "Transform",
       "Location, Euler XYZ rotation and per-axis scale, as a Blender object's transform. "
       "Non-uniform scale makes the distance a bound (scaled by the smallest factor).",
       "bound",
       # location: the point moves by R⁻¹Δ / scale, at most |Δ| / min_scale, and the distance
       # is multiplied by min_scale: 1
       [Param("location", "vec3", (0.0, 0.0, 0.0), subtype="TRANSLATION", sensitivity=1.0),
        Param("rotation", "vec3", (0.0, 0.0, 0.0), subtype="EULER"),
        Param("scale", "vec3", (1.0, 1.0, 1.0), 1e-6, None, subtype="XYZ")],
       _transform_bounds,
       point=_transform_point, post=lambda d, p, P: d * P.min_scale,
       glsl_point="({inverse} * ({p} - {location})) / {scale}", glsl_post="{d} * {min_scale}",
       derived=[Derived("inverse", "mat3", lambda P: mat3_transpose(euler_xyz_matrix(*P.rotation))),
                Derived("min_scale", "float", lambda P: min(P.scale))],
       # d * min_scale, where the true distance is at most d * max_scale
       shortening=lambda P: min(P.scale) / max(P.scale))


# --- repetition ---------------------------------------------------------------------------------
# Every repetition is the union of its copies, evaluated nearest bounding box first, so that it
# never overestimates for a shape with finite bounds (sdf_nodes/repetition.py says why and how).
# repeat_point, repeat_neighbor_points, limited_point and polar_point are what they evaluated
# before (catalog.Previous: copies="previous", the benchmarks' baseline).

def repeat_point(p, period):
    return tuple(p[i] - period[i] * glsl_round(p[i] / period[i]) if period[i] != 0.0 else p[i]
                 for i in range(3))


def _repeat_bounds(P, c):
    lo, hi = c["shape"]
    return (tuple(-UNBOUNDED if P.period[i] else lo[i] for i in range(3)),
            tuple(UNBOUNDED if P.period[i] else hi[i] for i in range(3)))


MIN_PERIOD = 1e-4  # a tenth of a millimetre: finer repetition is a typo, and float32 loses it


def _period_messages(P):
    if not any(P.period):
        return ["period is zero on every axis, so nothing repeats (use 0 only for axes to leave alone)"]
    tiny = [x for x in P.period if 0.0 < x < MIN_PERIOD]
    if tiny:
        return [f"period {tiny[0]:g} is too small to repeat (at least {MIN_PERIOD:g} m, or 0 to leave the axis alone)"]
    return []


PERIOD = Param("period", "vec3", (2.0, 2.0, 0.0), 0.0, None,
               doc="cell size per axis; 0 leaves that axis unrepeated", subtype="XYZ_LENGTH")


def _lattice(count, previous, limited=False):
    """The Copies of a lattice repetition; count(P): copies per axis, or None for no end. Its own
    cell alone is pRepeat's, clamped to the row where the row ends (pRepeatLimited)."""
    return Copies(lambda P, box: repetition.linear_layout(P.period, count(P), box), repetition.LINEAR_UNIFORMS,
                  repetition.linear_candidates, repetition.LINEAR_OWN, repetition.LINEAR_NEXT,
                  repetition.LINEAR_BEYOND, repetition.LINEAR_COPY, previous,
                  lambda p, q, P: repetition.linear_index(p, q, P.period, count(P)),
                  repetition.LINEAR_INDEX.format(count="{count}" if limited else "vec3(0.0)"),
                  "pRepeatLimited({p}, {period}, {count})" if limited else "pRepeat({p}, {period})")


def repeat_neighbor_points(p, period):
    """The query point in its own cell and in the nearest neighbour cell on each repeated axis:
    no holes for shapes that overhang their cell by less than half a period."""
    base, step = [], []
    for i in range(3):
        s = period[i]
        if s == 0.0:
            base.append(p[i])
            step.append(0.0)
            continue
        c = glsl_round(p[i] / s)
        q = p[i] - s * c
        base.append(q)
        step.append(-s if q >= 0.0 else s)
    axes = [i for i in range(3) if period[i] != 0.0]
    out = []
    for k in range(1 << len(axes)):
        moved = {axes[j] for j in range(len(axes)) if (k >> j) & 1}
        out.append(tuple(base[i] + (step[i] if i in moved else 0.0) for i in range(3)))
    return out


_UNBOUNDED_CAVEAT = ("A shape unbounded along a repeated axis (a plane, another repetition) gives no "
                     "boxes to compare: then the own cell and the neighbour on each axis are evaluated, "
                     "a bound only if the shape reaches no farther than that neighbour.")

domain("repeat", "Repeat",
       "Infinite repetition along the axes whose period is not 0 (the original stays in place): the "
       "union of every copy. Each point evaluates its own cell's copy and, nearest bounding box first, "
       "the neighbouring copies whose box is nearer than the best distance so far, so a shape off-centre "
       "in its cell or overhanging it leaves no holes, and one well inside its cell costs one evaluation "
       "away from the cell borders. A bound for any shape with finite bounds along the repeated axes; "
       "exact near the surface of an exact shape whose copies do not overlap. " + _UNBOUNDED_CAVEAT,
       "bound", [PERIOD], _repeat_bounds,
       copies=_lattice(lambda P: None, Previous(lambda p, P: [repeat_point(p, P.period)], "pRepeat({p}, {period})")),
       check=lambda P: _period_messages(P), unbounded=True)

domain("repeat_neighbors", "Repeat (Neighbour-Checked)",
       "The same as Repeat, which now checks the neighbouring copies itself (this node evaluated the "
       "own and the nearest neighbour cell on each axis every time); kept so that scenes using it load.",
       "bound", [PERIOD], _repeat_bounds,
       copies=_lattice(lambda P: None, Previous(
           lambda p, P: repeat_neighbor_points(p, P.period), "pRepeatNeighbor({p}, {period}, {i})",
           "int({cell_count})")),
       derived=[Derived("cell_count", "float", lambda P: float(1 << sum(1 for x in P.period if x != 0.0)))],
       check=lambda P: _period_messages(P), unbounded=True)


def limited_point(p, period, count):
    out = []
    for i in range(3):
        s, n = period[i], max(count[i], 1.0)
        if s == 0.0:
            out.append(p[i])
            continue
        o = -0.5 * (n - 1.0)
        cell = clamp(glsl_round(p[i] / s - o), 0.0, n - 1.0)
        out.append(p[i] - s * (cell + o))
    return tuple(out)


def _limited_bounds(P, c):
    g = tuple(0.5 * P.period[i] * (max(P.count[i], 1.0) - 1.0) for i in range(3))
    return _grow(c["shape"], g)


domain("repeat_limited", "Repeat (Limited)",
       "`count` copies per axis spaced by `period`, centred on the original: their union, evaluated as "
       "Repeat evaluates, so a bound for any shape with finite bounds along the repeated axes. "
       + _UNBOUNDED_CAVEAT, "bound",
       [Param("period", "vec3", (2.0, 2.0, 0.0), 0.0, None, subtype="XYZ_LENGTH"),
        Param("count", "int3", (3, 3, 1), 1, SHAPE_COUNT_MAX, doc="copies per axis")],
       _limited_bounds,
       copies=_lattice(lambda P: P.count, Previous(lambda p, P: [limited_point(p, P.period, P.count)],
                                                   "pRepeatLimited({p}, {period}, {count})"), limited=True),
       check=lambda P: _period_messages(P) if any(P.period) else [])


def _mirror_bounds(P, c):
    lo, hi = c["shape"]
    nlo, nhi = list(lo), list(hi)
    for i in range(3):
        if P.axes[i]:
            m = max(hi[i], 0.0)
            nlo[i], nhi[i] = -m, m
    return tuple(nlo), tuple(nhi)


domain("mirror", "Mirror", "Mirrors the positive side of the shape across the chosen axes: q = |p|.",
       "bound",
       [Param("axes", "bool3", (True, False, False), doc="mirror across X, Y, Z")],
       _mirror_bounds,
       point=lambda p, P: tuple(abs(p[i]) if P.axes[i] else p[i] for i in range(3)),
       glsl_point="mix({p}, abs({p}), {axes})")


def polar_point(p, P):
    r = length2(p[0], p[1])
    a = math.atan2(p[1], p[0])
    a -= P.sector * glsl_round(a / P.sector)
    return (r * math.cos(a), r * math.sin(a), p[2])


domain("polar_repeat", "Polar Repeat",
       "`count` copies around the Z axis (the copy on +X is the original): their union, evaluated "
       "nearest bounding box first as Repeat evaluates, so a bound for any shape. A shape that reaches "
       "the axis (or is unbounded) makes every copy a candidate: `count` box tests per evaluation.",
       "bound",
       [Param("count", "int", 6, 1, 10000)],
       lambda P, c: _radial_xy(c["shape"]),
       copies=Copies(lambda P, box: repetition.polar_layout(P.count, box), repetition.POLAR_UNIFORMS,
                     repetition.polar_candidates, repetition.POLAR_OWN, repetition.POLAR_NEXT,
                     repetition.POLAR_BEYOND, repetition.POLAR_COPY,
                     Previous(lambda p, P: [polar_point(p, P)], "pPolar({p}, {sector})"),
                     lambda p, q, P: repetition.polar_index(p, q, P.count), repetition.POLAR_INDEX),
       derived=[Derived("sector", "float", lambda P: 2.0 * math.pi / max(P.count, 1))])


# --- deformations -------------------------------------------------------------------------------

domain("elongate", "Elongate",
       "Stretches the shape by inserting `amount` on each side of its centre along each axis.",
       "bound",
       # p - clamp(p, -h, h) moves by at most |Δh|, and inside the core (q = 0) the added depth
       # min(maxComp(|p| - h), 0) by at most max |Δh_i|: 1
       [Param("amount", "vec3", (0.5, 0.0, 0.0), 0.0, None, subtype="XYZ_LENGTH", sensitivity=1.0)],
       lambda P, c: _grow(c["shape"], P.amount),
       point=lambda p, P: tuple(p[i] - clamp(p[i], -P.amount[i], P.amount[i]) for i in range(3)),
       # Inside the stretched core the shape's own distance is its origin's; the core's depth is
       # added only where that is inside, or a shape beside its origin gains an interior there.
       post=lambda d, p, P: d + (min(maxcomp(sub(vabs(p), P.amount)), 0.0) if d <= 0.0 else 0.0),
       glsl_point="{p} - clamp({p}, -{amount}, {amount})",
       glsl_post="{d} + min(maxComp(abs({p}) - {amount}), 0.0) * step({d}, 0.0)")


def twist_point(p, P):
    a = P.rate * p[2]
    c, s = math.cos(a), math.sin(a)
    return (c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2])


domain("twist", "Twist",
       "Twists the shape around Z by `rate` radians per metre of height (not a bound at high rates).",
       "approx",
       [Param("rate", "float", 1.0, subtype="NONE")],
       lambda P, c: _radial_xy(c["shape"]),
       point=twist_point, glsl_point="pTwist({p}, {rate})")


def bend_point(p, P):
    a = P.rate * p[0]
    c, s = math.cos(a), math.sin(a)
    return (c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2])


def _bend_bounds(P, c):
    b = c["shape"]
    if not _is_finite_box(b):
        return _unbounded()
    r = max(length2(v[0], v[2]) for v in _corners(b))
    return ((-r, b[0][1], -r), (r, b[1][1], r))


domain("bend", "Bend",
       "Bends the shape in the XZ plane by `rate` radians per metre along X (not a bound at high rates).",
       "approx",
       [Param("rate", "float", 0.5)],
       _bend_bounds, point=bend_point, glsl_point="pBend({p}, {rate})")


# --- distance modifiers -------------------------------------------------------------------------

domain("unsigned", "Unsigned", "The unsigned distance outside, 0 inside: max(d, 0).", "exact", [],
       lambda P, c: c["shape"], post=lambda d, p, P: max(d, 0.0), glsl_post="max({d}, 0.0)")

domain("round", "Round", "Grows the surface outward by `radius`, rounding its edges: d − r.", "exact",
       [Param("radius", "float", 0.05, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],  # d - r: 1
       lambda P, c: _grow(c["shape"], P.radius),
       post=lambda d, p, P: d - P.radius, glsl_post="{d} - {radius}")

domain("onion", "Onion", "Hollows the shape into a shell of half thickness `thickness`: |d| − t.",
       "exact",
       [Param("thickness", "float", 0.05, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],  # |d| - t: 1
       lambda P, c: _grow(c["shape"], P.thickness),
       post=lambda d, p, P: abs(d) - P.thickness, glsl_post="abs({d}) - {thickness}")


# --- displace -----------------------------------------------------------------------------------

def _displace_bounds(P, c):
    return _grow(c["shape"], max(P.strength * P.offset, 0.0))


def _displace_field_bounds(P, I, c):
    """Bounds where a field drives `offset`: the shape's grown by the most it moves outward."""
    lo, hi, _ = I["offset"]
    grow = max(P.strength * lo, P.strength * hi, 0.0)
    if not math.isfinite(grow) or not _is_finite_box(c["shape"]):
        return _unbounded()
    return _grow(c["shape"], grow)


domain("displace", "Displace",
       "Moves the surface outward by `strength` × `offset`: link `offset` to a field (Noise, Math of "
       "Position) to displace it point by point. The distance d − strength × offset is divided by "
       "1 + |strength| × the field's Lipschitz bound (sdf_nodes/fields.py), so it stays a bound.",
       "bound",
       # strength: its sensitivity is |offset|, and offset's range where a field drives it is
       # not among the resolved parameters: none declared (refused where it varies)
       [Param("strength", "float", 1.0, doc="how far an offset of 1 moves the surface", subtype="DISTANCE"),
        Param("offset", "float", 0.0, doc="the displacement: a field, or one number (then the shape grows)",
              sensitivity=lambda P: abs(P.strength))],
       _displace_bounds, post=lambda d, p, P: d - P.strength * P.offset,
       glsl_post="{d} - {strength} * {offset}", category="Modifiers",
       field_bounds=_displace_field_bounds)

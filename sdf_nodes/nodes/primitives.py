"""Primitive shapes. Distances follow Inigo Quilez's formulas, turned so that every axis-aligned
shape has its axis along Blender's Z. Each Python function mirrors its GLSL twin in
glsl/scene/primitives.glsl line for line."""
import math

from ..catalog import Derived, Param, UNBOUNDED, centered_bounds, primitive
from ..vec import (clamp, dot, length, length2, maxcomp, normalize, sign, sub, vabs, vmax)

CENTER = Param("center", "vec3", (0.0, 0.0, 0.0), doc="centre in world space", subtype="TRANSLATION")
# Sensitivity (sdf_nodes/fields.py): a distance d(p - center) moves at most as fast as the centre,
# and one of `radius` - r by as much as r; a field may drive these over space.
MOVING_CENTER = Param("center", "vec3", (0.0, 0.0, 0.0), doc="centre in world space", subtype="TRANSLATION",
                      sensitivity=1.0)


def _len(*components):
    return math.sqrt(sum(c * c for c in components))


# --- sphere -------------------------------------------------------------------------------------

def _sphere(p, P):
    return length(sub(p, P.center)) - P.radius


def _centered_field_bounds(size, size_param):
    """Bounds where fields drive `center` or a size: the box of the largest size around every
    centre the field gives (I: each parameter's range, sdf_nodes/fields.py), so a repetition's
    search and the bounding boxes hold for every value, a Cell's per-copy size among them.
    size(I) -> the largest half extents; unbounded where a range is not finite, or where a
    field varies over space (L > 0): the distance is then divided by the step factor and can be
    less than the distance to the box, which a stand-in for it must never exceed."""
    def bounds(P, I, _):
        if I["center"][2] != 0.0 or I[size_param][2] != 0.0:  # a colour's field moves nothing
            return ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3)
        lo, hi, _ = I["center"]
        h = tuple(max(x, 0.0) for x in size(I))
        out = (tuple(a - b for a, b in zip(lo, h)), tuple(a + b for a, b in zip(hi, h)))
        if not all(math.isfinite(x) for x in (*out[0], *out[1])):
            return ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3)
        return out
    return bounds


primitive(
    "sphere", "Sphere", "Sphere of `radius` around `center`.", "exact",
    [MOVING_CENTER, Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _sphere, "fSphere({p} - {center}, {radius})",
    lambda P, _: centered_bounds(P.center, (P.radius,) * 3),
    field_bounds=_centered_field_bounds(lambda I: (I["radius"][1],) * 3, "radius"), mirror="xyz")


# --- box ----------------------------------------------------------------------------------------

def box_distance(q, b):
    """Exact signed box at the origin with half extents b."""
    d = sub(vabs(q), b)
    return length(vmax(d, 0.0)) + min(maxcomp(d), 0.0)


primitive(
    "box", "Box", "Axis-aligned box with half extents `half_size`.", "exact",
    [MOVING_CENTER, Param("half_size", "vec3", (0.5, 0.5, 0.5), 0.0, None, subtype="XYZ_LENGTH", sensitivity=1.0)],
    lambda p, P: box_distance(sub(p, P.center), P.half_size),
    "fBox({p} - {center}, {half_size})",
    lambda P, _: centered_bounds(P.center, P.half_size),
    field_bounds=_centered_field_bounds(lambda I: I["half_size"][1], "half_size"), mirror="xyz")


# --- round box ----------------------------------------------------------------------------------

def _round_box(p, P):
    r = min(P.radius, *P.half_size)
    q = sub(vabs(sub(p, P.center)), tuple(b - r for b in P.half_size))
    return length(vmax(q, 0.0)) + min(maxcomp(q), 0.0) - r


primitive(
    "round_box", "Round Box",
    "Box with edges rounded by `radius`, inside its outer `half_size`.", "exact",
    [MOVING_CENTER, Param("half_size", "vec3", (0.5, 0.5, 0.5), 0.0, None, subtype="XYZ_LENGTH", sensitivity=2.0),
     Param("radius", "float", 0.1, 0.0, None, doc="rounding, at most the smallest half size",
           subtype="DISTANCE", sensitivity=2.0)],
    _round_box, "fRoundBox({p} - {center}, {half_size}, {radius})",
    lambda P, _: centered_bounds(P.center, P.half_size))


# --- cylinder -----------------------------------------------------------------------------------

def _cylinder(p, P):
    q = sub(p, P.center)
    dx = length2(q[0], q[1]) - P.radius
    dy = abs(q[2]) - P.half_height
    return min(max(dx, dy), 0.0) + length2(max(dx, 0.0), max(dy, 0.0))


primitive(
    "cylinder", "Cylinder", "Capped cylinder, axis Z.", "exact",
    [MOVING_CENTER, Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("half_height", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _cylinder, "fCylinder({p} - {center}, {radius}, {half_height})",
    lambda P, _: centered_bounds(P.center, (P.radius, P.radius, P.half_height)))


# --- capsule ------------------------------------------------------------------------------------

def _capsule(p, P):
    pa, ba = sub(p, P.a), sub(P.b, P.a)
    h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-12), 0.0, 1.0)
    return length(sub(pa, tuple(x * h for x in ba))) - P.radius


def _capsule_bounds(P, _):
    lo = tuple(min(a, b) - P.radius for a, b in zip(P.a, P.b))
    hi = tuple(max(a, b) + P.radius for a, b in zip(P.a, P.b))
    return lo, hi


primitive(
    "capsule", "Capsule", "The segment from `a` to `b` swept by `radius`.", "exact",
    # an end moved by e moves every point of the segment by at most |e|: sensitivity 1
    [Param("a", "vec3", (0.0, 0.0, -0.5), subtype="TRANSLATION", sensitivity=1.0),
     Param("b", "vec3", (0.0, 0.0, 0.5), subtype="TRANSLATION", sensitivity=1.0),
     Param("radius", "float", 0.25, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _capsule, "fCapsule({p}, {a}, {b}, {radius})", _capsule_bounds)


# --- torus --------------------------------------------------------------------------------------

def _torus(p, P):
    q = sub(p, P.center)
    return length2(length2(q[0], q[1]) - P.major_radius, q[2]) - P.minor_radius


def _torus_bounds(P, _):
    """The box around a torus in the XY plane, and around any arc of one (capped torus)."""
    r = P.major_radius + P.minor_radius
    return centered_bounds(P.center, (r, r, P.minor_radius))


primitive(
    "torus", "Torus", "Ring in the XY plane around `center`.", "exact",
    [MOVING_CENTER, Param("major_radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("minor_radius", "float", 0.15, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _torus, "fTorus({p} - {center}, {major_radius}, {minor_radius})", _torus_bounds)


# --- plane --------------------------------------------------------------------------------------

def _plane_bounds(P, _):
    """A plane whose normal is an axis bounds that axis on one side (the ground, z <= offset);
    any other is unbounded every way."""
    lo, hi = [-UNBOUNDED] * 3, [UNBOUNDED] * 3
    n = P.unit_normal
    axes = [i for i in range(3) if n[i] != 0.0]
    if len(axes) == 1:
        i = axes[0]
        if n[i] > 0.0:
            hi[i] = P.offset
        else:
            lo[i] = -P.offset
    return tuple(lo), tuple(hi)


primitive(
    "plane", "Plane", "Half-space below the plane `dot(p, normal) = offset`.", "exact",
    [Param("normal", "vec3", (0.0, 0.0, 1.0), doc="normalised before use; must not be zero",
           subtype="DIRECTION"),
     # the normal turns the plane about the origin, by |p| x the angle at p: no bound
     Param("offset", "float", 0.0, subtype="DISTANCE", sensitivity=1.0)],
    lambda p, P: dot(p, P.unit_normal) - P.offset,
    "fPlane({p}, {unit_normal}, {offset})", _plane_bounds,
    derived=[Derived("unit_normal", "vec3", lambda P: normalize(P.normal) if any(P.normal) else (0.0, 0.0, 1.0))],
    check=lambda P: [] if any(P.normal) else ["normal must not be the zero vector"],
    unbounded=True)


# --- capped cone --------------------------------------------------------------------------------

def _cone(p, P):
    q0 = sub(p, P.center)
    h, r1, r2 = P.half_height, P.radius_bottom, P.radius_top
    qx, qy = length2(q0[0], q0[1]), q0[2]
    k2x, k2y = r2 - r1, 2.0 * h
    cax = qx - min(qx, r1 if qy < 0.0 else r2)
    cay = abs(qy) - h
    t = clamp(((r2 - qx) * k2x + (h - qy) * k2y) / max(k2x * k2x + k2y * k2y, 1e-12), 0.0, 1.0)
    cbx, cby = qx - r2 + k2x * t, qy - h + k2y * t
    s = -1.0 if (cbx < 0.0 and cay < 0.0) else 1.0
    return s * math.sqrt(min(cax * cax + cay * cay, cbx * cbx + cby * cby))


def _cone_bounds(P, _):
    r = max(P.radius_bottom, P.radius_top)
    return centered_bounds(P.center, (r, r, P.half_height))


primitive(
    "cone", "Cone", "Capped cone along Z, `radius_bottom` at -half_height, `radius_top` at +half_height.",
    "exact",
    # each moves a point of the surface, at height s·half_height (s in [-1, 1]), by at most
    # the change (|s|, (1-s)/2, (1+s)/2 of it), and an exact distance by no more: 1
    [MOVING_CENTER, Param("half_height", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("radius_bottom", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("radius_top", "float", 0.0, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _cone, "fCappedCone({p} - {center}, {half_height}, {radius_bottom}, {radius_top})", _cone_bounds)


# --- ellipsoid ----------------------------------------------------------------------------------

def _ellipsoid(p, P):
    q = sub(p, P.center)
    r = tuple(max(x, 1e-9) for x in P.radii)
    k0 = _len(*(q[i] / r[i] for i in range(3)))
    k1 = _len(*(q[i] / (r[i] * r[i]) for i in range(3)))
    if k1 == 0.0:
        return -min(r)
    return k0 * (k0 - 1.0) / k1


primitive(
    "ellipsoid", "Ellipsoid", "Ellipsoid with semi-axes `radii` (Quilez's improved approximation).",
    "approx",
    # no sensitivity: the approximation's Lipschitz bound, in the point or the radii, is not
    # derived (it is not 1 in the point), so a field that varies over space is refused on both
    [CENTER, Param("radii", "vec3", (0.6, 0.4, 0.3), 0.0, None, subtype="XYZ_LENGTH")],
    _ellipsoid, "fEllipsoid({p} - {center}, {radii})",
    lambda P, _: centered_bounds(P.center, P.radii))


# --- hexagonal prism ----------------------------------------------------------------------------

K_HEX = (-0.8660254037844386, 0.5, 0.5773502691896258)


def _hex_prism(p, P):
    q = vabs(sub(p, P.center))
    a, hh = P.radius, P.half_height
    m = 2.0 * min(K_HEX[0] * q[0] + K_HEX[1] * q[1], 0.0)
    x, y = q[0] - m * K_HEX[0], q[1] - m * K_HEX[1]
    cx = clamp(x, -K_HEX[2] * a, K_HEX[2] * a)
    dx = length2(x - cx, y - a) * sign(y - a)
    dy = q[2] - hh
    return min(max(dx, dy), 0.0) + length2(max(dx, 0.0), max(dy, 0.0))


def _hex_bounds(P, _):
    r = P.radius * 2.0 / math.sqrt(3.0)
    return centered_bounds(P.center, (r, P.radius, P.half_height))


primitive(
    "hex_prism", "Hex Prism",
    "Hexagonal prism along Z; `radius` is the apothem (centre to the flat sides at ±Y).", "exact",
    # the apothem scales the hexagon: its corners, at 2/sqrt(3) x the apothem, move fastest
    [MOVING_CENTER, Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=2.0 / math.sqrt(3.0)),
     Param("half_height", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _hex_prism, "fHexPrism({p} - {center}, {radius}, {half_height})", _hex_bounds)


# --- triangular prism ---------------------------------------------------------------------------

def _tri_prism(p, P):
    q0 = sub(p, P.center)
    q = vabs(q0)
    return max(q[2] - P.half_height,
               max(q[0] * 0.8660254037844386 + q0[1] * 0.5, -q0[1]) - P.radius * 0.5)


def _tri_bounds(P, _):
    return centered_bounds(P.center, (P.radius * 0.8660254037844386 * 2.0, P.radius, P.half_height))


primitive(
    "tri_prism", "Triangle Prism",
    "Equilateral triangular prism along Z, apex toward +Y; `radius` is twice the inradius.", "bound",
    # a max of planes: radius enters as -radius/2, half_height as -half_height
    [MOVING_CENTER, Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=0.5),
     Param("half_height", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _tri_prism, "fTriPrism({p} - {center}, {radius}, {half_height})", _tri_bounds,
    # the largest of the face planes' distances against the distance to the bounding box: as
    # little as 0.45 of it outside the box's corners beside the apex (sampled, tests/test_clearance.py)
    shortening=lambda P: 0.4)


# --- box frame ----------------------------------------------------------------------------------

def _box_frame(p, P):
    q0 = sub(vabs(sub(p, P.center)), P.half_size)
    e = P.thickness
    q = tuple(abs(q0[i] + e) - e for i in range(3))

    def part(x, y, z):
        return length(vmax((x, y, z), 0.0)) + min(max(x, y, z), 0.0)

    return min(part(q0[0], q[1], q[2]), part(q[0], q0[1], q[2]), part(q[0], q[1], q0[2]))


primitive(
    "box_frame", "Box Frame", "The edges of a box, each a bar of half width `thickness`.", "exact",
    # half_size moves the edges, and every point of the bars, by at most |change|; the bars
    # reach 2 x thickness inward, so their inner corner moves diagonally by 2·sqrt(2) x it
    [MOVING_CENTER, Param("half_size", "vec3", (0.5, 0.5, 0.5), 0.0, None, subtype="XYZ_LENGTH", sensitivity=1.0),
     Param("thickness", "float", 0.05, 0.0, None, subtype="DISTANCE", sensitivity=2.0 * math.sqrt(2.0))],
    _box_frame, "fBoxFrame({p} - {center}, {half_size}, {thickness})",
    lambda P, _: centered_bounds(P.center, P.half_size))


# --- octahedron ---------------------------------------------------------------------------------

def _octahedron(p, P):
    q = vabs(sub(p, P.center))
    s = P.size
    m = q[0] + q[1] + q[2] - s
    if 3.0 * q[0] < m:
        r = q
    elif 3.0 * q[1] < m:
        r = (q[1], q[2], q[0])
    elif 3.0 * q[2] < m:
        r = (q[2], q[0], q[1])
    else:
        return m * 0.57735027
    k = clamp(0.5 * (r[2] - r[1] + s), 0.0, s)
    return length((r[0], r[1] - s + k, r[2] - k))


primitive(
    "octahedron", "Octahedron", "Regular octahedron with vertices `size` from the centre on each axis.",
    "exact",
    # the vertices move by the change, the faces by 1/sqrt(3) of it
    [MOVING_CENTER, Param("size", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _octahedron, "fOctahedron({p} - {center}, {size})",
    lambda P, _: centered_bounds(P.center, (P.size,) * 3))


# --- pyramid ------------------------------------------------------------------------------------

def pyramid_unit(px, py, pz, h):
    """Quilez's pyramid with a unit square base in the XY plane and apex at z = h. His formula
    measures to the four sloping faces only; below and inside, the base face is added."""
    if pz <= 0.0:
        return length2(length2(max(abs(px) - 0.5, 0.0), max(abs(py) - 0.5, 0.0)), pz)
    m2 = h * h + 0.25
    px, py = abs(px), abs(py)
    if py > px:
        px, py = py, px
    px -= 0.5
    py -= 0.5
    qx, qy, qz = py, h * pz - 0.5 * px, h * px + 0.5 * pz
    s = max(-qx, 0.0)
    t = clamp((qy - 0.5 * py) / (m2 + 0.25), 0.0, 1.0)
    a = m2 * (qx + s) * (qx + s) + qy * qy
    b = m2 * (qx + 0.5 * t) * (qx + 0.5 * t) + (qy - m2 * t) * (qy - m2 * t)
    d2 = 0.0 if min(qy, -qx * m2 - qy * 0.5) > 0.0 else min(a, b)
    d = math.sqrt((d2 + qz * qz) / m2) * sign(max(qz, -pz))
    return d if d > 0.0 else max(d, -pz)


def _pyramid(p, P):
    w = max(2.0 * P.half_size, 1e-9)
    q = sub(p, P.center)
    return pyramid_unit(q[0] / w, q[1] / w, q[2] / w, P.height / w) * w


def _pyramid_bounds(P, _):
    c = P.center
    return ((c[0] - P.half_size, c[1] - P.half_size, c[2]),
            (c[0] + P.half_size, c[1] + P.half_size, c[2] + P.height))


primitive(
    "pyramid", "Pyramid", "Square pyramid: base of half width `half_size` at `center`, apex `height` above.",
    "exact",
    # half_size scales the base in X and Y together: a base corner moves by sqrt(2) x the
    # change; height scales Z: the apex moves by the change
    [MOVING_CENTER, Param("half_size", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=math.sqrt(2.0)),
     Param("height", "float", 1.0, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _pyramid, "fPyramid({p} - {center}, {half_size}, {height})", _pyramid_bounds)


# --- rounded cylinder ---------------------------------------------------------------------------

def _rounded_cylinder(p, P):
    q = sub(p, P.center)
    rb = min(P.rounding, P.radius, P.half_height)
    dx = length2(q[0], q[1]) - P.radius + rb
    dy = abs(q[2]) - P.half_height + rb
    return min(max(dx, dy), 0.0) + length2(max(dx, 0.0), max(dy, 0.0)) - rb


primitive(
    "rounded_cylinder", "Rounded Cylinder", "Cylinder along Z with its rims rounded by `rounding`.",
    "exact",
    # a rectangle's exact distance (1-Lipschitz in its corner) less rb, rb = min(rounding,
    # radius, half_height): radius moves the corner by the change, or (where rb = radius)
    # the other side and rb by it: 2; rounding moves the corner diagonally and rb: 1 + sqrt(2)
    [MOVING_CENTER, Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=2.0),
     Param("half_height", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=2.0),
     Param("rounding", "float", 0.1, 0.0, None, subtype="DISTANCE", sensitivity=1.0 + math.sqrt(2.0))],
    _rounded_cylinder, "fRoundedCylinder({p} - {center}, {radius}, {half_height}, {rounding})",
    lambda P, _: centered_bounds(P.center, (P.radius, P.radius, P.half_height)))


# --- capped torus -------------------------------------------------------------------------------

def _capped_torus(p, P):
    q = sub(p, P.center)
    sx, cy = P.aperture_sc[:2]
    x, y, z = abs(q[0]), q[1], q[2]
    k = x * sx + y * cy if cy * x > sx * y else length2(x, y)
    ra, rb = P.major_radius, P.minor_radius
    return math.sqrt(max(x * x + y * y + z * z + ra * ra - 2.0 * ra * k, 0.0)) - rb


primitive(
    "capped_torus", "Capped Torus",
    "Arc of a torus in the XY plane, open toward -Y, spanning ±`aperture` radians from +Y.", "exact",
    # the distance to an arc less minor_radius: major_radius moves the arc by the change;
    # aperture moves its ends along the circle, by major_radius x the change
    [MOVING_CENTER, Param("major_radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("minor_radius", "float", 0.1, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("aperture", "float", 2.0, 0.0, math.pi, subtype="ANGLE", sensitivity=lambda P: P.major_radius)],
    _capped_torus,
    "fCappedTorus({p} - {center}, {aperture_sc}.xy, {major_radius}, {minor_radius})",
    _torus_bounds,
    derived=[Derived("aperture_sc", "vec3",
                     lambda P: (math.sin(P.aperture), math.cos(P.aperture), 0.0))])


# --- chain link ---------------------------------------------------------------------------------

def _link(p, P):
    q = sub(p, P.center)
    y = max(abs(q[1]) - P.half_length, 0.0)
    return length2(length2(q[0], y) - P.major_radius, q[2]) - P.minor_radius


def _link_bounds(P, _):
    r = P.major_radius + P.minor_radius
    return centered_bounds(P.center, (r, r + P.half_length, P.minor_radius))


primitive(
    "link", "Link", "Chain link in the XY plane, stretched along Y by `half_length`.", "exact",
    # the distance to a stadium-shaped curve less minor_radius: each moves the curve by at
    # most the change
    [MOVING_CENTER, Param("half_length", "float", 0.3, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("major_radius", "float", 0.3, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
     Param("minor_radius", "float", 0.08, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
    _link, "fLink({p} - {center}, {half_length}, {major_radius}, {minor_radius})", _link_bounds)

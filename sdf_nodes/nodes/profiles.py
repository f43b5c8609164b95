"""2D profiles (a distance in the XY plane, read from p.xy) and the nodes that turn a profile
into a shape: Extrude along Z and Revolve about Z. GLSL twins in glsl/scene/profiles.glsl.

A profile is evaluated at z = 0 (Extrude and Revolve hand it (x, y, 0)), so its bounds are a
rectangle in that plane and the bounding-box test of sdf_nodes.program stays a lower bound.
Formulas after Inigo Quilez's 2D distance-function articles, each exact unless marked.
"""
import math

from ..catalog import UNBOUNDED, Param, domain, profile
from ..vec import clamp

TAU = 2.0 * math.pi
# An angle this close to a full turn is a full turn (the float32 uniform cannot hold 2π exactly).
FULL_TURN = TAU - 1e-4


def _rect(hx, hy):
    return ((-hx, -hy, 0.0), (hx, hy, 0.0))


def box2(x, y, hx, hy):
    qx, qy = abs(x) - hx, abs(y) - hy
    return math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0)


def segment2(x, y, ax, ay, bx, by):
    """Unsigned distance from (x, y) to the segment a-b."""
    px, py, ex, ey = x - ax, y - ay, bx - ax, by - ay
    h = clamp((px * ex + py * ey) / max(ex * ex + ey * ey, 1e-30), 0.0, 1.0)
    return math.hypot(px - ex * h, py - ey * h)


def polygon(x, y, R, n):
    # Fold the point into the sector of one edge (|angle| <= π/n about +X): the nearest edge
    # of a regular polygon is that sector's edge, a segment at the apothem.
    sector = TAU / n
    a = math.atan2(y, x)
    b = a - sector * math.floor((a + sector / 2) / sector)
    r = math.hypot(x, y)
    qx, qy = r * math.cos(b), r * math.sin(b)
    dx = qx - R * math.cos(math.pi / n)
    dy = abs(qy) - R * math.sin(math.pi / n)
    return math.hypot(dx, dy) if dy > 0.0 else dx


def star(x, y, R, r_in, n):
    # Fold into the half-sector [0, π/n] between an outer tip (R, 0) and the next inner corner:
    # the boundary there is one segment, and the reflections keep it the nearest piece.
    half = math.pi / n
    a = math.atan2(y, x)
    b = abs(a - 2 * half * math.floor((a + half) / (2 * half)))
    rho = math.hypot(x, y)
    qx, qy = rho * math.cos(b), rho * math.sin(b)
    bx, by = r_in * math.cos(half), r_in * math.sin(half)
    d = segment2(qx, qy, R, 0.0, bx, by)
    inside = (bx - R) * qy - by * (qx - R) > 0.0  # the origin's side of the line tip-corner
    return -d if inside else d


def arc(x, y, R, aperture, thickness):
    # Symmetric about +Y: past the aperture the nearest point is the arc's end.
    x = abs(x)
    s, c = math.sin(aperture), math.cos(aperture)
    if c * x > s * y:
        d = math.hypot(x - R * s, y - R * c)
    else:
        d = abs(math.hypot(x, y) - R)
    return d - thickness


# Sensitivities (sdf_nodes/fields.py): each exact profile's distance moves by no more than its
# outline does. Radii, half sides, end points and thicknesses move it by at most the change (1);
# a rounded rectangle's radius moves both half sides' inset and the offset (1 + sqrt(2)), and a
# half side where the radius is clamped to it also the radius (2); an arc's aperture moves its
# ends along the circle by radius x the change. Sides and points are counts: none.
profile("circle", "Circle", "A circle about the origin: `|p.xy| - radius`.", "exact",
        [Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0)],
        lambda p, P: math.hypot(p[0], p[1]) - P.radius,
        "fCircle({p}.xy, {radius})", lambda P, c: _rect(P.radius, P.radius))

profile("rectangle", "Rectangle", "A rectangle about the origin, `half_x` by `half_y`.", "exact",
        [Param("half_x", "float", 0.5, 0.0, None, doc="half the width along X", subtype="DISTANCE", sensitivity=1.0),
         Param("half_y", "float", 0.3, 0.0, None, doc="half the height along Y", subtype="DISTANCE", sensitivity=1.0)],
        lambda p, P: box2(p[0], p[1], P.half_x, P.half_y),
        "fRectangle({p}.xy, vec2({half_x}, {half_y}))", lambda P, c: _rect(P.half_x, P.half_y))


def _round_rect(p, P):
    r = min(P.radius, P.half_x, P.half_y)
    return box2(p[0], p[1], P.half_x - r, P.half_y - r) - r


profile("rounded_rectangle", "Rounded Rectangle",
        "A rectangle with its corners rounded by `radius` (at most the smaller half side).", "exact",
        [Param("half_x", "float", 0.5, 0.0, None, doc="half the width along X", subtype="DISTANCE", sensitivity=2.0),
         Param("half_y", "float", 0.3, 0.0, None, doc="half the height along Y", subtype="DISTANCE", sensitivity=2.0),
         Param("radius", "float", 0.1, 0.0, None, doc="corner radius", subtype="DISTANCE",
               sensitivity=1.0 + math.sqrt(2.0))],
        _round_rect, "fRoundedRectangle({p}.xy, vec2({half_x}, {half_y}), {radius})",
        lambda P, c: _rect(P.half_x, P.half_y))

profile("polygon", "Regular Polygon",
        "A regular polygon of `sides` sides, its corners at `radius`, an edge facing +X.", "exact",
        [Param("radius", "float", 0.5, 0.0, None, doc="distance of the corners from the centre", subtype="DISTANCE",
               sensitivity=1.0),
         Param("sides", "int", 6, 3, 1000)],
        lambda p, P: polygon(p[0], p[1], P.radius, P.sides),
        "fPolygon({p}.xy, {radius}, {sides})", lambda P, c: _rect(P.radius, P.radius))

profile("star", "Star", "A star of `points` tips at `radius`, its inner corners at `inner_radius`, a tip on +X.",
        "exact",
        [Param("radius", "float", 0.5, 0.0, None, doc="distance of the tips from the centre", subtype="DISTANCE",
               sensitivity=1.0),
         Param("inner_radius", "float", 0.25, 0.0, None, doc="distance of the inner corners", subtype="DISTANCE",
               sensitivity=1.0),
         Param("points", "int", 5, 2, 1000)],
        lambda p, P: star(p[0], p[1], P.radius, P.inner_radius, P.points),
        "fStar({p}.xy, {radius}, {inner_radius}, {points})",
        lambda P, c: _rect(max(P.radius, P.inner_radius), max(P.radius, P.inner_radius)))

profile("arc", "Arc",
        "A circular arc of `radius` reaching `aperture` radians either side of +Y, `thickness` either side of "
        "the line, with round ends.", "exact",
        [Param("radius", "float", 0.5, 0.0, None, subtype="DISTANCE", sensitivity=1.0),
         Param("aperture", "float", 2.0, 0.0, math.pi, doc="half the arc's angle (π is a full ring)", subtype="ANGLE",
               sensitivity=lambda P: P.radius),
         Param("thickness", "float", 0.05, 0.0, None, doc="half the stroke's width", subtype="DISTANCE",
               sensitivity=1.0)],
        lambda p, P: arc(p[0], p[1], P.radius, P.aperture, P.thickness),
        "fArc({p}.xy, {radius}, {aperture}, {thickness})",
        lambda P, c: _rect(P.radius + P.thickness, P.radius + P.thickness))

profile("segment", "Segment",
        "A straight stroke from (`ax`, `ay`) to (`bx`, `by`), `thickness` either side, with round ends.", "exact",
        [Param("ax", "float", -0.5, doc="start, X", subtype="DISTANCE", sensitivity=1.0),
         Param("ay", "float", 0.0, doc="start, Y", subtype="DISTANCE", sensitivity=1.0),
         Param("bx", "float", 0.5, doc="end, X", subtype="DISTANCE", sensitivity=1.0),
         Param("by", "float", 0.0, doc="end, Y", subtype="DISTANCE", sensitivity=1.0),
         Param("thickness", "float", 0.05, 0.0, None, doc="half the stroke's width", subtype="DISTANCE",
               sensitivity=1.0)],
        lambda p, P: segment2(p[0], p[1], P.ax, P.ay, P.bx, P.by) - P.thickness,
        "fSegment({p}.xy, vec2({ax}, {ay}), vec2({bx}, {by})) - {thickness}",
        lambda P, c: ((min(P.ax, P.bx) - P.thickness, min(P.ay, P.by) - P.thickness, 0.0),
                      (max(P.ax, P.bx) + P.thickness, max(P.ay, P.by) + P.thickness, 0.0)))


def _moved_point(p, P):
    # the profile's own frame: undo the offset, then the turn
    x, y = p[0] - P.x, p[1] - P.y
    c, s = math.cos(P.angle), math.sin(P.angle)
    return (c * x + s * y, -s * x + c * y, 0.0)


def _moved_bounds(P, c, x=None, y=None):
    """The child's box turned and moved; x, y: the offset's ranges (lo, hi), else P's."""
    lo, hi = c["shape"]
    x, y = x or (P.x, P.x), y or (P.y, P.y)
    cs, sn = math.cos(P.angle), math.sin(P.angle)
    corners = [(cs * a - sn * b, sn * a + cs * b) for a in (lo[0], hi[0]) for b in (lo[1], hi[1])]
    return ((min(q[0] for q in corners) + x[0], min(q[1] for q in corners) + y[0], 0.0),
            (max(q[0] for q in corners) + x[1], max(q[1] for q in corners) + y[1], 0.0))


def _moved_field_bounds(P, I, c):
    """As Translate's (domain.py): the offsets' ranges where constant in each copy, else unbounded."""
    ranges = (*I["x"][:2], *I["y"][:2], *c["shape"][0], *c["shape"][1])
    if I["x"][2] != 0.0 or I["y"][2] != 0.0 or not all(math.isfinite(v) for v in ranges):
        return ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3)
    return _moved_bounds(P, c, I["x"][:2], I["y"][:2])


# The 3D Translate and Rotate would take a profile out of its plane, so profiles have their own.
domain("profile_transform", "Profile Transform",
       "Moves a profile in its plane: turned by `angle` about the origin, then moved by (`x`, `y`).", "exact",
       # x and y move the point by the change (1): the child's distance is divided by
       # 1 + L_x + L_y (at least 1 + the offset's Lipschitz bound) in the step lowering adds,
       # as Translate's (domain.py); the angle moves it by |p| x the change: none
       [Param("x", "float", 0.0, subtype="DISTANCE", sensitivity=1.0),
        Param("y", "float", 0.0, subtype="DISTANCE", sensitivity=1.0),
        Param("angle", "float", 0.0, subtype="ANGLE")],
       _moved_bounds, point=_moved_point, glsl_point="pProfileTransform({p}, vec2({x}, {y}), {angle})",
       category="Profiles", input_dims=2, dims=2, field_bounds=_moved_field_bounds)


# --- profile to shape ----------------------------------------------------------------------

def taper_scale(z, P):
    """The profile's scale at height z: 1 at the bottom, 1 - taper at the top (constant past
    the caps, so the field stays continuous above and below)."""
    h = max(P.half_height, 1e-30)
    return 1.0 - P.taper * (clamp(z, -h, h) + h) / (2.0 * h)


def extrude_point(p, P):
    s = taper_scale(p[2], P)
    return (p[0] / s, p[1] / s, 0.0)


def extrude_post(d, p, P):
    # The profile inset by the rounding and the height shortened by it, then grown back by it:
    # the top and bottom edges rounded, the outline in plan kept. The two distances have
    # orthogonal gradients (the profile's is horizontal), so the corner formula of a rectangle
    # in their plane stays a bound for any exact profile.
    r = P.rounding
    wx = d * taper_scale(p[2], P) + r
    wz = abs(p[2]) - P.half_height + r
    return min(max(wx, wz), 0.0) + math.hypot(max(wx, 0.0), max(wz, 0.0)) - r


def _extrude_bounds(P, c):
    lo, hi = c["shape"]
    s = (1.0, 1.0 - P.taper)
    return ((min(lo[0] * k for k in s), min(lo[1] * k for k in s), -P.half_height),
            (max(hi[0] * k for k in s), max(hi[1] * k for k in s), P.half_height))


def _extrude_check(P):
    if P.rounding > P.half_height:
        yield f"rounding {P.rounding:g} is more than half_height {P.half_height:g}: the top and bottom would pass each other"


domain("extrude", "Extrude",
       "A profile extruded along Z, `half_height` either side of z = 0, its top and bottom edges rounded by `rounding`, "
       "scaled by `1 - taper` at the top. Exact for an exact profile with no rounding or taper; rounding "
       "keeps a bound; taper overestimates (by up to √(1 + (taper·reach / (2·half_height))²), reach "
       "being the profile's distance from the Z axis).", "approx",
       # the corner formula is 1-Lipschitz in (wx, wz): half_height moves wz by the change (1),
       # but under a taper also the scale at z (by |taper z| / 2h², unbounded: a field there is
       # then reported on the node); rounding moves wx, wz and the offset (1 + sqrt(2)); taper
       # scales the point by |p|: none
       [Param("half_height", "float", 0.3, 0.0, None, subtype="DISTANCE",
              sensitivity=lambda P: 1.0 if P.taper == 0.0 else math.inf),
        Param("rounding", "float", 0.0, 0.0, None, doc="radius of the rounded edges", subtype="DISTANCE",
              sensitivity=1.0 + math.sqrt(2.0)),
        Param("taper", "float", 0.0, -10.0, 0.99, doc="how much smaller the top is: 0 straight, 0.5 half the size",
              subtype="FACTOR")],
       _extrude_bounds, point=extrude_point, post=extrude_post,
       glsl_point="pExtrude({p}, {half_height}, {taper})",
       glsl_post="fOpExtrude({d}, {p}, {half_height}, {rounding}, {taper})",
       category="Profiles", check=_extrude_check, input_dims=2)


def revolve_point(p, P):
    return (math.hypot(p[0], p[1]) - P.offset, p[2], 0.0)


def wedge(p, angle):
    """A bound of the distance to the wedge of angles 0..angle about Z (from +X towards +Y):
    each side a half-plane through the axis, kept by max (a convex wedge) or min."""
    h1 = -p[1]
    h2 = p[1] * math.cos(angle) - p[0] * math.sin(angle)
    return max(h1, h2) if angle <= math.pi else min(h1, h2)


def revolve_post(d, p, P):
    return d if P.angle >= FULL_TURN else max(d, wedge(p, P.angle))


def _revolve_bounds(P, c):
    lo, hi = c["shape"]
    R = max(abs(P.offset + lo[0]), abs(P.offset + hi[0]))
    return ((-R, -R, lo[1]), (R, R, hi[1]))


domain("revolve", "Revolve",
       "A profile turned about Z: its X is the distance from the axis less `offset`, its Y is Z; "
       "`angle` radians from +X towards +Y (2π is a full turn). Exact for an exact profile turned "
       "full circle; a partial turn is the full one cut by a wedge, a bound.", "bound",
       # offset moves the profile's X by the change (1); the angle turns the wedge's side about
       # the axis, by |p| x the change: none
       [Param("offset", "float", 0.5, doc="the profile's origin's distance from the axis", subtype="DISTANCE",
              sensitivity=1.0),
        Param("angle", "float", TAU, 0.0, TAU, doc="how far round it turns", subtype="ANGLE")],
       _revolve_bounds, point=revolve_point, post=revolve_post,
       glsl_point="pRevolve({p}, {offset})", glsl_post="fOpRevolve({d}, {p}, {angle})",
       category="Profiles", input_dims=2,
       # the wedge's planes meet at the axis at any angle: off that edge their larger one can be
       # as little of the distance as the angle makes it
       shortening=lambda P: 1.0 if P.angle >= FULL_TURN else 0.0)


# --- outlines of any shape: Blender curves and text -----------------------------------------

# A square with a square hole: the default shows what the even-odd rule does.
_SQUARE_WITH_HOLE = [
    {"closed": True, "points": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]},
    {"closed": True, "points": [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]},
]


def _curve_bounds(P, c):
    box = P.polylines.box
    if box is None:
        return ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    r = max(P.thickness, 0.0)
    return ((box[0][0] - r, box[0][1] - r, 0.0), (box[1][0] + r, box[1][1] + r, 0.0))


def _curve_check(P):
    if not P.polylines.segments:
        yield "the curve is empty: it has no polylines"


profile("curve", "Curve Object",
        "Outlines in the XY plane: a Blender curve or text object's evaluated splines in its local XY plane "
        "(the add-on's node picks the object; a scene file holds the points). Closed polylines fill by the "
        "even-odd rule (a polyline inside another is a hole: letters' counters); open ones are strokes "
        "`thickness` either side; with `fill` off every polyline is a stroke. The exact distance to the "
        "polylines; a Bézier spline is flattened at its resolution, within the bound its node states.",
        "exact",
        [Param("polylines", "polylines", _SQUARE_WITH_HOLE,
               doc="the outlines: a list of {closed, points: [[x, y], ...]}"),
         Param("thickness", "float", 0.02, 0.0, None, doc="half the width of open strokes", subtype="DISTANCE",
               sensitivity=1.0),
         Param("fill", "bool", True, doc="closed polylines are regions (off: every polyline is a stroke)")],
        lambda p, P: P.polylines.distance(p[0], p[1], P.thickness, P.fill),
        "fCurve({polylines}({p}.xy), {thickness}, {fill})", _curve_bounds, check=_curve_check, cost=8)

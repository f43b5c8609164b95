"""The building of docs/building.md ("Cutting with Booleans"), as three node types:

  window_grid  the window cutter (subD in docs/building.md): a grid of openings with arched tops, limited
               to the facades of a box so that corners, roof and base stay whole. Subtract it
               from a box with the same centre and half size.
  floors       the hollow (floorD in docs/building.md): one room per storey with a hole through the slabs
               between them. Subtract it from the box to leave walls and floor slabs.
  building     both, cut from a box, in one node with an artist's parameters (storeys, windows
               per facade, ...) and one GLSL function, fBuilding.

The first two are primitives that make the cutter solid, not operations on an input, because
the cut depends on the box's size (the facades it must stay on) and a primitive shows in the
node editor exactly what that pseudo-code computes: the solid you subtract. docs/building.md
sets out these choices and the slips in the pseudo-code.

Every function below is the Python twin of the function of the same meaning in
glsl/scene/building.glsl, line for line. Sizes that depend only on the parameters (how many
windows fit, the clamped window size) are computed once here, as derived uniforms; where a
field drives a parameter they read (a Cell's value: one building per copy of a repetition),
the shader computes them per point with bldFit*, the twins of _building_fit, and the CPU
evaluator recomputes them from the copy's numbers (sdf_nodes/fields.py, following).
"""
import dataclasses
import math

from ..catalog import Derived, Param, centered_bounds, primitive
from ..vec import add, clamp, length2
from .primitives import box_distance

# What the GLSL returns for "nothing here" (no window fits, no storey fits): far, but finite so
# that min, max and negation stay ordinary numbers.
FAR = 1e10
# Counts are floor()ed from lengths; a spacing that divides a facade exactly must not lose a
# window to rounding.
FIT_TOLERANCE = 1e-6


# --- the twins of glsl/scene/building.glsl ----------------------------------------------------------

def repeat_clamped(x, s, n):
    """pRepeatClamped: offset of x from the nearest of n cell centres spaced s apart, centred on 0."""
    o = 0.5 * (n - 1.0)
    return x - s * (clamp(math.floor(x / s + o + 0.5), 0.0, n - 1.0) - o)


def window_profile(qx, qy, w):
    """fWindowProfile: one opening in the facade plane; w = (half width, half height, rise)."""
    ex, ey = abs(qx) - w[0], abs(qy) - w[1]
    rect = length2(max(ex, 0.0), max(ey, 0.0)) + min(max(ex, ey), 0.0)
    if w[2] <= 1e-3 * w[0]:
        return rect
    r = (w[0] * w[0] + w[2] * w[2]) / (2.0 * w[2])
    arch = min(qy - (w[1] - w[2]), length2(qx, qy - (w[1] - r)) - r)
    return max(rect, arch)


def window_rows(u, v, n, half_depth, spacing, count, w, depth):
    """fWindowRows: the windows of one pair of opposite facades."""
    if min(count[0], count[1]) < 0.5:
        return FAR
    cu = repeat_clamped(u, spacing[0], count[0])
    o = 0.5 * (count[1] - 1.0)
    row = clamp(math.floor(v / spacing[1] + o + 0.5), 0.0, count[1] - 1.0)
    cv = v - spacing[1] * (row - o)
    near_row = clamp(row + (1.0 if cv >= 0.0 else -1.0), 0.0, count[1] - 1.0)
    cv_near = v - spacing[1] * (near_row - o)
    profile = min(window_profile(cu, cv, w), window_profile(cu, cv_near, w))
    ex, ey = profile, abs(abs(n) - half_depth) - depth
    return min(max(ex, ey), 0.0) + length2(max(ex, 0.0), max(ey, 0.0))


def window_grid(p, half, spacing, count, wx, wy, depth):
    """fWindowGrid: the window cutter of a box of half extents `half` (subD)."""
    front = window_rows(p[0], p[2], p[1], half[1], (spacing[0], spacing[2]), (count[0], count[2]), wx, depth)
    side = window_rows(p[1], p[2], p[0], half[0], (spacing[1], spacing[2]), (count[1], count[2]), wy, depth)
    return min(front, side)


def floors(p, room, pitch, count, hole):
    """fFloors: the storeys' hollow with its holes (floorD)."""
    if count < 0.5:
        return FAR
    e = (p[0], p[1], repeat_clamped(p[2], pitch, count))
    floor_d = box_distance(e, room)
    if hole <= 0.0:
        return floor_d
    shaft = max(length2(p[0], p[1]) - hole, abs(p[2]) - (0.5 * (count - 1.0) * pitch + room[2]))
    return min(floor_d, shaft)


def building(p, half, room, spacing, count, wx, wy, depth, hole):
    """fBuilding: "Combined Result", the box cut by both."""
    d = box_distance(p, half)
    sub_d = window_grid(p, half, spacing, count, wx, wy, depth)
    floor_d = floors(p, room, spacing[2], count[2], hole)
    d = max(d, -sub_d)
    d = max(d, -floor_d)
    return d


def building_material(p, half, room, spacing, count, wx, wy, depth, hole, wall_color, interior_color):
    """mBuilding: the wall colour on the box's own surface, the interior colour on the cuts."""
    d = box_distance(p, half)
    sub_d = window_grid(p, half, spacing, count, wx, wy, depth)
    floor_d = floors(p, room, spacing[2], count[2], hole)
    cut = -min(sub_d, floor_d)
    return (cut, interior_color) if cut > d else (d, wall_color)


# --- fitting windows and storeys to a box (once per edit, on the CPU) ------------------------------

def fit_count(length, pitch, margin):
    """How many cells of `pitch` fit along `length` keeping `margin` of wall at both ends:
    n·pitch <= length − margin. With each opening at most pitch − margin wide, centred in its
    cell, that leaves at least `margin` between openings and at each end (the corner piers)."""
    return float(max(math.floor((length - margin) / pitch + FIT_TOLERANCE), 0))


def fit_window(half_width, half_height, arch, pitch_u, pitch_v, margin_u, margin_v):
    """(half width, half height, rise) of an opening clamped to its cell, keeping the margins;
    None when nothing of it is left. The rise is arch · half width (1 = semicircle), and never
    more than the opening is tall."""
    hw = min(half_width, 0.5 * (pitch_u - margin_u))
    hh = min(half_height, 0.5 * (pitch_v - margin_v))
    if hw <= 0.0 or hh <= 0.0:
        return None
    return (hw, hh, min(clamp(arch, 0.0, 1.0) * hw, 2.0 * hh))


NO_WINDOW = (0.0, 0.0, 0.0)


def _grid_fit(P):
    """Counts and openings of the window_grid node, from its box and spacing."""
    hx, hy, hz = P.half_size
    sx, sy, sz = P.spacing
    m = P.margin
    rows = fit_count(2.0 * hz, sz, m)
    wx = fit_window(0.5 * P.window_width, 0.5 * P.window_height, P.arch, sx, sz, m, m)
    wy = fit_window(0.5 * P.window_width, 0.5 * P.window_height, P.arch, sy, sz, m, m)
    cx = fit_count(2.0 * hx, sx, m) if wx else 0.0
    cy = fit_count(2.0 * hy, sy, m) if wy else 0.0
    return (cx, cy, rows), wx or NO_WINDOW, wy or NO_WINDOW


def _floors_fit(P):
    """Room half extents, storey count and hole radius of the floors node. A room whose half
    extent comes out negative (walls thicker than half the box) is empty: the box distance of a
    negative size is positive everywhere, so nothing is hollowed and no skin is left."""
    hx, hy, hz = P.half_size
    room = (hx - P.wall_thickness, hy - P.wall_thickness, 0.5 * (P.storey_height - P.floor_thickness))
    count = fit_count(2.0 * hz, P.storey_height, P.floor_thickness) if min(room) > 0.0 else 0.0
    hole = min(P.hole_radius, room[0], room[1]) if min(room) > 0.0 else 0.0
    return room, count, hole


def whole(x, lo, hi):
    """bldWhole: an int parameter from a field (a float per copy) as the node takes it: a whole
    number in its range. Typed-in and folded values are whole and in range already."""
    return clamp(float(math.floor(x)), lo, hi)


def _storeys(P):
    return whole(P.storeys, 1.0, 1000.0)


def _windows(n):
    return whole(n, 0.0, 1000.0)


def building_height(P):
    """Ground to the top of the roof: the storeys and one more slab, the roof."""
    return _storeys(P) * P.storey_height + P.floor_thickness


def _building_fit(P):
    """Everything fBuilding takes, from the artist's parameters. The windows of each facade are
    spread evenly: pitch = (facade − wall) / windows, so that with openings at most
    pitch − wall wide the corner piers and the piers between windows are at least a wall
    thickness. Rows are the storeys; an opening is at most a room tall."""
    t, ft, h = P.wall_thickness, P.floor_thickness, P.storey_height
    nx, ny = _windows(P.windows_x), _windows(P.windows_y)
    height = building_height(P)
    half = (0.5 * P.width, 0.5 * P.depth, 0.5 * height)
    room = (half[0] - t, half[1] - t, 0.5 * (h - ft))
    pitch_x = (P.width - t) / nx if nx >= 1 else 1.0
    pitch_y = (P.depth - t) / ny if ny >= 1 else 1.0
    hw, hh = 0.5 * P.window_width, 0.5 * P.window_height
    wx = fit_window(hw, hh, P.arch, pitch_x, h, t, ft) if nx >= 1 and pitch_x > 0.0 else None
    wy = fit_window(hw, hh, P.arch, pitch_y, h, t, ft) if ny >= 1 and pitch_y > 0.0 else None
    count = (nx if wx else 0.0, ny if wy else 0.0, _storeys(P))
    spacing = (pitch_x if wx else 1.0, pitch_y if wy else 1.0, h)
    hole = min(P.hole_radius, room[0], room[1]) if min(room) > 0.0 else 0.0
    return {"origin": add(P.center, (0.0, 0.0, half[2])), "half_size": half, "room": room,
            "spacing": spacing, "count": count, "window_x": wx or NO_WINDOW, "window_y": wy or NO_WINDOW,
            # Through the wall and as far again into the room, so that no skin is left at the
            # wall's inner face; the corner piers keep it off the side walls.
            "cut_depth": 2.0 * t, "hole": hole}


def _fit_field(key):
    return lambda P: _building_fit(P)[key]


# --- the node types -------------------------------------------------------------------------------

BOX_CENTER = Param("center", "vec3", (0.0, 0.0, 0.0), doc="centre of the box it cuts", subtype="TRANSLATION")
BOX_HALF = Param("half_size", "vec3", (4.0, 3.0, 6.15), 0.0, None,
                 doc="half extents of the box it cuts", subtype="XYZ_LENGTH")
ARCH = Param("arch", "float", 1.0, 0.0, 1.0,
             doc="arched top: 0 square, 1 semicircle (rise = arch × half width)", subtype="FACTOR")
WINDOW_WIDTH = Param("window_width", "float", 1.0, 0.0, None, doc="opening width", subtype="DISTANCE")
WINDOW_HEIGHT = Param("window_height", "float", 1.6, 0.0, None,
                      doc="opening height, arch included", subtype="DISTANCE")
STOREY_HEIGHT = Param("storey_height", "float", 3.0, 0.1, None, doc="floor to floor", subtype="DISTANCE")
FLOOR_THICKNESS = Param("floor_thickness", "float", 0.3, 0.01, None,
                        doc="thickness of each slab, the ground slab and the roof", subtype="DISTANCE")
WALL_THICKNESS = Param("wall_thickness", "float", 0.3, 0.01, None, subtype="DISTANCE")


def per_cell(*params):
    """The building's sizes and counts may be driven by a field that is constant in each copy of
    a repetition (a Cell's outputs: Lipschitz bound 0 there, so each copy's building is exact),
    not by one that varies over space: counts jump, and a window fitted to a width that changes
    along the facade has no Lipschitz bound. An infinite sensitivity says so (sdf_nodes/fields.py
    names the node where such a field varies)."""
    return [dataclasses.replace(p, sensitivity=math.inf) for p in params]


# The centre may move with any field: the distance at p - centre changes by at most its move.
MOVING_BOX_CENTER = dataclasses.replace(BOX_CENTER, sensitivity=1.0)


def _box_field_bounds(I, out):
    """The cutters' box where fields (a Cell's, per copy) drive them: every centre the centre's
    range gives, the largest half size, `out` more across the facades (the openings' depth)."""
    clo, chi = I["center"][0], I["center"][1]
    h = tuple(max(x, 0.0) for x in I["half_size"][1])
    reach = (h[0] + max(out, 0.0), h[1] + max(out, 0.0), h[2])
    return (tuple(clo[i] - reach[i] for i in range(3)), tuple(chi[i] + reach[i] for i in range(3)))


def _grid_distance(p, P):
    return window_grid(tuple(p[i] - P.center[i] for i in range(3)), P.half_size, P.spacing, P.count,
                       P.window_x, P.window_y, P.depth)


primitive(
    "window_grid", "Window Grid",
    "The window cutter of a box: openings with arched tops in rows and columns "
    "on all four facades, as many as fit with `margin` of wall between them, at the corners, under "
    "the roof and above the base. Subtract it from a box with the same `center` and `half_size`.",
    "bound",
    [MOVING_BOX_CENTER, *per_cell(
        BOX_HALF,
        Param("spacing", "vec3", (2.5, 2.5, 3.0), 0.01, None,
              doc="window pitch along X (on the ±Y facades), along Y (on the ±X facades) and between rows",
              subtype="XYZ_LENGTH"),
        WINDOW_WIDTH, WINDOW_HEIGHT, ARCH,
        Param("depth", "float", 0.6, 0.0, None,
              doc="how far an opening reaches into the wall from the facade (and as far out); "
                  "more than the wall is thick cuts through", subtype="DISTANCE"),
        Param("margin", "float", 0.3, 0.0, None,
              doc="wall kept whole between windows, at the corners, under the roof and above the base",
              subtype="DISTANCE"))],
    _grid_distance,
    "fWindowGrid({p} - {center}, {half_size}, {spacing}, {count}, {window_x}, {window_y}, {depth})",
    lambda P, _: centered_bounds(P.center, (P.half_size[0] + P.depth, P.half_size[1] + P.depth, P.half_size[2])),
    cost=8,
    derived=[Derived("count", "vec3", lambda P: _grid_fit(P)[0],
                     "bldGridCount({half_size}, {spacing}, {window_width}, {window_height}, {arch}, {margin})"),
             Derived("window_x", "vec3", lambda P: _grid_fit(P)[1],
                     "bldGridWindow({window_width}, {window_height}, {arch}, ({spacing}).xz, {margin})"),
             Derived("window_y", "vec3", lambda P: _grid_fit(P)[2],
                     "bldGridWindow({window_width}, {window_height}, {arch}, ({spacing}).yz, {margin})")],
    field_bounds=lambda P, I, _: _box_field_bounds(I, I["depth"][1]),
    category="Building")


def _floors_distance(p, P):
    return floors(tuple(p[i] - P.center[i] for i in range(3)), P.room, P.storey_height, P.count, P.hole)


primitive(
    "floors", "Floors (Hollow)",
    "The hollow inside a box, storey by storey: one room per storey inside "
    "walls of `wall_thickness`, between slabs of `floor_thickness`, joined by a round hole "
    "through the slabs between storeys (not the ground slab or the roof). Subtract it from a "
    "box with the same `center` and `half_size` to leave walls and floors.",
    "bound",
    [MOVING_BOX_CENTER, *per_cell(
        BOX_HALF, STOREY_HEIGHT, FLOOR_THICKNESS, WALL_THICKNESS,
        Param("hole_radius", "float", 0.8, 0.0, None, doc="radius of the hole through the slabs, at the "
              "centre of the footprint; 0 for none", subtype="DISTANCE"))],
    _floors_distance,
    "fFloors({p} - {center}, {room}, {storey_height}, {count}, {hole})",
    lambda P, _: centered_bounds(P.center, P.half_size),
    cost=6,
    derived=[Derived("room", "vec3", lambda P: _floors_fit(P)[0],
                     "bldFloorsRoom({half_size}, {storey_height}, {floor_thickness}, {wall_thickness})"),
             Derived("count", "float", lambda P: _floors_fit(P)[1],
                     "bldFloorsCount({half_size}, {storey_height}, {floor_thickness}, {wall_thickness})"),
             Derived("hole", "float", lambda P: _floors_fit(P)[2],
                     "bldFloorsHole({half_size}, {storey_height}, {floor_thickness}, {wall_thickness}, "
                     "{hole_radius})")],
    field_bounds=lambda P, I, _: _box_field_bounds(I, 0.0),
    category="Building")


def _building_args(p, P):
    return (tuple(p[i] - P.origin[i] for i in range(3)), P.half_size, P.room, P.spacing, P.count,
            P.window_x, P.window_y, P.cut_depth, P.hole)


# The derived values in GLSL (bldFit* in glsl/scene/building.glsl, the twins of _building_fit),
# for where a field (a Cell, one building per copy) drives a parameter they read.
_OPENING = "{wall_thickness}, {window_width}, {window_height}, {arch}, {storey_height}, {floor_thickness}"
BUILDING_FIT = (
    ("origin", "vec3", "bldFitOrigin({center}, {storeys}, {storey_height}, {floor_thickness})"),
    ("half_size", "vec3", "bldFitHalf({width}, {depth}, {storeys}, {storey_height}, {floor_thickness})"),
    ("room", "vec3", "bldFitRoom({width}, {depth}, {wall_thickness}, {storey_height}, {floor_thickness})"),
    ("spacing", "vec3", "bldFitSpacing({width}, {depth}, {windows_x}, {windows_y}, " + _OPENING + ")"),
    ("count", "vec3", "bldFitCount({width}, {depth}, {windows_x}, {windows_y}, {storeys}, " + _OPENING + ")"),
    ("window_x", "vec3", "bldFitWindow({width}, {windows_x}, " + _OPENING + ")"),
    ("window_y", "vec3", "bldFitWindow({depth}, {windows_y}, " + _OPENING + ")"),
    ("cut_depth", "float", "bldFitCutDepth({wall_thickness})"),
    ("hole", "float", "bldFitHole({hole_radius}, {width}, {depth}, {wall_thickness}, {storey_height}, "
                      "{floor_thickness})"),
)


def _building_field_bounds(P, I, _children):
    """The box of every building the fields' ranges allow (a Cell's: one per copy), for the
    repetition's search of its copies: the widest footprint and the tallest height
    (storeys x storey height + roof, each at the most its range gives), around every centre the
    centre's range gives. Ranges are (lo, hi, L) per parameter (sdf_nodes/fields.py)."""
    def hi(name):
        return max(I[name][1], 0.0)
    storeys = whole(I["storeys"][1], 1.0, 1000.0) if math.isfinite(I["storeys"][1]) else 1000.0
    clo, chi = I["center"][0], I["center"][1]
    height = storeys * hi("storey_height") + hi("floor_thickness")
    # a negative storey height or slab makes a shorter building (or none): its box is under the ground
    bottom = min(0.0, storeys * min(I["storey_height"][0], 0.0) + min(I["floor_thickness"][0], 0.0))
    return ((clo[0] - 0.5 * hi("width"), clo[1] - 0.5 * hi("depth"), clo[2] + bottom),
            (chi[0] + 0.5 * hi("width"), chi[1] + 0.5 * hi("depth"), chi[2] + height))


BUILDING_ARGS = "{p} - {origin}, {half_size}, {room}, {spacing}, {count}, {window_x}, {window_y}, {cut_depth}, {hole}"

primitive(
    "building", "Building",
    "A building: a box of `storeys` storeys, hollowed into rooms between floor slabs, with "
    "`windows_x` arched windows on each facade facing ±Y and `windows_y` on each facing ±X, "
    "spread evenly and kept off the corners and the roof. Height: storeys × storey_height + "
    "floor_thickness (the roof slab). The whole cutting sequence of docs/building.md in one node.",
    "bound",
    [Param("center", "vec3", (0.0, 0.0, 0.0), doc="centre of the footprint, at ground level",
           subtype="TRANSLATION", sensitivity=1.0),
     *per_cell(Param("width", "float", 8.0, 0.01, None, doc="footprint along X", subtype="DISTANCE"),
               Param("depth", "float", 6.0, 0.01, None, doc="footprint along Y", subtype="DISTANCE"),
               Param("storeys", "int", 4, 1, 1000),
               STOREY_HEIGHT, FLOOR_THICKNESS, WALL_THICKNESS,
               Param("windows_x", "int", 3, 0, 1000, doc="windows per storey on each facade facing ±Y"),
               Param("windows_y", "int", 2, 0, 1000, doc="windows per storey on each facade facing ±X"),
               WINDOW_WIDTH, WINDOW_HEIGHT, ARCH,
               Param("hole_radius", "float", 0.0, 0.0, None,
                     doc="a round hole through the floors between storeys, at the centre (a stairwell); "
                         "0 for none", subtype="DISTANCE")),
     Param("interior_color", "color", (0.22, 0.2, 0.19), 0.0, None,
           doc="colour of the surfaces the cuts make: window reveals, rooms, slab edges", subtype="COLOR")],
    lambda p, P: building(*_building_args(p, P)),
    f"fBuilding({BUILDING_ARGS})",
    lambda P, _: centered_bounds(P.origin, P.half_size),
    derived=[Derived(name, gtype, _fit_field(name), glsl) for name, gtype, glsl in BUILDING_FIT],
    field_bounds=_building_field_bounds,
    material=lambda p, P: building_material(*_building_args(p, P), P.color, P.interior_color),
    glsl_material=f"mBuilding({BUILDING_ARGS}, {{color}}, {{interior_color}})",
    # Its windows and rooms are centred clamped cells, its stairwell at the centre: mirror
    # symmetric in X and Y about the footprint's centre (not in Z: the arches).
    category="Building", cost=20, mirror="xy")

__all__ = ["repeat_clamped", "window_profile", "window_rows", "window_grid", "floors", "building",
           "building_material", "building_height", "fit_count", "fit_window"]

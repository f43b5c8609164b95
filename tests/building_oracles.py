"""Independent inside tests for the building node types, written from the description in
docs/building.md (where each window and room is), not from the distance functions: windows are
listed one by one, arches tested as circles, rooms as boxes. tests/oracles.py samples their
surfaces to give a brute-force distance. The parameters are chosen small (about a metre) so a
3 cm sampling grid resolves walls and slabs, and so that no clamp of the fitting rules binds:
what is written here is the whole shape."""
import math


def in_opening(u, v, hw, hh, rise):
    """(u, v) inside an opening of half width hw, half height hh, arch rise `rise`, centred."""
    if abs(u) > hw or abs(v) > hh:
        return False
    spring = hh - rise
    if rise <= 0.0 or v <= spring:
        return True
    r = (hw * hw + rise * rise) / (2.0 * rise)  # the circle through both springing points and the crown
    return u * u + (v - (hh - r)) ** 2 < r * r


def centres(n, pitch):
    """n cell centres `pitch` apart, centred on 0."""
    return [(i - (n - 1) / 2.0) * pitch for i in range(n)]


# --- window_grid: the cutter solid ---------------------------------------------------------------

GRID = {"half_size": [0.7, 0.5, 0.6], "spacing": [0.5, 0.45, 0.55], "window_width": 0.25,
        "window_height": 0.35, "arch": 0.6, "depth": 0.15, "margin": 0.1}
# (1.4 − 0.1) / 0.5 → 2 columns along X, (1.0 − 0.1) / 0.45 → 2 along Y, (1.2 − 0.1) / 0.55 → 2 rows.
GRID_X, GRID_Y, GRID_Z = centres(2, 0.5), centres(2, 0.45), centres(2, 0.55)


def in_window_grid(p):
    x, y, z = p
    hw, hh, rise = 0.125, 0.175, 0.6 * 0.125
    if abs(abs(y) - 0.5) <= 0.15:  # within `depth` of a ±Y facade
        if any(in_opening(x - cx, z - cz, hw, hh, rise) for cx in GRID_X for cz in GRID_Z):
            return True
    if abs(abs(x) - 0.7) <= 0.15:  # within `depth` of a ±X facade
        if any(in_opening(y - cy, z - cz, hw, hh, rise) for cy in GRID_Y for cz in GRID_Z):
            return True
    return False


# --- floors: the hollow ----------------------------------------------------------------------------

FLOORS = {"half_size": [0.6, 0.45, 0.55], "storey_height": 0.5, "floor_thickness": 0.08,
          "wall_thickness": 0.08, "hole_radius": 0.15}
# (1.1 − 0.08) / 0.5 → 2 storeys, rooms 0.42 tall centred at z = ±0.25.


def in_floors(p):
    x, y, z = p
    in_room = abs(x) < 0.52 and abs(y) < 0.37 and any(abs(z - c) < 0.21 for c in (-0.25, 0.25))
    in_hole = math.hypot(x, y) < 0.15 and abs(z) < 0.46  # lowest floor to highest ceiling
    return in_room or in_hole


# --- building ----------------------------------------------------------------------------------------

BUILDING = {"center": [0.0, 0.0, -0.75], "width": 1.4, "depth": 1.0, "storeys": 2, "storey_height": 0.7,
            "floor_thickness": 0.1, "wall_thickness": 0.1, "windows_x": 2, "windows_y": 1,
            "window_width": 0.3, "window_height": 0.4, "arch": 1.0, "hole_radius": 0.2}


def building_inside(params):
    """The inside test of a building from its parameters, as docs/building.md describes it:
    ground at center.z, a slab of floor_thickness under every storey and one on top (the roof),
    walls of wall_thickness, on each facade `windows` openings spread at pitch
    (facade − wall) / windows, one row per storey centred in the room. Sizes must be such that
    the fitting clamps do not bind (the tests choose them so)."""
    cx, cy, cz = params["center"]
    W, D, n = params["width"], params["depth"], params["storeys"]
    H, ft, t = params["storey_height"], params["floor_thickness"], params["wall_thickness"]
    nx, ny = params["windows_x"], params["windows_y"]
    hw, hh = params["window_width"] / 2.0, params["window_height"] / 2.0
    rise = params.get("arch", 1.0) * hw
    hole = params.get("hole_radius", 0.0)
    top = n * H + ft
    cols_x = [-W / 2 + t / 2 + (i + 0.5) * (W - t) / nx for i in range(nx)]
    cols_y = [-D / 2 + t / 2 + (i + 0.5) * (D - t) / ny for i in range(ny)]
    rows = [ft + k * H + (H - ft) / 2 for k in range(n)]

    def inside(p):
        x, y, z = p[0] - cx, p[1] - cy, p[2] - cz
        if not (abs(x) < W / 2 and abs(y) < D / 2 and 0.0 < z < top):
            return False
        in_room = (abs(x) < W / 2 - t and abs(y) < D / 2 - t and
                   any(ft + k * H < z < (k + 1) * H for k in range(n)))
        if in_room:
            return False
        if hole > 0 and math.hypot(x, y) < hole and ft < z < n * H:
            return False
        # >= : an opening meets the room it opens into with no sheet of wall between them
        if abs(y) >= D / 2 - t and any(in_opening(x - c, z - r, hw, hh, rise) for c in cols_x for r in rows):
            return False
        if abs(x) >= W / 2 - t and any(in_opening(y - c, z - r, hw, hh, rise) for c in cols_y for r in rows):
            return False
        return True
    return inside


SHAPES = {
    "window_grid": (GRID, in_window_grid, 0.9),
    "floors": (FLOORS, in_floors, 0.65),
    "building": (BUILDING, building_inside(BUILDING), 0.85),
}

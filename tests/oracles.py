"""Independent oracles for the primitive tests: for each exact or bound primitive an inside
test written from the shape's geometric definition (not from its distance formula), and a
brute-force distance to a dense sampling of the surface those inside tests imply."""
import math


def _ln(*c):
    return math.sqrt(sum(x * x for x in c))


def _seg_dist(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    L = sum(x * x for x in ab)
    t = 0.0 if L == 0 else max(0.0, min(1.0, sum(ap[i] * ab[i] for i in range(3)) / L))
    return _ln(*(ap[i] - ab[i] * t for i in range(3)))


def _rect_dist(x, y, w, h):
    """Distance from (x, y) to the rectangle [-w, w] x [-h, h] (0 inside)."""
    return _ln(max(abs(x) - w, 0.0), max(abs(y) - h, 0.0))


# name -> (params, inside(p), sampling half extent)
SHAPES = {
    "sphere": ({"radius": 0.7}, lambda p: _ln(*p) < 0.7, 0.8),
    "box": ({"half_size": [0.6, 0.4, 0.3]},
            lambda p: abs(p[0]) < 0.6 and abs(p[1]) < 0.4 and abs(p[2]) < 0.3, 0.7),
    "round_box": ({"half_size": [0.6, 0.4, 0.3], "radius": 0.15},
                  lambda p: _ln(max(abs(p[0]) - 0.45, 0), max(abs(p[1]) - 0.25, 0), max(abs(p[2]) - 0.15, 0)) < 0.15,
                  0.7),
    "cylinder": ({"radius": 0.5, "half_height": 0.4},
                 lambda p: _ln(p[0], p[1]) < 0.5 and abs(p[2]) < 0.4, 0.6),
    "capsule": ({"a": [-0.3, 0.1, -0.4], "b": [0.3, -0.1, 0.4], "radius": 0.25},
                lambda p: _seg_dist(p, (-0.3, 0.1, -0.4), (0.3, -0.1, 0.4)) < 0.25, 0.75),
    "torus": ({"major_radius": 0.5, "minor_radius": 0.2},
              lambda p: _ln(_ln(p[0], p[1]) - 0.5, p[2]) < 0.2, 0.75),
    "cone": ({"half_height": 0.5, "radius_bottom": 0.6, "radius_top": 0.2},
             lambda p: abs(p[2]) < 0.5 and _ln(p[0], p[1]) < 0.6 + (0.2 - 0.6) * (p[2] + 0.5), 0.7),
    "ellipsoid": ({"radii": [0.7, 0.5, 0.3]},
                  lambda p: (p[0] / 0.7) ** 2 + (p[1] / 0.5) ** 2 + (p[2] / 0.3) ** 2 < 1.0, 0.8),
    "hex_prism": ({"radius": 0.5, "half_height": 0.3},
                  lambda p: abs(p[2]) < 0.3 and all(abs(p[0] * math.cos(a) + p[1] * math.sin(a)) < 0.5
                                                    for a in (math.pi / 2, math.pi / 6, 5 * math.pi / 6)), 0.7),
    "tri_prism": ({"radius": 0.8, "half_height": 0.3},
                  lambda p: abs(p[2]) < 0.3 and -p[1] < 0.4 and abs(p[0]) * math.sqrt(3) / 2 + p[1] / 2 < 0.4,
                  0.9),
    "box_frame": ({"half_size": [0.6, 0.5, 0.4], "thickness": 0.08},
                  lambda p: (abs(p[0]) < 0.6 and abs(p[1]) < 0.5 and abs(p[2]) < 0.4 and
                             sum(abs(p[i]) > (0.6, 0.5, 0.4)[i] - 0.16 for i in range(3)) >= 2), 0.7),
    "octahedron": ({"size": 0.7}, lambda p: abs(p[0]) + abs(p[1]) + abs(p[2]) < 0.7, 0.8),
    "pyramid": ({"half_size": 0.5, "height": 0.8, "center": [0, 0, -0.4]},
                lambda p: -0.4 < p[2] < 0.4 and max(abs(p[0]), abs(p[1])) < 0.5 * (1 - (p[2] + 0.4) / 0.8), 0.7),
    "rounded_cylinder": ({"radius": 0.5, "half_height": 0.4, "rounding": 0.12},
                         lambda p: _rect_dist(max(_ln(p[0], p[1]), 0.0), p[2], 0.38, 0.28) < 0.12
                         if _ln(p[0], p[1]) > 0.38 or abs(p[2]) > 0.28 else True, 0.6),
    "capped_torus": ({"major_radius": 0.5, "minor_radius": 0.12, "aperture": 2.0},
                     lambda p: _arc_dist(p, 0.5, 2.0) < 0.12, 0.7),
    "link": ({"half_length": 0.25, "major_radius": 0.3, "minor_radius": 0.08},
             lambda p: _ln(_ln(p[0], max(abs(p[1]) - 0.25, 0.0)) - 0.3, p[2]) < 0.08
             if abs(p[1]) > 0.25 else _ln(abs(p[0]) - 0.3, p[2]) < 0.08, 0.7),
}

# The building node types, whose inside tests are longer: tests/building_oracles.py.
from building_oracles import SHAPES as _BUILDING_SHAPES  # noqa: E402

SHAPES.update(_BUILDING_SHAPES)


def _grid_inside(p, n=9, size=1.2, height=0.4, offset=-0.2, base=0.2):
    """The heightfield of SHAPES: below a bilinear surface through an n x n grid of waves over a
    size x size square, above the floor. The grid values come from the node's function; the
    interpolation and the inside test are written out here."""
    from sdf_nodes.height_grid import function_values
    vals = _grid_inside.cache.get(n)
    if vals is None:
        vals = _grid_inside.cache[n] = list(function_values("waves", n, 1.0, 1, 0.5, 0))
    x, y, z = p
    if abs(x) > size / 2 or abs(y) > size / 2 or z < offset - base:
        return False
    u, v = (x / size + 0.5) * (n - 1), (y / size + 0.5) * (n - 1)
    i, j = min(int(u), n - 2), min(int(v), n - 2)
    fx, fy = u - i, v - j
    s = (vals[j * n + i] * (1 - fx) * (1 - fy) + vals[j * n + i + 1] * fx * (1 - fy) +
         vals[(j + 1) * n + i] * (1 - fx) * fy + vals[(j + 1) * n + i + 1] * fx * fy)
    return z < offset + height * s


_grid_inside.cache = {}

SHAPES["heightfield"] = ({"source": "waves", "octaves": 1, "frequency": 1.0, "resolution": 9,
                          "size": [1.2, 1.2, 1.0], "height": 0.4, "offset": -0.2, "base": 0.2},
                         _grid_inside, 0.7)


def _arc_dist(p, R, aperture):
    """Distance from p to the arc of radius R in the XY plane within `aperture` of +Y."""
    ang = math.atan2(p[0], p[1])  # angle from +Y
    ang = max(-aperture, min(aperture, ang))
    q = (R * math.sin(ang), R * math.cos(ang), 0.0)
    return _ln(p[0] - q[0], p[1] - q[1], p[2])


def surface_samples(inside, half, h):
    """Points on the boundary of {inside}: grid-edge sign changes refined by bisection."""
    n = int(math.ceil(2 * half / h)) + 1
    coords = [-half + i * h for i in range(n)]
    grid = {}
    for i, x in enumerate(coords):
        for j, y in enumerate(coords):
            for k, z in enumerate(coords):
                grid[i, j, k] = inside((x, y, z))
    pts = []
    for (i, j, k), v in grid.items():
        a = (coords[i], coords[j], coords[k])
        for di, dj, dk in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
            key = (i + di, j + dj, k + dk)
            if key in grid and grid[key] != v:
                b = (coords[key[0]], coords[key[1]], coords[key[2]])
                lo, hi = a, b
                for _ in range(12):
                    mid = tuple((lo[c] + hi[c]) / 2 for c in range(3))
                    if inside(mid) == v:
                        lo = mid
                    else:
                        hi = mid
                pts.append(tuple((lo[c] + hi[c]) / 2 for c in range(3)))
    return pts


def brute_distance(p, samples):
    return math.sqrt(min((p[0] - s[0]) ** 2 + (p[1] - s[1]) ** 2 + (p[2] - s[2]) ** 2 for s in samples))


def random_points(rng, half, n, far=0):
    pts = [tuple(rng.uniform(-half, half) for _ in range(3)) for _ in range(n)]
    for _ in range(far):
        d = [rng.gauss(0, 1) for _ in range(3)]
        L = _ln(*d)
        r = rng.uniform(2, 6)
        pts.append(tuple(x / L * r for x in d))
    return pts


# Combinators: each written here from its geometric description in the plane of the two
# distances (a, b), not from sdf_nodes/nodes/booleans.py; `radius` 0.2 and the counts below.
C45 = math.cos(math.pi / 4)


def _nearest_multiple_gap(x, period):
    """|x - k·period| for the nearest integer k."""
    return abs(x - period * math.floor(x / period + 0.5))


def _stairs_union(a, b, r, n):
    # Steps of size r/n along the diagonal a + b = r: the height above the diagonal's line
    # grows by a triangle wave of period 2r/n in the along-diagonal coordinate b - a - r.
    return min(a, b, 0.5 * (a + b - r + _nearest_multiple_gap(b - a - r, 2 * r / n)))


def _column_radius(r, n):
    # n touching circles whose outer tangents span the diagonal from (0, r) to (r, 0)
    return r * math.sqrt(2) / (2 * (n - 1) + math.sqrt(2))


def _nearest_centre(a, b, line, first, c):
    """Distance from (a, b) to the nearest of the circle centres spaced 2c along the line
    a + b = line, the centres where (b - a)/sqrt(2) = first + 2ck."""
    along = (b - a) * C45
    k = math.floor((along - first) / (2 * c) + 0.5)
    across = (a + b - line) * C45
    return math.hypot(across, along - (first + 2 * c * k))


def _columns_union(a, b, r, n):
    if not (a < r and b < r):
        return min(a, b)
    c = _column_radius(r, n)
    line = r - 2 * c
    first = -c if n % 2 == 1 else 0.0
    return min(a, b, (a + b - line) * C45, _nearest_centre(a, b, line, first, c) - c)


def _columns_subtract(a, b, r, n):
    """a minus b: the complement of a and b united by half-columns cut out of the corner."""
    na = -a
    if not (na < r and b < r):
        return -min(na, b)
    c = _column_radius(r, n)
    line = r + c
    first = -c - (c if n % 2 == 1 else 0.0)
    hollow = max(c - _nearest_centre(na, b, line, first, c), (na + b - line) * C45)
    return -min(hollow, na, b)


def _round_union(a, b, r):
    # inside the corner, the distance to a quarter circle of radius r centred at (r, r)
    return r - math.hypot(r - a, r - b) if a < r and b < r else min(a, b)


COMBINERS = {
    "chamfer_union": ({"radius": 0.2}, lambda a, b: min(a, b, (a + b - 0.2) * C45)),
    "chamfer_subtraction": ({"radius": 0.2}, lambda a, b: max(a, -b, (a - b + 0.2) * C45)),
    "chamfer_intersection": ({"radius": 0.2}, lambda a, b: max(a, b, (a + b + 0.2) * C45)),
    "round_union": ({"radius": 0.2}, lambda a, b: _round_union(a, b, 0.2)),
    "round_subtraction": ({"radius": 0.2}, lambda a, b: -_round_union(-a, b, 0.2)),
    "round_intersection": ({"radius": 0.2}, lambda a, b: -_round_union(-a, -b, 0.2)),
    "stairs_union": ({"radius": 0.2, "count": 4}, lambda a, b: _stairs_union(a, b, 0.2, 4)),
    "stairs_subtraction": ({"radius": 0.2, "count": 4}, lambda a, b: -_stairs_union(-a, b, 0.2, 4)),
    "stairs_intersection": ({"radius": 0.2, "count": 3}, lambda a, b: -_stairs_union(-a, -b, 0.2, 3)),
    "columns_union": ({"radius": 0.2, "count": 3}, lambda a, b: _columns_union(a, b, 0.2, 3)),
    "columns_subtraction": ({"radius": 0.2, "count": 4}, lambda a, b: _columns_subtract(a, b, 0.2, 4)),
    "columns_intersection": ({"radius": 0.2, "count": 3}, lambda a, b: _columns_subtract(a, -b, 0.2, 3)),
    # a slot 0.1 deep, 0.12 wide: the cut region is a > -depth and |b| < half width
    "groove": ({"depth": 0.1, "half_width": 0.06}, lambda a, b: max(a, -max(-(a + 0.1), abs(b) - 0.06))),
    # a ridge 0.1 high: the added region is a < height and |b| < half width
    "tongue": ({"height": 0.1, "half_width": 0.06}, lambda a, b: min(a, max(a - 0.1, abs(b) - 0.06))),
    # a V cut: removed where a + depth > |b|, the walls at 45 degrees
    "engrave": ({"depth": 0.12}, lambda a, b: max(a, (a + 0.12 - abs(b)) * C45)),
    "pipe": ({"radius": 0.08}, lambda a, b: math.hypot(a, b) - 0.08),
}


def box_exact(p, c, h):
    q = [abs(p[i] - c[i]) - h[i] for i in range(3)]
    return _ln(*(max(x, 0.0) for x in q)) + min(max(q), 0.0)


def sphere_exact(p, c, r):
    return _ln(*(p[i] - c[i] for i in range(3))) - r


# 2D profiles: inside tests from each outline's definition, and a brute-force distance to a
# dense sampling of the outline they imply (the 2D twin of surface_samples).

def _in_convex(x, y, normals, apothem):
    return all(x * math.cos(a) + y * math.sin(a) < apothem for a in normals)


def _in_polygon(x, y, verts):
    """Even-odd crossing test."""
    inside = False
    for (x0, y0), (x1, y1) in zip(verts, verts[1:] + verts[:1]):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def star_vertices(R, r_in, n):
    out = []
    for k in range(n):
        a = 2 * math.pi * k / n
        out += [(R * math.cos(a), R * math.sin(a)), (r_in * math.cos(a + math.pi / n), r_in * math.sin(a + math.pi / n))]
    return out


def _dist_to_points(x, y, pts):
    return min(math.hypot(x - px, y - py) for px, py in pts)


_ARC = [(0.5 * math.sin(t), 0.5 * math.cos(t)) for t in (-2.0 + 4.0 * i / 4000 for i in range(4001))]
_SEG = [(-0.4 + 0.9 * i / 2000, -0.1 + 0.4 * i / 2000) for i in range(2001)]
_STAR = star_vertices(0.6, 0.25, 5)

# The curve profile's: a "D" (its counter a hole, the two running opposite ways) and an open stroke.
_D_OUT = [(-0.5, -0.5), (0.1, -0.5), (0.4, -0.3), (0.45, 0.0), (0.4, 0.3), (0.1, 0.5), (-0.5, 0.5)]
_D_IN = [(-0.3, 0.3), (0.05, 0.3), (0.22, 0.15), (0.25, 0.0), (0.22, -0.15), (0.05, -0.3), (-0.3, -0.3)]
_STROKE = [(0.3, 0.55), (0.55, 0.3), (0.55, -0.4)]
_STROKE_PTS = [(a[0] + (b[0] - a[0]) * i / 1500, a[1] + (b[1] - a[1]) * i / 1500)
               for a, b in zip(_STROKE, _STROKE[1:]) for i in range(1501)]
_CURVE = [{"closed": True, "points": [list(p) for p in _D_OUT]},
          {"closed": True, "points": [list(p) for p in _D_IN]},
          {"closed": False, "points": [list(p) for p in _STROKE]}]

# name -> (params, inside(x, y), sampling half extent)
PROFILE_SHAPES = {
    "curve": ({"polylines": _CURVE, "thickness": 0.04},
              lambda x, y: (_in_polygon(x, y, _D_OUT) != _in_polygon(x, y, _D_IN))
              or _dist_to_points(x, y, _STROKE_PTS) < 0.04, 0.65),
    "circle": ({"radius": 0.5}, lambda x, y: x * x + y * y < 0.25, 0.6),
    "rectangle": ({"half_x": 0.5, "half_y": 0.3}, lambda x, y: abs(x) < 0.5 and abs(y) < 0.3, 0.6),
    "rounded_rectangle": ({"half_x": 0.5, "half_y": 0.3, "radius": 0.12},
                          lambda x, y: math.hypot(max(abs(x) - 0.38, 0), max(abs(y) - 0.18, 0)) < 0.12, 0.6),
    "polygon": ({"radius": 0.5, "sides": 5},
                lambda x, y: _in_convex(x, y, [2 * math.pi * k / 5 for k in range(5)], 0.5 * math.cos(math.pi / 5)), 0.6),
    "star": ({"radius": 0.6, "inner_radius": 0.25, "points": 5}, lambda x, y: _in_polygon(x, y, _STAR), 0.7),
    "arc": ({"radius": 0.5, "aperture": 2.0, "thickness": 0.08},
            lambda x, y: _dist_to_points(x, y, _ARC) < 0.08, 0.65),
    "segment": ({"ax": -0.4, "ay": -0.1, "bx": 0.5, "by": 0.3, "thickness": 0.1},
                lambda x, y: _dist_to_points(x, y, _SEG) < 0.1, 0.65),
}


def outline_samples(inside, half, h):
    """Points on the boundary of {inside} in the plane: grid-edge sign changes, bisected."""
    n = int(math.ceil(2 * half / h)) + 1
    coords = [-half + i * h for i in range(n)]
    grid = {(i, j): inside(x, y) for i, x in enumerate(coords) for j, y in enumerate(coords)}
    pts = []
    for (i, j), v in grid.items():
        for di, dj in ((1, 0), (0, 1)):
            key = (i + di, j + dj)
            if key in grid and grid[key] != v:
                lo, hi = (coords[i], coords[j]), (coords[key[0]], coords[key[1]])
                for _ in range(16):
                    mid = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2)
                    if inside(*mid) == v:
                        lo = mid
                    else:
                        hi = mid
                pts.append(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2))
    return pts

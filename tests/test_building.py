"""The building node types (sdf_nodes/nodes/building.py, glsl/scene/building.glsl) and the demos:
windows open and walls solid where docs/building.md says, corners and roof whole, slabs solid
except at their holes, the distance a bound against brute force, the city periodic and free of
the holes that naive repetition leaves, every demo valid and compiling, GLSL equal to Python."""
import math
import os
import random
import struct
from array import array

import pytest

from building_oracles import BUILDING, building_inside
from conftest import ROOT, validate_glsl
from glsl.scene import codegen
from oracles import brute_distance, surface_samples
from sdf_nodes import CATALOG, Graph, demos
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.nodes.building import building_height, fit_count
from test_codegen import WRAP

BUILDING_TYPES = ("window_grid", "floors", "building")


def load(rel):
    return Graph.load(os.path.join(ROOT, rel))


def one(type_name, **params):
    g = Graph()
    g.output = g.add("n", type_name, **params)
    return Evaluator(g)


# The lecture's building of the demos: 7.8 x 5.3 m, 4 storeys of 3 m, walls and slabs 0.3 m,
# 3 windows on the ±Y facades (pitch 2.5 m, at x = -2.5, 0, 2.5) and 2 on the ±X ones
# (pitch 2.5 m, at y = ±1.25); rooms from z = 0.3 + 3k to 3 + 3k, windows centred at 1.65 + 3k.
SEED = dict(width=7.8, depth=5.3, storeys=4, storey_height=3.0, floor_thickness=0.3, wall_thickness=0.3,
            windows_x=3, windows_y=2, window_width=1.0, window_height=1.6, arch=1.0, hole_radius=0.9)
W2, D2, T, TOP = 3.9, 2.65, 0.3, 12.3
ROWS = [1.65 + 3 * k for k in range(4)]
WALL_Y = -D2 + T / 2  # the middle of the -Y wall
WALL_X = W2 - T / 2   # the middle of the +X wall


@pytest.fixture(scope="module")
def seed_building():
    return one("building", **SEED)


# --- windows, walls, corners, roof ---------------------------------------------------------------

def test_window_openings_are_outside_and_walls_between_are_inside(seed_building):
    ev = seed_building
    for z in ROWS:
        for x in (-2.5, 0.0, 2.5):   # the -Y facade's windows, in the middle of the wall
            assert ev.distance((x, WALL_Y, z)) > 0.2, (x, z)
            assert ev.distance((x, -D2 - 0.01, z)) > 0.0  # and the opening seen from outside
        for x in (-1.25, 1.25):       # the piers between them
            assert ev.distance((x, WALL_Y, z)) < 0.0, (x, z)
        for y in (-1.25, 1.25):       # the +X facade's windows and the pier between them
            assert ev.distance((WALL_X, y, z)) > 0.2, (y, z)
        assert ev.distance((WALL_X, 0.0, z)) < 0.0
    for z in (3.0, 3.15, 6.0, 9.2):   # between the rows of windows: the wall at the slabs
        assert ev.distance((0.0, WALL_Y, z)) < 0.0, z


def test_arched_top(seed_building):
    ev = seed_building
    # Opening 1.6 m tall centred at 1.65: 0.85 to 2.45; semicircle of radius 0.5 above 1.95.
    assert ev.distance((0.0, WALL_Y, 2.40)) > 0.0      # under the crown: open
    assert ev.distance((0.45, WALL_Y, 2.35)) < 0.0     # the corner of the rectangle: wall
    assert ev.distance((0.45, WALL_Y, 1.90)) > 0.0     # below the springing line: open
    square = one("building", **dict(SEED, arch=0.0))
    assert square.distance((0.45, WALL_Y, 2.35)) > 0.0  # a square top opens the corner


def corner_points(w2, d2, t, top, n=40):
    pts = []
    for k in range(n + 1):
        z = 0.01 + (top - 0.02) * k / n
        for sx in (-1, 1):
            for sy in (-1, 1):
                # the corner column: the whole thickness of both walls where they meet
                for fx in (0.1, 0.5, 0.9):
                    for fy in (0.1, 0.5, 0.9):
                        pts.append((sx * (w2 - fx * t), sy * (d2 - fy * t), z))
    return pts


@pytest.mark.parametrize("params", [
    SEED,
    dict(SEED, window_width=50.0, window_height=50.0),          # clamped to the bays
    dict(SEED, windows_x=20, windows_y=13, window_width=0.8),   # many narrow windows
    dict(SEED, windows_x=1, windows_y=1, window_width=7.0),     # one wide opening
    dict(SEED, wall_thickness=0.05, floor_thickness=0.05, window_width=3.0),
], ids=["seed", "huge-windows", "many-windows", "one-window", "thin-walls"])
def test_corners_and_roof_stay_whole(params):
    ev = one("building", **params)
    w2, d2, t = params["width"] / 2, params["depth"] / 2, params["wall_thickness"]
    top = params["storeys"] * params["storey_height"] + params["floor_thickness"]
    for p in corner_points(w2, d2, t, top):
        assert ev.distance(p) < 0.0, p
    rng = random.Random(1)
    ft = params["floor_thickness"]
    for _ in range(300):  # roof and ground slab, anywhere over the footprint
        x, y = rng.uniform(-w2 + 1e-3, w2 - 1e-3), rng.uniform(-d2 + 1e-3, d2 - 1e-3)
        assert ev.distance((x, y, top - ft * rng.uniform(0.05, 0.95))) < 0.0
        assert ev.distance((x, y, ft * rng.uniform(0.05, 0.95))) < 0.0
    # and the windows still exist
    assert ev.distance((0.0 if params["windows_x"] % 2 else (w2 - t / 2) / params["windows_x"],
                        -d2 + t / 2, params["floor_thickness"] + 0.5 * (params["storey_height"] - ft))) > 0.0


def test_window_grid_node_keeps_corners_of_the_box_it_cuts():
    g = load("demos/seed/05-more-booleans.json")
    ev = Evaluator(g)
    for p in corner_points(3.9, 2.65, 0.3, 12.3):
        assert ev.distance((p[0], p[1], p[2])) < 0.0, p
    for z in ROWS:  # the same windows as the building's, cut 0.6 m into the solid box
        for x in (-2.5, 0.0, 2.5):
            assert ev.distance((x, -2.65 + 0.3, z)) > 0.0
            assert ev.distance((x, -2.65 + 0.7, z)) < 0.0  # behind the recess: solid
    # The lecture's literal infinite grid (step 04) does cut a corner column: the reason for 05.
    literal = Evaluator(load("demos/seed/04-cutting-with-booleans.json"))
    assert any(literal.distance(p) > 0.0 for p in corner_points(3.9, 2.65, 0.3, 12.3))


def test_fitting_counts():
    assert fit_count(7.8, 2.5, 0.3) == 3.0   # exactly: 3 x 2.5 = 7.8 - 0.3, kept despite rounding
    assert fit_count(7.79, 2.5, 0.3) == 2.0
    assert fit_count(0.2, 2.5, 0.3) == 0.0
    P = CATALOG["window_grid"].resolve({"half_size": [3.9, 2.65, 6.15], "spacing": [2.5, 2.5, 3.0]})
    assert P.count == (3.0, 2.0, 4.0)
    P = CATALOG["floors"].resolve({"half_size": [3.9, 2.65, 6.15]})
    assert P.count == 4.0 and P.room == pytest.approx((3.6, 2.35, 1.35))


def test_no_window_fits_means_no_window():
    ev = one("window_grid", half_size=[0.5, 0.5, 0.5], spacing=[2.0, 2.0, 2.0])
    assert ev.distance((0.0, -0.5, 0.0)) > 1e9
    ev = one("building", **dict(SEED, windows_x=0, windows_y=0))
    assert ev.distance((0.0, WALL_Y, ROWS[0])) < 0.0
    assert ev.distance((WALL_X, 1.25, ROWS[0])) < 0.0


def test_height_and_bounds():
    ev = one("building", **SEED, center=[1.0, 2.0, 0.5])
    P = CATALOG["building"].resolve(SEED)
    assert building_height(P) == pytest.approx(TOP)
    assert ev.distance((1.0, 2.0, 0.5 + TOP - 0.01)) < 0.0
    assert ev.distance((1.0, 2.0, 0.5 + TOP + 0.01)) == pytest.approx(0.01)
    assert ev.distance((1.0, 2.0, 0.49)) == pytest.approx(0.01)
    g = Graph()
    g.output = g.add("b", "building", **SEED, center=[1.0, 2.0, 0.5])
    lo, hi = g.bounds()
    assert lo == pytest.approx((1.0 - W2, 2.0 - D2, 0.5)) and hi == pytest.approx((1.0 + W2, 2.0 + D2, 0.5 + TOP))


def test_colours_wall_outside_interior_on_the_cuts(seed_building):
    wall, interior = CATALOG["building"].resolve(SEED).color, CATALOG["building"].resolve(SEED).interior_color
    ev = seed_building
    assert ev.material((1.25, -D2 - 0.05, ROWS[0]))[1] == wall      # facing the facade
    assert ev.material((0.0, WALL_Y, ROWS[0]))[1] == interior       # in the window's reveal
    assert ev.material((0.0, 0.0, ROWS[1]))[1] == interior          # in a room
    d, _ = ev.material((0.3, -1.0, 4.0))
    assert d == pytest.approx(ev.distance((0.3, -1.0, 4.0)))


# --- floors and their holes -------------------------------------------------------------------------

@pytest.mark.parametrize("scene", ["node", "seed-steps"])
def test_floor_slab_is_solid_except_at_its_hole(scene):
    if scene == "node":
        ev, cz = one("building", **SEED), 0.0
    else:  # the lecture's own steps: box minus the floors node (demo 07, before its section cut)
        ev, cz = Evaluator(load("demos/seed/07-cutting-holes.json"), "hollow"), 0.0
    r = 0.9
    rng = random.Random(2)
    for slab in (1, 2, 3):  # the slabs between storeys, at z = 3k to 3k + 0.3
        z = cz + 3.0 * slab + 0.15
        for _ in range(150):
            x, y = rng.uniform(-W2 + T, W2 - T), rng.uniform(-D2 + T, D2 - T)
            rr = math.hypot(x, y)
            if abs(rr - r) < 0.02:
                continue
            assert (ev.distance((x, y, z)) > 0.0) == (rr < r), (slab, x, y)
    for z in (0.15, TOP - 0.15):  # the ground slab and the roof have no hole
        assert ev.distance((0.0, 0.0, z)) < 0.0
        assert ev.distance((0.5, 0.2, z)) < 0.0
    for z in ROWS:  # the rooms are hollow
        assert ev.distance((2.0, 1.5, z)) > 0.0


def test_without_a_hole_every_slab_is_whole():
    ev = one("building", **dict(SEED, hole_radius=0.0))
    for slab in range(5):
        assert ev.distance((0.0, 0.0, 3.0 * slab + 0.15)) < 0.0
        assert ev.distance((0.0, 0.0, 3.0 * slab + 0.001)) < 0.0  # no film, no line on the axis


def test_seed_steps_and_the_building_node_are_the_same_shape():
    """Demo 08 (box, window_grid, floors and two subtractions, as the lecture writes it) and the
    building node of building.json with the same sizes."""
    steps = Evaluator(load("demos/seed/08-combined-result.json"))
    node = Evaluator(load("demos/building.json"), "building")
    rng = random.Random(4)
    pts = [(rng.uniform(-5, 5), rng.uniform(-4, 4), rng.uniform(-1, 14)) for _ in range(400)]
    pts += [(x, WALL_Y, z + dz) for x in (-2.5, -1.0, 0.0, 0.4) for z in ROWS for dz in (-0.9, 0.0, 0.7)]
    for p in pts:
        assert steps.distance(p) == pytest.approx(node.distance(p), abs=1e-9), p


# --- a bound: never more than the true distance ------------------------------------------------------

BOUND_CASES = {
    "arched": BUILDING,
    "segmental": dict(BUILDING, arch=0.45, windows_x=3, window_width=0.22, hole_radius=0.0),
}


@pytest.mark.parametrize("case", sorted(BOUND_CASES))
def test_building_distance_is_a_bound_against_brute_force(case):
    params = BOUND_CASES[case]
    inside = building_inside(params)
    h = 0.025
    samples = surface_samples(inside, 0.85, h)
    ev = one("building", **params)
    rng = random.Random(9)
    # Points all over, and crowded near the facades, where windows, corners and arches are.
    pts = [tuple(rng.uniform(-0.9, 0.9) for _ in range(3)) for _ in range(60)]
    pts += [(rng.uniform(-0.75, 0.75), rng.choice((-1, 1)) * rng.uniform(0.35, 0.6), rng.uniform(-0.8, 0.8))
            for _ in range(60)]
    pts += [(rng.choice((-1, 1)) * rng.uniform(0.55, 0.8), rng.uniform(-0.55, 0.55), rng.uniform(-0.8, 0.8))
            for _ in range(40)]
    for p in pts:
        d = ev.distance(p)
        true = brute_distance(p, samples)  # at least the true distance, by at most about h
        assert abs(d) <= true + 1e-3, (p, d, true)
        if true > h:
            assert (d < 0) == inside(p), (p, d, true)


def test_window_cutter_between_rows_is_a_bound():
    """An arched window is not symmetric top to bottom, so between two rows the nearest opening
    can be the one in the next row: its flat sill is nearer than this row's arch springs
    (Quilez's caveat, inside one node). The cutter measures that row too, or it would
    overestimate here. Within the depth of the wall the distance is the 2D one, brute-forced
    against the outline of every opening."""
    hw, hh = 0.6, 0.5  # semicircular tops: rise 0.6 > half height, springing below the middle
    params = dict(half_size=[3.15, 1.0, 3.15], spacing=[2.0, 2.0, 2.0], window_width=2 * hw,
                  window_height=2 * hh, arch=1.0, depth=0.3, margin=0.3)
    ev = one("window_grid", **params)
    # (6.3 − 0.3) / 2: three columns and rows on the ±Y facades; the short ±X ones get none
    assert CATALOG["window_grid"].resolve(params).count == (3.0, 0.0, 3.0)
    cols = rows = [-2.0, 0.0, 2.0]
    n = 4000
    outline = []  # one opening's outline, centred: the sill, both jambs, the semicircle
    for k in range(n + 1):
        a = k / n
        outline += [(-hw + 2 * hw * a, -hh), (-hw, -hh + (2 * hh - hw) * a), (hw, -hh + (2 * hh - hw) * a),
                    (hw * math.cos(math.pi * a), hh - hw + hw * math.sin(math.pi * a))]
    from building_oracles import in_opening
    rng = random.Random(12)
    for _ in range(300):
        x, z = rng.uniform(-2.9, 2.9), rng.uniform(-2.9, 2.9)
        if any(in_opening(x - c, z - r, hw, hh, hw) for c in cols for r in rows):
            continue
        true = min(math.hypot(x - c - u, z - r - v) for c in cols for r in rows for u, v in outline)
        d = ev.distance((x, -1.0, z))  # on the facade plane, inside the cutter's depth
        assert 0.0 <= d <= true + 1e-3, (x, z, d, true)


# --- repetition: the street, the grid, the city --------------------------------------------------------

class OwnCell:
    """Naive repetition, what the city's repetition must not be: the block of the point's own
    cell alone, q = p - period * round(p / period)."""

    def __init__(self, g):
        self.block = Evaluator(g, g.nodes["city"].inputs["shape"])
        self.period = g.nodes["city"].params["period"]

    def distance(self, p):
        return self.block.distance(tuple(p[i] - s * math.floor(p[i] / s + 0.5) if s else p[i]
                                         for i, s in enumerate(self.period)))


@pytest.fixture(scope="module")
def city():
    g = load("demos/city.json")
    return Evaluator(g), Evaluator(g, "city"), OwnCell(g)


def test_city_repeats_exactly_by_its_period(city):
    scene, _, _ = city
    period = tuple(load("demos/city.json").nodes["city"].params["period"])
    rng = random.Random(6)
    for _ in range(60):
        p = (rng.uniform(-17, 17), rng.uniform(-17, 17), rng.uniform(-1, 35))
        d = scene.distance(p)
        for i, j in ((1, 0), (0, 1), (-2, 3), (5, -4)):
            q = (p[0] + i * period[0], p[1] + j * period[1], p[2])
            assert scene.distance(q) == pytest.approx(d, abs=1e-9), (p, i, j)


@pytest.mark.parametrize("demo, period", [("demos/seed/09-repeating-one-axis.json", (0, 10, 0)),
                                          ("demos/seed/10-repeating-two-axes.json", (14, 10, 0))])
def test_street_and_grid_repeat_by_their_period(demo, period):
    ev = Evaluator(load(demo))
    rng = random.Random(7)
    for _ in range(40):
        p = (rng.uniform(-7, 7), rng.uniform(-5, 5), rng.uniform(-1, 14))
        for k in (1, -3):
            q = tuple(p[i] + k * period[i] for i in range(3))
            assert ev.distance(q) == pytest.approx(ev.distance(p), abs=1e-9)


def trace(ev, origin, direction, t_max=200.0, steps=500):
    t = 0.0
    for _ in range(steps):
        h = ev.distance(tuple(origin[i] + direction[i] * t for i in range(3)))
        if h < 1e-3:
            return t
        t += h
        if t > t_max:
            return None
    return None


def test_neighbour_checked_city_has_no_gap_where_naive_repetition_has(city):
    """The block is not symmetric in its cell (the heights differ), so naive repetition
    measures only its own cell's buildings and overestimates; this ray, from above a street
    corner, then steps clean through a building of the next block (a hole in the image)."""
    _, safe, naive = city
    o = (15.3, 4.4, 24.0)
    n = math.sqrt(0.78 ** 2 + 0.62 ** 2 + 0.12 ** 2)
    d = (0.78 / n, 0.62 / n, -0.12 / n)
    t_safe, t_naive = trace(safe, o, d), trace(naive, o, d)
    assert t_safe is not None
    # Nothing solid on the ray before the safe hit, solid just after it: it is the first surface.
    for k in range(int(t_safe / 0.05)):
        assert safe.distance(tuple(o[i] + d[i] * k * 0.05 for i in range(3))) > 0.0
    inside = tuple(o[i] + d[i] * (t_safe + 0.2) for i in range(3))
    assert safe.distance(inside) < 0.0 and naive.distance(inside) < 0.0  # both agree it is solid
    assert t_naive is None or t_naive > t_safe + 5.0  # but naive marching jumped over it
    # Where they differ, the neighbour-checked distance is the smaller: it never overshoots more.
    rng = random.Random(8)
    for _ in range(100):
        p = (rng.uniform(-17, 17), rng.uniform(-17, 17), rng.uniform(0, 35))
        assert safe.distance(p) <= naive.distance(p) + 1e-12


# --- the demos -----------------------------------------------------------------------------------------

def test_demo_list_matches_the_files_and_the_index():
    listed = {d.path for d in demos.DEMOS}
    on_disk = set()
    for folder, _, files in os.walk(os.path.join(ROOT, "demos")):
        for f in files:
            if f.endswith(".json"):
                on_disk.add(os.path.relpath(os.path.join(folder, f), ROOT).replace(os.sep, "/"))
    assert listed == on_disk
    assert len({d.name for d in demos.DEMOS}) == len(demos.DEMOS)
    with open(os.path.join(ROOT, "demos", "README.md"), encoding="utf-8") as f:
        index = f.read()
    for d in demos.DEMOS:
        assert os.path.relpath(d.path, "demos").replace(os.sep, "/") in index, d.path
        assert d.title in index, d.title
    assert demos.by_name("city").path == "demos/city.json"
    seed = [d.path for d in demos.DEMOS if d.path.startswith("demos/seed/")]
    assert seed == sorted(seed) and len(seed) == 10  # the lecture's order reads in the names


@pytest.mark.parametrize("demo", demos.DEMOS, ids=lambda d: d.name)
def test_every_demo_validates_and_compiles(demo, tmp_path):
    g = demos.load(demo.name)
    assert g.validate() == []
    assert "camera" in g.sections
    c = codegen.generate(g)
    ok, log = validate_glsl(WRAP.format(source=c.source), "frag", tmp_path)
    assert ok, log
    # Saved as Graph.dumps() writes it, so load then save leaves the file as it is.
    with open(demos.path(demo), encoding="utf-8") as f:
        assert f.read() == g.dumps()


def test_city_demo_shows_a_varied_city_with_ao_and_soft_shadows():
    g = demos.load("city")
    assert g.sections["render"]["ao"] is True and g.sections["render"]["shadows"] == "soft"
    heights = {building_height(g.resolved(n)) for n in g.nodes if g.nodes[n].type == "building"}
    assert len(heights) >= 4
    assert g.nodes["city"].type == "repeat_neighbors"


# --- the GLSL twins compute what the Python ones do -----------------------------------------------

VERT = """#version 330 core
{source}
in vec3 pos;
out float outDistance;
out vec4 outMaterial;
void main() {{
    outDistance = map(pos);
    outMaterial = mapMaterial(pos);
}}
"""


def gpu_context():
    try:
        import moderngl
        return moderngl, moderngl.create_standalone_context(backend="egl")
    except Exception as e:  # no moderngl, no EGL: nothing to run the shader on
        pytest.skip(f"no OpenGL context through EGL ({e})")


@pytest.mark.gpu
def test_glsl_twins_match_python_at_random_points():
    moderngl, ctx = gpu_context()
    g = Graph()
    g.add("b", "building", **dict(SEED, arch=0.6, color=[0.9, 0.5, 0.3]))
    g.add("w", "window_grid", center=[12, 0, 6.15], half_size=[3.9, 2.65, 6.15], arch=0.3)
    g.add("f", "floors", center=[-12, 0, 6.15], half_size=[3.9, 2.65, 6.15], hole_radius=1.0)
    g.add("u", "union", a="b", b="w")
    g.output = g.add("v", "union", a="u", b="f")
    c = codegen.generate(g)
    rng = random.Random(10)
    pts = [(rng.uniform(-17, 17), rng.uniform(-4, 4), rng.uniform(-1, 14)) for _ in range(3000)]
    pts += [(rng.uniform(-4, 4), rng.choice((-1, 1)) * rng.uniform(2.2, 2.9), rng.uniform(0, 12.3))
            for _ in range(1000)]
    try:
        # Drawing needs a complete framebuffer even when transform feedback discards the pixels.
        ctx.simple_framebuffer((1, 1)).use()
        prog = ctx.program(vertex_shader=VERT.format(source=c.source), varyings=["outDistance", "outMaterial"])
        ubo = ctx.buffer(c.pack().tobytes())
        ubo.bind_to_uniform_block(0)
        prog[codegen.BLOCK_NAME].binding = 0
        vbo = ctx.buffer(array("f", [x for p in pts for x in p]).tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "3f", "pos")])
        out = ctx.buffer(reserve=len(pts) * 5 * 4)
        vao.transform(out, moderngl.POINTS, vertices=len(pts))
        got = struct.unpack(f"{len(pts) * 5}f", out.read())
    finally:
        ctx.release()
    ev = Evaluator(g)
    colour_misses = 0
    for i, p in enumerate(pts):
        # The shader sees the point rounded to float32; so does the reference here.
        q = struct.unpack("3f", struct.pack("3f", *p))
        d, rgb = ev.material(q)
        tol = 2e-4 * max(1.0, abs(d))
        assert got[5 * i] == pytest.approx(ev.distance(q), abs=tol), q
        assert got[5 * i + 1] == pytest.approx(d, abs=tol), q
        # Where two surfaces are equally near, float32 and float64 may pick different colours.
        colour_misses += got[5 * i + 2:5 * i + 5] != pytest.approx(rgb, abs=1e-6)
    assert colour_misses <= len(pts) // 500

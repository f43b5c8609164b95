"""Cell: the index and random value of the copy a repetition evaluates (sdf_nodes/nodes/fields.py,
CellLoop.index in sdf_nodes/program.py, Copies.index in sdf_nodes/repetition.py).

Each copy the repetition's search visits must see its own index, or a shape sized per cell reads
the neighbour's size: checked against the union of every copy written out from the definition
(the reported distance never exceeds it), the GPU against the CPU in every copies mode, and the
hash against pinned values and the shader's arithmetic."""
import math
import random

import pytest

from sdf_nodes import Graph
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.graph import Link
from sdf_nodes.nodes.fields import cell_random

R_MIN, R_MAX = 0.1, 0.3
CENTER = (0.12, 0.05, 0.0)

# Each repetition node type, with copies that stay inside their own cell and the neighbour.
REPEATS = [
    ("repeat", dict(period=[1.0, 1.0, 0.0])),
    ("repeat", dict(period=[1.0, 0.0, 1.0])),
    ("repeat_neighbors", dict(period=[1.0, 1.2, 0.0])),
    ("repeat_limited", dict(period=[1.0, 1.0, 0.0], count=[4, 3, 1])),
    ("polar_repeat", dict(count=6)),
]


def cell_spheres(kind, params, seed=0, r_max=R_MAX):
    """A sphere whose radius is R_MIN..r_max by its cell's random value and whose colour is its
    cell index / 8, under the repetition."""
    g = Graph()
    g.add("c", "cell", seed=seed)
    g.add("r", "map_range", value=Link("c", "random"), to_min=R_MIN, to_max=r_max)
    g.add("k", "vector_math", operation="scale", a=Link("c", "index"), scale=0.125)
    center = [0.8, 0.1, 0.0] if kind == "polar_repeat" else list(CENTER)
    g.add("s", "sphere", center=center, radius=Link("r"), color=Link("k", "vector"))
    g.output = g.add("rep", kind, shape="s", **params)
    return g


def copies(kind, params, reach=5):
    """(index, offset of the copy's centre or its angle) for every copy, from the definition."""
    if kind == "polar_repeat":
        n = params["count"]
        return [((float(k), 0.0, 0.0), 2.0 * math.pi * k / n) for k in range(n)]
    s, count = params["period"], params.get("count")
    axes = []
    for i in range(3):
        if s[i] == 0.0 or (count is not None and count[i] <= 1):
            axes.append([(0.0, 0.0)])
        elif count is None:
            axes.append([(float(k), s[i] * k) for k in range(-reach, reach + 1)])
        else:
            axes.append([(float(k), s[i] * (k - 0.5 * (count[i] - 1))) for k in range(count[i])])
    return [((a[0], b[0], c[0]), (a[1], b[1], c[1])) for a in axes[0] for b in axes[1] for c in axes[2]]


def brute(kind, params, p, seed=0, r_max=R_MAX):
    """The union of every copy's sphere, each with its own cell's radius: (distance, index)."""
    best = (math.inf, None)
    for index, off in copies(kind, params):
        r = R_MIN + (r_max - R_MIN) * cell_random(index, seed)
        if kind == "polar_repeat":
            c = (0.8 * math.cos(off) - 0.1 * math.sin(off), 0.8 * math.sin(off) + 0.1 * math.cos(off), 0.0)
        else:
            c = tuple(CENTER[i] + off[i] for i in range(3))
        d = math.dist(p, c) - r
        if d < best[0]:
            best = (d, index)
    return best


def points(n, seed, half=2.2):
    rng = random.Random(seed)
    return [tuple(rng.uniform(-half, half) for _ in range(2)) + (rng.uniform(-0.6, 0.6),) for _ in range(n)]


# --- the hash -----------------------------------------------------------------------------------

def test_the_cell_hash_is_pinned_and_spread():
    """Scene files keep their look across versions: these values must never change."""
    assert cell_random((0, 0, 0)) == cell_random((0.0, 0.0, 0.0))
    pinned = [cell_random(c, s) for c, s in (((0, 0, 0), 0), ((1, 0, 0), 0), ((-1, 2, 3), 0), ((0, 0, 0), 7))]
    assert pinned == [PINNED[0], PINNED[1], PINNED[2], PINNED[3]]
    values = [cell_random((x, y, z)) for x in range(-5, 5) for y in range(-5, 5) for z in range(-5, 5)]
    assert all(0.0 <= v < 1.0 for v in values)
    assert len(set(values)) > 990  # 1000 cells, 2^24 values: no structure collapses them
    assert abs(sum(values) / len(values) - 0.5) < 0.03
    # neighbouring cells and seeds are not correlated
    assert sum(abs(cell_random((k, 0, 0)) - cell_random((k + 1, 0, 0))) for k in range(500)) / 500 > 0.28
    assert sum(abs(cell_random((k, 0, 0), 0) - cell_random((k, 0, 0), 1)) for k in range(500)) / 500 > 0.28


PINNED = [0.257623553276062, 0.07802432775497437, 0.9513316750526428, 0.231339693069458]


@pytest.mark.gpu
def test_the_shader_hash_gives_the_same_bits(renderer):
    """A sphere coloured by the random value of its cell, at cells with negative and large
    indices: the GPU's float is the CPU's exactly (24 bits over 2^24)."""
    g = Graph()
    g.add("c", "cell", seed=12345)
    g.add("s", "sphere", radius=0.3, color=Link("c", "random"))
    g.output = g.add("rep", "repeat", shape="s", period=[1.0, 1.0, 1.0])
    pts = [(float(x), float(y), float(z) + 0.01) for x in (-300, -2, -1, 0, 1, 7) for y in (-1, 0, 40)
           for z in (-3, 0, 2)]
    _, gpu = renderer.probe(g, pts, with_material=True)
    for p, m in zip(pts, gpu):
        want = cell_random((round(p[0]), round(p[1]), round(p[2])), 12345)
        assert m[1] == pytest.approx(want, abs=1e-7), p


# --- each copy its own cell ---------------------------------------------------------------------

@pytest.mark.parametrize("kind, params", REPEATS)
def test_a_cell_outside_every_repetition_is_index_zero(kind, params):
    g = Graph()
    g.add("c", "cell")
    g.output = g.add("s", "sphere", radius=0.5, color=Link("c", "index"))
    assert g.validate() == []
    assert Evaluator(g).material((0.3, 2.0, -1.0))[1] == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("copies_mode", ["lazy", "all"])
@pytest.mark.parametrize("kind, params", REPEATS)
def test_per_cell_sizes_stay_a_bound_and_the_colour_is_the_nearest_copys(kind, params, copies_mode):
    """The reported distance never exceeds the union of every copy with its own radius, and
    where the nearest copy is clear (no other within 1e-6) its colour is that copy's index."""
    g = cell_spheres(kind, params)
    assert g.validate() == []
    ev = Evaluator(g, copies=copies_mode)
    for p in points(300, 5):
        d, colour = ev.material(p)
        want, index = brute(kind, params, p)
        assert d <= want + 1e-9, (p, d, want)
        if d == pytest.approx(want, abs=1e-9):
            assert colour == pytest.approx(tuple(0.125 * k for k in index)), (p, colour, index)


@pytest.mark.parametrize("kind, params", REPEATS)
def test_per_cell_sizes_that_overhang_their_cell_are_searched_by_the_largest_box(kind, params):
    """Radii up to 0.75 in cells of 1 (or sectors of 0.84): a copy two cells away can be the
    nearest. The sphere's box is the largest radius's (its field bounds), so the search reaches
    it: outside, the distance never exceeds the union of every copy's (inside overlapping copies
    the search stops at the first that holds the point, sdf_nodes/repetition.py), and is mostly it."""
    g = cell_spheres(kind, params, r_max=0.75)
    lo, hi = g.node_bounds(None, g.fields())["s"]
    center = [0.8, 0.1, 0.0] if kind == "polar_repeat" else CENTER
    assert lo == pytest.approx(tuple(c - 0.75 for c in center)) and hi == pytest.approx(tuple(c + 0.75 for c in center))
    for mode in ("lazy", "all"):
        ev = Evaluator(g, copies=mode)
        exact = 0
        for p in points(300, 8):
            d = ev.material(p)[0]
            want, _ = brute(kind, params, p, r_max=0.75)
            if want < 0.0:  # inside overlapping copies: inside, and no deeper than the union
                assert want - 1e-9 <= d < 0.0, (mode, p, d, want)
            else:
                assert d <= want + 1e-9, (mode, p, d, want)
            exact += d == pytest.approx(want, abs=1e-9)
        assert exact > 200, (mode, exact)


def test_a_limited_row_counts_its_copies_from_zero():
    g = cell_spheres("repeat_limited", dict(period=[1.0, 0.0, 0.0], count=[5, 1, 1]))
    ev = Evaluator(g)
    for k in range(5):
        p = (CENTER[0] + k - 2.0, CENTER[1], 0.0)  # at the centre of copy k
        assert ev.material(p)[1] == (0.125 * k, 0.0, 0.0)


# --- the GPU against the CPU --------------------------------------------------------------------

@pytest.mark.gpu
@pytest.mark.parametrize("copies_mode", ["lazy", "all", "previous"])
@pytest.mark.parametrize("kind, params", REPEATS)
def test_gpu_cell_sizes_and_colours_match_the_cpu(renderer, kind, params, copies_mode):
    from glsl.render.renderer import Renderer
    r = renderer if copies_mode == renderer.copies else Renderer(ctx=renderer.ctx, copies=copies_mode)
    g = cell_spheres(kind, params, seed=3)
    pts = points(96, 11)
    ev = Evaluator(g, copies=copies_mode)
    gpu_d, gpu_m = r.probe(g, pts, with_material=True)
    for p, gd, gm in zip(pts, gpu_d, gpu_m):
        d, colour = ev.material(p)
        assert abs(gd - d) <= 2e-4 + 1e-4 * abs(d), (p, gd, d)
        if abs(gd - d) < 1e-5:  # away from a tie between two copies, the same copy's colour
            assert gm[1:] == pytest.approx(colour, abs=1e-5), (p, gm, colour)


def test_a_cells_range_is_a_range_though_it_is_constant_per_copy():
    """Its outputs have Lipschitz bound 0 but many values: Map Range of the random value spans
    the target range (a Displace or a bounding box sized by it uses the largest)."""
    a = cell_spheres("repeat", dict(period=[1.0, 1.0, 0.0])).fields()
    assert a.interval("c", "random") == (0.0, 1.0, 0.0)
    assert a.interval("r", "result") == pytest.approx((R_MIN, R_MAX, 0.0))
    assert a.step_factor("s") is None  # no step scaling: each copy's sphere is exact


@pytest.mark.gpu
def test_the_varied_city_demo_varies_per_block_and_the_gpu_agrees(renderer):
    """demos/fields/varied_city.json: 40 m above the blocks the nearest surface is a rooftop
    tower (2 x 1 to 8 m tall by the Cell's random value of its block, on roofs at 12.3 m): the
    distance never exceeds the nearest of the towers written out per block (a shorter own tower
    than a neighbour's must not hide the taller), is mostly it, and the GPU agrees."""
    from sdf_nodes import demos
    from sdf_nodes.nodes.primitives import box_distance
    g = demos.load("varied_city")
    ev = Evaluator(g)
    rng = random.Random(4)
    pts = [(rng.uniform(-48.0, 48.0), rng.uniform(-48.0, 48.0), 40.0) for _ in range(48)]
    cpu = ev.distances(pts)
    exact = 0
    for p, d in zip(pts, cpu):
        want = math.inf
        for i in range(round(p[0] / 16.0) - 2, round(p[0] / 16.0) + 3):
            for j in range(round(p[1] / 16.0) - 2, round(p[1] / 16.0) + 3):
                h = 1.0 + 7.0 * cell_random((i, j, 0), 7)
                q = (p[0] - 16.0 * i, p[1] - 16.0 * j, p[2] - 12.3 - h)
                want = min(want, box_distance(q, (3.0, 2.5, h)))
        assert d <= want + 1e-6, p  # a bound: the copies past the search window bound the rest
        exact += d == pytest.approx(want, abs=1e-6)
    assert exact > 24, exact
    assert renderer.probe(g, pts) == pytest.approx(cpu, abs=2e-4)


def test_a_shape_sized_per_cell_without_a_box_is_a_problem_on_the_repetition():
    """A Torus (no field bounds) sized per cell: the repetition cannot search for a larger copy
    farther off, so it says so; a Sphere sized per cell, or a Torus coloured per cell, is fine."""
    def graph(shape, **links):
        g = Graph()
        g.add("c", "cell")
        g.add("r", "map_range", value=Link("c", "random"), to_min=0.1, to_max=0.3)
        g.add("s", shape, **links)
        g.output = g.add("rep", "repeat", shape="s", period=[1.0, 1.0, 0.0])
        return g
    problems = graph("torus", major_radius=Link("r")).validate()
    assert [p.node for p in problems] == ["rep"] and "no bounding box" in problems[0].message
    assert graph("sphere", radius=Link("r")).validate() == []
    assert graph("torus", color=Link("c", "random")).validate() == []

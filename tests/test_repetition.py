"""Repetition as the union of its copies (sdf_nodes/repetition.py): the bounds it relies on, the
three ways to evaluate it (copies="lazy", "all", "previous") on the CPU and the GPU, and renders
of shapes off-centre in their cells: no holes, the same image as the neighbour-checked render.
The exactness of every repetition node against brute force is in tests/test_exactness.py."""
import math
import random

import pytest

from glsl.render.renderer import Renderer
from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator

REPEATS = [n for n, t in CATALOG.items() if t.copies is not None]


def test_the_repetition_nodes():
    assert sorted(REPEATS) == ["polar_repeat", "repeat", "repeat_limited", "repeat_neighbors"]


def repeated(kind, child, **params):
    g = Graph()
    g.add("c", "sphere" if "radius" in child else "box", **child)
    g.output = g.add("r", kind, shape="c", **params)
    return g


# Shapes off-centre in their cells, overhanging them, a cell away, reaching the axis.
LAYOUTS = [
    ("repeat", dict(center=[0.3, 0.0, 0.0], radius=0.15), dict(period=[1, 0, 0])),
    ("repeat", dict(center=[0.8, 0.3, 0.1], half_size=[0.5, 0.2, 0.2]), dict(period=[2, 1.5, 0])),
    ("repeat", dict(center=[0.8, 0.3, 0.1], half_size=[0.5, 0.2, 0.9]), dict(period=[2, 1.5, 1.2])),
    ("repeat_neighbors", dict(center=[1.3, 0.2, 0.0], radius=0.3), dict(period=[1, 1.2, 0])),
    ("repeat_limited", dict(center=[0.3, 0.0, 0.0], radius=0.15), dict(period=[1, 0, 0], count=[3, 1, 1])),
    ("repeat_limited", dict(center=[0.8, 0.3, 0.0], half_size=[0.5, 0.2, 0.2]), dict(period=[2, 1.5, 0], count=[2, 3, 1])),
    ("polar_repeat", dict(center=[0.8, 0.15, 0.0], radius=0.15), dict(count=6)),
    ("polar_repeat", dict(center=[0.8, 0.15, 0.0], radius=0.15), dict(count=40)),
    ("polar_repeat", dict(center=[0.5, 0.0, 0.0], half_size=[0.5, 0.05, 0.1]), dict(count=8)),
]


def points(n=400, half=2.5, seed=3):
    rng = random.Random(seed)
    return [tuple(rng.uniform(-half, half) for _ in range(3)) for _ in range(n)]


@pytest.mark.parametrize("kind, child, params", LAYOUTS)
def test_the_bounds_the_search_relies_on(kind, child, params):
    """At every point: the closed-form bound of the other candidates is no farther than any of
    their boxes, and the bound past the window no farther than any copy outside it (the boxes of
    all copies, listed explicitly)."""
    g = repeated(kind, child, **params)
    t, P = CATALOG[kind], g.resolved("r")
    box = g.bounds("c")
    layout = t.copies.layout(P, box)
    lo, hi = box
    for p in points():
        beyond, own, others, candidates = t.copies.candidates(p, layout)
        assert all(others <= b + 1e-9 for k, (b, _, _) in enumerate(candidates) if k != own)
        # every copy's box: the child's box at each copy's point of p
        near = {tuple(round(x, 9) for x in q) for _, _, q in candidates}
        for q in all_copies(kind, P, p):
            if tuple(round(x, 9) for x in q) in near:
                continue
            d = math.sqrt(sum(max(lo[i] - q[i], q[i] - hi[i], 0.0) ** 2 for i in range(3)))
            assert beyond <= d + 1e-9, (p, q, beyond, d)


def all_copies(kind, P, p, reach=6):
    """p in the frame of each copy (of those within `reach` cells), written from the definition."""
    if kind == "polar_repeat":
        n = P.count
        return [(math.cos(-2 * math.pi * k / n) * p[0] - math.sin(-2 * math.pi * k / n) * p[1],
                 math.sin(-2 * math.pi * k / n) * p[0] + math.cos(-2 * math.pi * k / n) * p[1], p[2])
                for k in range(n)]
    s = P.period
    counts = getattr(P, "count", None)
    ranges = []
    for i in range(3):
        if s[i] == 0.0 or (counts is not None and counts[i] <= 1):
            ranges.append([0.0])
        elif counts is None:
            ranges.append([float(k) for k in range(-reach, reach + 1)])
        else:
            ranges.append([k - 0.5 * (counts[i] - 1) for k in range(int(counts[i]))])
    return [tuple(p[i] - s[i] * k[i] for i in range(3)) for k in
            [(a, b, c) for a in ranges[0] for b in ranges[1] for c in ranges[2]]]


@pytest.mark.parametrize("kind, child, params", LAYOUTS)
def test_lazy_all_and_explicit_copies_agree(kind, child, params):
    """Outside the copies, the lazy search gives the distance of evaluating every candidate,
    and that is the nearest of the copies placed explicitly, or the bound past the window where
    that is nearer (the child here is exact, so its box is never nearer than its surface). Inside
    overlapping copies it stops at the first copy found to hold the point: inside, but no deeper
    than the deepest copy says."""
    g = repeated(kind, child, **params)
    lazy, every, shape = Evaluator(g), Evaluator(g, copies="all"), Evaluator(g, "c")
    t, P = CATALOG[kind], g.resolved("r")
    layout = t.copies.layout(P, g.bounds("c"))
    for p in points():
        d, e = lazy.distance(p), every.distance(p)
        nearest = min(shape.distance(q) for q in all_copies(kind, P, p))
        beyond = t.copies.candidates(p, layout)[0]
        assert e == pytest.approx(min(nearest, beyond), abs=1e-12), (p, e, nearest, beyond)
        if e >= 0.0:
            assert d == pytest.approx(e, abs=1e-12), p
        else:
            assert e <= d < 0.0, p


# --- the GPU ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def renderers(renderer):
    others = {c: Renderer(ctx=renderer.ctx, copies=c) for c in ("all", "previous")}
    yield {"lazy": renderer, **others}
    for r in others.values():
        r.release()  # its objects only: the context is the session renderer's


@pytest.mark.gpu
@pytest.mark.parametrize("copies", ["lazy", "all", "previous"])
@pytest.mark.parametrize("kind, child, params", LAYOUTS)
def test_gpu_matches_cpu_in_every_mode(renderers, copies, kind, child, params):
    g = repeated(kind, child, **params)
    pts = points(300)
    cpu = Evaluator(g, copies=copies)
    gpu, mats = renderers[copies].probe(g, pts, with_material=True)
    bad = [(p, a, cpu.distance(p)) for p, a in zip(pts, gpu) if abs(a - cpu.distance(p)) > 2e-4 + 1e-4 * abs(a)]
    # The previous mode switches cells at cell borders, where float32 may round either way.
    assert len(bad) <= (1 if copies == "previous" else 0), bad[:3]


def explicit_union(kind, child, params, reach=8):
    """The same shapes as the repetition, one node per copy."""
    g = Graph()
    kind_c = "sphere" if "radius" in child else "box"
    ids = []
    if kind == "polar_repeat":
        n = params["count"]
        for k in range(n):
            g.add(f"c{k}", kind_c, **child)
            ids.append(g.add(f"t{k}", "rotate", shape=f"c{k}", rotation=[0, 0, 2 * math.pi * k / n]))
    else:
        s, counts = params["period"], params.get("count")
        rng = [range(-reach, reach + 1) if (s[i] and counts is None) else
               [k - 0.5 * (counts[i] - 1) for k in range(counts[i])] if s[i] else [0] for i in range(3)]
        for a in rng[0]:
            for b in rng[1]:
                for c in rng[2]:
                    k = len(ids)
                    g.add(f"c{k}", kind_c, **child)
                    ids.append(g.add(f"t{k}", "translate", shape=f"c{k}", offset=[s[0] * a, s[1] * b, s[2] * c]))
    top = ids[0]
    for k, i in enumerate(ids[1:]):
        top = g.add(f"u{k}", "union", a=top, b=i)
    g.output = top
    return g


# One layout per node type, framed so that rays pass beside copies in neighbouring cells.
SCENES = [
    ("repeat", dict(center=[0.3, 0.0, 0.0], radius=0.15), dict(period=[1, 0, 0]), ([2.0, -1.5, 0.6], [-1.0, 0.0, 0.0])),
    ("repeat_neighbors", dict(center=[1.3, 0.2, 0.0], radius=0.3), dict(period=[1, 0, 0]), ([2.5, -2.0, 1.0], [-0.5, 0.0, 0.0])),
    ("repeat_limited", dict(center=[0.8, 0.3, 0.0], half_size=[0.5, 0.2, 0.2]), dict(period=[2, 1.5, 0], count=[2, 3, 1]),
     ([3.5, -3.0, 2.0], [0.0, 0.0, 0.0])),
    ("polar_repeat", dict(center=[0.8, 0.15, 0.0], radius=0.15), dict(count=6), ([0.4, -2.2, 0.5], [0.0, 0.0, 0.0])),
]


def hits(img):
    return img.stats[2::4]


@pytest.mark.gpu
@pytest.mark.parametrize("kind, child, params, camera", SCENES, ids=[s[0] for s in SCENES])
def test_off_centre_shapes_render_without_holes(renderers, kind, child, params, camera):
    """The image equals the neighbour-checked render (copies="all") and shows the shapes the
    explicit copies show; the own cell alone (copies="previous") misses some of them."""
    from bench.timing import image_diff
    g = repeated(kind, child, **params)
    ref = explicit_union(kind, child, params)
    for graph in (g, ref):
        graph.sections["camera"] = {"location": camera[0], "look_at": camera[1], "lens": 30.0}
        graph.sections["render"] = {"max_distance": 6.0, "max_steps": 400, "shadows": "off"}
    w, h = 96, 54
    lazy = renderers["lazy"].render(g, w, h, interactive=True)
    every = renderers["all"].render(g, w, h, interactive=True)
    truth = renderers["lazy"].render(ref, w, h, interactive=True)
    before = renderers["previous"].render(g, w, h, interactive=True)
    mean, worst, off = image_diff(lazy, every)
    assert mean < 0.05 and off < 2.0 / (w * h), (mean, worst, off)
    n = w * h
    missed = sum(a != b for a, b in zip(hits(lazy), hits(truth)))
    assert missed <= 2, f"{missed} pixels hit differently from the explicit copies"
    assert sum(hits(truth)) > 0.02 * n
    holes = sum(b > a for a, b in zip(hits(before), hits(truth)))
    assert holes >= 5, "the scene does not exercise what the own cell alone gets wrong"


@pytest.mark.gpu
def test_city_picture_is_the_previous_one(renderers):
    """The city's block lies inside its cell: the lazy search draws what the four cells did."""
    from bench.timing import image_diff
    from sdf_nodes import demos
    g = demos.load("city")
    a = renderers["lazy"].render(g, 64, 36, interactive=True)
    b = renderers["previous"].render(g, 64, 36, interactive=True)
    mean, worst, off = image_diff(a, b)
    assert mean < 0.05 and off == 0, (mean, worst, off)


# --- the own copy alone, in folded shaders ----------------------------------------------------

# Shapes mirror-symmetric about their cell's centre and inside it (the own copy is the nearest:
# the folded shader evaluates it alone), and shapes that are not (the search stays).
CENTRED = [
    ("repeat", "building", dict(width=7.8, depth=5.3, storeys=3, windows_x=3, windows_y=2, arch=1.0,
                                hole_radius=0.8), dict(period=[14, 10, 0])),
    ("repeat_neighbors", "box", dict(center=[0.0, 0.0, 0.3], half_size=[0.5, 0.2, 0.3]), dict(period=[1.0, 1.0, 0])),
    ("repeat_limited", "sphere", dict(center=[0.0, 0.0, 0.0], radius=0.4), dict(period=[1, 1.2, 1], count=[3, 2, 2])),
    ("repeat", "box", dict(center=[0.0, 0.0, 0.0], half_size=[0.5, 0.6, 0.2]), dict(period=[1.0, 1.2, 0.4])),
]
NOT_CENTRED = [
    ("repeat", "building", dict(center=[0.001, 0.0, 0.0], width=7.8, depth=5.3), dict(period=[14, 10, 0])),
    ("repeat", "box", dict(center=[0.0, 0.0, 0.0], half_size=[0.6, 0.2, 0.2]), dict(period=[1.0, 1.0, 0])),
    ("repeat", "building", dict(width=7.8, depth=5.3), dict(period=[14, 10, 3])),  # not symmetric in Z
    ("repeat_limited", "sphere", dict(center=[0.0, 0.2, 0.0], radius=0.4), dict(period=[1, 1.2, 0], count=[3, 2, 1])),
]


def centred(kind, child_type, child, params):
    g = Graph()
    g.add("c", child_type, **child)
    g.output = g.add("r", kind, shape="c", **params)
    return g.check()


@pytest.mark.parametrize("case", CENTRED + NOT_CENTRED)
def test_folded_shaders_evaluate_the_own_copy_alone_where_it_is_the_nearest(case):
    from glsl.scene import codegen
    g = centred(*case)
    folded, block = codegen.generate(g, params="constants").source, codegen.generate(g, params="block").source
    own_only = "repLinearNext" not in folded
    assert own_only == (case in CENTRED)
    # With the numbers in the uniform block the text must not depend on them: the search stays.
    assert "repLinearNext" in block


def field_points(n, reach, seed=5):
    rnd = random.Random(seed)
    return [tuple(rnd.uniform(-r, r) for r in reach) for _ in range(n)]


@pytest.mark.gpu
@pytest.mark.parametrize("case", CENTRED)
def test_the_own_copy_alone_is_the_nearest_copy(renderer, case):
    """The folded shader with the own copy alone against the nearest of the copies placed from
    the definition (CPU), at points inside and between the copies and past a limited row's ends;
    the search's value there is that, or a bound below it where the copies past its window are
    nearer by their boxes."""
    from glsl.scene import codegen
    g = centred(*case)
    period = g.nodes["r"].params["period"]
    reach = [3.5 * p if p else 2.0 for p in period]
    if case[1] == "building":
        reach[2] = 12.0
    pts = field_points(400, reach)
    gpu = renderer.probe(g, pts, scene_source=codegen.generate(g, params="constants").source)
    lazy, shape, P = Evaluator(g), Evaluator(g, "c"), g.resolved("r")
    for p, a in zip(pts, gpu):
        nearest = min(shape.distance(q) for q in all_copies(case[0], P, p))
        assert a == pytest.approx(nearest, abs=2e-4, rel=1e-4), (p, a, nearest)
        assert a >= lazy.distance(p) - 2e-4 - 1e-4 * abs(a), p

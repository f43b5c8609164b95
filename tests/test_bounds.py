"""Bounding volumes (sdf_nodes/program.py): far from an expensive subtree its box's distance
stands in for it. That must stay a true bound of the field whatever lies above the subtree:
smooth booleans, edge profiles and distance modifiers above it pull the surface towards it by up
to their blend radius, so its margin grows by theirs (sdf_nodes/program.py, bound_slack).

The property checked at the output, against the same program without bounds (f exact, f' with
bounds), is `same_side`: f' = f, or 0 < c < f' <= f (outside: a lower bound, never a surface
where there is none), or f <= f' < -c (inside: never deeper than the truth, so that a negation
further up cannot turn it into an overestimate)."""
import math
import random

import pytest

from scenes import random_graph
from sdf_nodes import CATALOG, Graph
from sdf_nodes import program as program_mod
from sdf_nodes.evaluate import Evaluator


def same_side(f, fb, c=1e-6, ordered=True):
    if abs(fb - f) <= 1e-9 * max(1.0, abs(f)):
        return True
    if not ordered:
        return (fb > c and f > c) or (fb < -c and f < -c)
    return c < fb <= f + 1e-12 or f - 1e-12 <= fb < -c


def expensive(g, prefix, center, size=1.0):
    """A subtree of cost 7 (four primitives, three unions): the lowering bounds it."""
    x, y, z = center
    g.add(f"{prefix}s", "sphere", center=[x, y, z], radius=0.5 * size)
    g.add(f"{prefix}b", "box", center=[x + 0.4 * size, y, z], half_size=[0.4 * size, 0.3 * size, 0.3 * size])
    g.add(f"{prefix}t", "torus", center=[x, y + 0.3 * size, z], major_radius=0.4 * size, minor_radius=0.1 * size)
    g.add(f"{prefix}c", "capsule", a=[x - 0.4 * size, y, z], b=[x - 0.4 * size, y, z + 0.5 * size], radius=0.15 * size)
    g.add(f"{prefix}u1", "union", a=f"{prefix}s", b=f"{prefix}b")
    g.add(f"{prefix}u2", "union", a=f"{prefix}t", b=f"{prefix}c")
    return g.add(f"{prefix}u", "union", a=f"{prefix}u1", b=f"{prefix}u2")


def blended_scene():
    """Expensive subtrees under smooth unions whose radius is comparable to the shapes, nested
    under a smooth subtraction and a smooth intersection."""
    g = Graph()
    x = expensive(g, "x", (0.0, 0.0, 0.0))
    g.add("near", "sphere", center=[2.2, 0.0, 0.0], radius=0.8)
    g.add("s1", "smooth_union", a=x, b="near", k=1.6)
    y = expensive(g, "y", (0.0, 2.4, 0.3), 0.8)
    g.add("s2", "smooth_union", a="s1", b=y, k=1.2)
    cut = expensive(g, "z", (1.1, 1.2, 1.4), 0.9)
    g.add("s3", "smooth_subtraction", a="s2", b=cut, k=1.0)
    g.add("big", "box", center=[0.8, 1.0, 0.0], half_size=[3.0, 3.0, 2.0])
    g.output = g.add("s4", "smooth_intersection", a="s3", b="big", k=0.8)
    return g


def nested_cutter_scene():
    """A − (B − X): the cutter of a cutter, where leaving X out would overestimate."""
    g = Graph()
    g.add("a", "box", center=[0, 0, 0], half_size=[2.0, 2.0, 2.0])
    g.add("b", "box", center=[0, 0, 0], half_size=[1.5, 1.5, 3.0])
    x = expensive(g, "x", (0.0, 0.0, 0.0), 0.6)
    g.add("bx", "subtraction", a="b", b=x)
    g.output = g.add("cut", "subtraction", a="a", b="bx")
    return g


def sample(rng, n, lo, hi):
    return [tuple(rng.uniform(a, b) for a, b in zip(lo, hi)) for _ in range(n)]


def check(g, pts, c=1e-6, ordered=True):
    exact, bounded = Evaluator(g), Evaluator(g, bounds="boxes")
    assert any(isinstance(s, program_mod.BoundBlock) for s in bounded.program.steps)
    bad = []
    for p in pts:
        f, fb = exact.distance(p), bounded.distance(p)
        if not same_side(f, fb, c, ordered):
            bad.append((p, f, fb))
    return bad


@pytest.mark.parametrize("scene", [blended_scene, nested_cutter_scene])
def test_a_bound_stays_a_true_bound_under_the_operations_above_it(scene):
    pts = sample(random.Random(17), 4000, (-3, -2.5, -2.5), (4, 5, 3))
    bad = check(scene(), pts)
    assert not bad, f"{len(bad)} points, e.g. {bad[:3]}"


def test_the_boxes_still_stand_in_somewhere():
    g = blended_scene()
    exact, bounded = Evaluator(g), Evaluator(g, bounds="boxes")
    pts = sample(random.Random(3), 800, (-12, -12, -12), (12, 12, 12))
    assert sum(bounded.distance(p) < exact.distance(p) - 1e-6 for p in pts) > 50


@pytest.mark.parametrize("seed", range(60))
def test_random_graphs_keep_the_bound_on_their_side(seed):
    """Every node type in random trees: no phantom surface, and the same field near the
    surface. Not the order: the field of an intersection (a bound) can be less than the distance
    to its box, which is a bound as well (both are at most the distance to the shape); with exact
    subtrees below, as in the scenes above, the stand-in is never above the field."""
    rng = random.Random(seed)
    g = random_graph(rng, size=30)
    if not any(isinstance(s, program_mod.BoundBlock) for s in program_mod.lower(g, bounds="boxes").steps):
        pytest.skip("nothing bounded in this graph")
    pts = sample(rng, 400, (-3, -3, -3), (3, 3, 3))
    bad = check(g, pts, ordered=False)
    assert not bad, f"{len(bad)} points, e.g. {bad[:3]}"


def _q(w, wb, c):
    """Q(c) between a stand-in wb and the true w (see the module's docstring)."""
    return same_side(w, wb, c)


@pytest.mark.parametrize("type_name", sorted(n for n, t in CATALOG.items() if t.role == "combine"))
def test_every_combiner_keeps_a_perturbation_within_its_slack(type_name):
    """For each input: a stand-in and a true value satisfying Q(slack(c)) below the combiner give
    outputs satisfying Q(c), over random values, parameters and sibling distances."""
    t = CATALOG[type_name]
    rng = random.Random(type_name)
    for name in t.inputs:
        for _ in range(3000):
            P = t.resolve({p.name: rng.uniform(0.0, 2.0) if p.kind == "float" else rng.randint(1, 6)
                           for p in t.params if p.kind in ("float", "int")})
            c = rng.choice([1e-3, 0.05, 0.3, 1.0, 3.0])
            need = program_mod.slack_below(t, P, name, c)
            assert need >= c
            side = rng.choice((1.0, -1.0))
            w = side * (need + rng.expovariate(1.0) * rng.choice((0.01, 1.0, 5.0)) + 1e-9)
            wb = side * (need + (abs(w) - need) * rng.random() + 1e-9)
            assert _q(w, wb, need)
            s = rng.uniform(-4.0, 4.0) * rng.choice((0.05, 1.0))
            args = (w, s) if name == "a" else (s, w)
            argsb = (wb, s) if name == "a" else (s, wb)
            o, ob = t.distance(*args, P), t.distance(*argsb, P)
            assert _q(o, ob, c), (type_name, name, vars(P), c, need, w, wb, s, o, ob)
            # unordered (a stand-in above a field that is only a bound): still on the same side
            wu = side * (need + rng.expovariate(1.0) * rng.choice((0.01, 1.0, 5.0)) + 1e-9)
            argsu = (wu, s) if name == "a" else (s, wu)
            ou = t.distance(*argsu, P)
            assert same_side(o, ou, c, ordered=False), (type_name, name, vars(P), c, need, w, wu, s, o, ou)


@pytest.mark.gpu
def test_the_gpu_agrees_with_the_cpu_with_bounds_under_blends():
    from glsl.render.renderer import Renderer
    from glsl.scene import codegen
    g = blended_scene()
    assert " > sdf_params[" in codegen.generate(g, bounds="boxes").source
    pts = sample(random.Random(17), 4000, (-3, -2.5, -2.5), (4, 5, 3))
    exact, bounded = Evaluator(g), Evaluator(g, bounds="boxes")
    with Renderer(bounds="boxes") as r:
        gpu = r.probe(g, pts)
    cpu = bounded.distances(pts)
    off = [(p, a, b) for p, a, b in zip(pts, gpu, cpu) if abs(a - b) > 2e-4 + 1e-4 * abs(b)]
    assert len(off) <= 4, off[:3]
    # and what the GPU draws is on the true side of the exact field: no surface where there is
    # none, never above it outside (to float32's precision)
    tol = [2e-4 + 1e-4 * abs(f) for f in exact.distances(pts)]
    assert not [(p, f, d) for p, f, d, e in zip(pts, exact.distances(pts), gpu, tol)
                if (f > e and d <= 0.0) or (f < -e and d >= 0.0) or (f > 0.0 and d > f + e)]
    assert not math.isnan(sum(gpu))


@pytest.mark.gpu
def test_bounds_give_the_same_picture_under_blends():
    from glsl.render.renderer import Renderer
    g = blended_scene()
    with Renderer(bounds="boxes") as rb, Renderer(bounds=False) as rp:
        a = rb.render(g, 96, 64, ao=True, shadows="soft")
        b = rp.render(g, 96, 64, ao=True, shadows="soft")
    ca, cb = a.color, b.color
    mean = sum(abs(x - y) for i, (x, y) in enumerate(zip(ca, cb)) if i % 4 < 3) / (0.75 * len(ca))
    assert mean < 1.0 / 255.0


# --- unions that skip what is farther than their best so far (bounds="unions", and True) ---------

def _city():
    from sdf_nodes import demos
    return demos.load("city")


def _many():
    """16 buildings in a balanced tree of unions on a plane (bench/scale.py's growing city)."""
    from bench import scale
    return scale.growing(4, 4)


@pytest.mark.parametrize("scene", [_city, _many])
@pytest.mark.parametrize("mode", ["unions", True])
def test_skipping_unions_give_the_same_field_and_colours(scene, mode):
    """Exact fields below: a skipped shape's box is no nearer than the best so far, so the
    union's result is the same, and the colour too (the tree's order decides ties)."""
    g = scene()
    prog = program_mod.lower(g, bounds=mode)
    assert any(isinstance(s, program_mod.UnionBegin) for s in prog.steps)
    exact, skip = Evaluator(g), Evaluator(g, bounds=mode)
    lo, hi = g.focus_bounds()
    rng = random.Random(11)
    pts = sample(rng, 600, tuple(a - 5 for a in lo), tuple(b + 5 for b in hi))
    if mode == "unions":
        assert [exact.material(p) for p in pts] == [skip.material(p) for p in pts]
    else:
        assert not [p for p in pts if not same_side(exact.distance(p), skip.distance(p), 1e-6)]


def test_a_union_tree_is_a_hierarchy_of_gates():
    g = _many()
    gates, stack, depth = 0, [(program_mod.lower(g, bounds="unions").steps, 0)], 0
    while stack:
        steps, d = stack.pop()
        for s in steps:
            if isinstance(s, program_mod.Gate):
                gates += 1
                depth = max(depth, d + 1)
                stack.append((s.body, d + 1))
    assert gates == 16 + 15  # every building and every union below the scene's top
    assert depth == 5            # log2(16) unions, then the building


@pytest.mark.parametrize("seed", range(60))
def test_random_graphs_with_skipping_unions_stay_on_their_side(seed):
    rng = random.Random(seed)
    g = random_graph(rng, size=30)
    exact, skip = Evaluator(g), Evaluator(g, bounds=True)
    bad = [p for p in sample(rng, 300, (-3, -3, -3), (3, 3, 3))
           if not same_side(exact.distance(p), skip.distance(p), 1e-6, ordered=False)]
    assert not bad


@pytest.mark.gpu
@pytest.mark.parametrize("mode", ["unions", True])
def test_skipping_unions_on_the_gpu_match_the_cpu(mode):
    from glsl.render.renderer import Renderer
    g = _many()
    lo, hi = g.focus_bounds()
    pts = sample(random.Random(2), 500, tuple(a - 5 for a in lo), tuple(b + 5 for b in hi))
    with Renderer(bounds=mode) as r:
        gpu, mats = r.probe(g, pts, with_material=True)
    cpu = Evaluator(g, bounds=mode)
    off = [p for p, d in zip(pts, gpu) if abs(d - cpu.distance(p)) > 2e-4 + 1e-4 * abs(cpu.distance(p))]
    assert len(off) <= 2


@pytest.mark.gpu
@pytest.mark.parametrize("mode", ["unions", True])
def test_skipping_unions_give_the_same_picture(mode):
    from glsl.render.renderer import Renderer
    g = _many()
    with Renderer(bounds=mode) as rb, Renderer(bounds=False) as rp:
        a = rb.render(g, 64, 36)
        b = rp.render(g, 64, 36)
    ca, cb = a.color, b.color
    mean = sum(abs(x - y) for i, (x, y) in enumerate(zip(ca, cb)) if i % 4 < 3) / (0.75 * len(ca))
    assert mean < 1.0 / 255.0


def test_fields_keep_bounds_true():
    """A union tree holding a shape whose size a field drives (its box is infinite: never
    skipped, never stood in for) and one whose blend radius comes folded from a Value node
    (the margin takes the folded radius, not the socket's own number)."""
    from sdf_nodes.graph import Link
    g = Graph()
    x = expensive(g, "x", (0.0, 0.0, 0.0))
    y = expensive(g, "y", (2.5, 0.0, 0.0))
    g.add("pos", "position")
    g.add("xyz", "separate_xyz", vector=Link("pos"))
    g.add("wave", "math", operation="sine", a=Link("xyz", "z"))
    g.add("r", "math", operation="multiply_add", a=Link("wave"), b=0.2, c=0.7)
    g.add("ball", "sphere", center=[1.2, 1.8, 0.0], radius=Link("r"))
    w = expensive(g, "w", (1.0, -1.8, 0.0))
    g.add("held", "union", a=w, b="ball")  # expensive, and its box infinite
    g.add("u1", "union", a=x, b="held")
    g.add("k", "value", value=1.5)
    g.output = g.add("u2", "smooth_union", a="u1", b=y, k=Link("k"))
    g.nodes["u2"].params["k"] = 0.01  # the socket's own number, which the link overrides
    exact = Evaluator(g)
    rng = random.Random(7)
    pts = [tuple(rng.uniform(-3.0, 5.0) for _ in range(3)) for _ in range(3000)]
    f = exact.distances(pts)
    for mode in (True, "boxes", "unions"):
        fb = Evaluator(g, bounds=mode).distances(pts)
        bad = [(p, a, b) for p, a, b in zip(pts, f, fb) if not same_side(a, b)]
        assert not bad, (mode, bad[:3])

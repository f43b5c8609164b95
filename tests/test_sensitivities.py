"""Every declared Param.sensitivity against the node's own distance (sdf_nodes/fields.py).

A sensitivity s says how much a node's distance can change per unit change of the parameter,
so that a field of Lipschitz bound L on it leaves the distance (1 + s·L)-Lipschitz and the code
generator's division by that keeps it a bound. Checked here by finite differences on the CPU
evaluator: for every node type and every parameter that declares one, at random points and
random values of all its float parameters within their ranges,
|d(p; P + δe) - d(p; P)| <= s · |δ| (s taken at the larger of the two values where it depends
on P), for steps δ from a millimetre to half a metre. A shape operation's inputs are exact
shapes (a sphere and a box) held fixed; a profile is evaluated through an Extrude (no rounding,
no taper: 1-Lipschitz in the profile's distance, so the profile's own change is not hidden).

Plus one end to end: nodes with a point-varying field on a newly declared parameter report a
distance within which no point lies on the other side of the surface.
"""
import math
import random
import zlib

import pytest

from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.fields import sensitivity
from sdf_nodes.graph import Link
from sdf_nodes.program import DistStep, PostStep, lower

# Types whose sensitivities this file cannot check on one node: the building family belongs to
# tests/test_building.py; the rest are checked here.
SKIP_TYPES = {"building", "window_grid", "floors"}
SPAN = 1.5          # points in [-SPAN, SPAN]^3
TOL = 1e-9


def declared():
    out = []
    for name, t in sorted(CATALOG.items()):
        if t.role == "value" or name in SKIP_TYPES:
            continue
        for p in t.params:
            if p.linkable and p.kind != "color" and p.sensitivity is not None:
                out.append((name, p.name))
    return out


def _range(p):
    lo = p.min if p.min is not None else -1.0
    hi = p.max if p.max is not None else lo + (1.0 if p.min is not None else 2.0)
    return lo, hi


def random_params(t, rng):
    """Random values of the node's float, int and vector parameters within their ranges."""
    out = {}
    for p in t.params:
        if p.kind in ("float", "vec3") and rng.random() < 0.25:
            continue  # its default, often an edge case (a taper or rounding of 0)
        if p.kind == "int" and p.linkable:  # a count: a few small ones (the worst for stairs)
            out[p.name] = rng.randint(int(p.min or 0), min(int(p.max or 8), int(p.min or 0) + 7))
        elif p.kind == "float":
            lo, hi = _range(p)
            out[p.name] = rng.uniform(lo, hi)
        elif p.kind == "vec3" and p.subtype not in ("DIRECTION",):
            lo, hi = _range(p)
            if p.subtype == "XYZ" and p.min is not None:  # scales: keep them reasonable
                hi = lo + 2.0
            out[p.name] = [rng.uniform(lo, hi) for _ in range(3)]
    return out


def moved(p, v, rng, size):
    """v moved by about `size` along a random direction, kept in range; and the step's length."""
    lo, hi = _range(p)
    lo = p.min if p.min is not None else -math.inf
    hi = p.max if p.max is not None else math.inf
    if p.kind == "float":
        w = min(max(v + rng.choice((-1.0, 1.0)) * size, lo), hi)
        return w, abs(w - v)
    u = [rng.gauss(0.0, 1.0) for _ in range(3)]
    n = math.sqrt(sum(x * x for x in u)) or 1.0
    w = [min(max(x + size * y / n, lo), hi) for x, y in zip(v, u)]
    return w, math.sqrt(sum((a - b) ** 2 for a, b in zip(v, w)))


def graph_for(name, params, rng):
    """A graph whose output distance is node `name`'s, with fixed exact inputs."""
    t = CATALOG[name]
    g = Graph()
    ball = dict(center=[rng.uniform(-0.3, 0.3) for _ in range(3)], radius=rng.uniform(0.2, 0.7))
    box = dict(center=[rng.uniform(-0.3, 0.3) for _ in range(3)], half_size=[rng.uniform(0.1, 0.6) for _ in range(3)])
    if t.dims == 2 and t.role == "primitive":  # a profile: through an Extrude
        if name == "curve":  # a closed outline and an open stroke, which `thickness` widens
            params["polylines"] = [{"closed": True, "points": [[-0.5, -0.5], [0.2, -0.5], [0.2, 0.3]]},
                                   {"closed": False, "points": [[0.0, 0.6], [0.7, 0.1], [0.9, 0.8]]}]
        g.add("n", name, **params)
        g.output = g.add("x", "extrude", shape="n", half_height=0.6)
        return g
    if t.role == "combine":
        g.add("a", "sphere", **ball)
        g.add("b", "box", **box)
        g.output = g.add("n", name, a="a", b="b", **params)
        return g
    if t.role == "domain":
        if t.input_dims == 2:
            g.add("c", "rectangle", half_x=rng.uniform(0.1, 0.5), half_y=rng.uniform(0.1, 0.5))
            shape = "c"
            if t.dims == 2:
                g.add("n", name, shape="c", **params)
                g.output = g.add("x", "extrude", shape="n", half_height=0.6)
                return g
        else:
            shape = g.add("c", "box", **box)
        if name == "extrude" and params.get("rounding", 0.0) > params.get("half_height", 0.3):
            params["rounding"] = params.get("half_height", 0.3)  # more is refused (_extrude_check)
        g.output = g.add("n", name, shape=shape, **params)
        return g
    g.output = g.add("n", name, **params)
    return g


def _distance_fn(g):
    if g.validate():
        return None
    return Evaluator(g).distance


@pytest.mark.parametrize("name, param", declared(), ids=[f"{n}.{p}" for n, p in declared()])
def test_a_declared_sensitivity_bounds_the_distances_change(name, param):
    t = CATALOG[name]
    p = t.param(param)
    rng = random.Random(zlib.crc32(f"{name}.{param}".encode()))
    worst, checked = 0.0, 0
    for trial in range(80):
        params = random_params(t, rng)
        size = (1e-3, 1e-2, 0.1, 0.5)[trial % 4]
        v = params.get(param, p.default)
        if isinstance(v, tuple):
            v = list(v)
        w, step = moved(p, v, rng, size)
        if step == 0.0:
            continue
        seed = rng.random()
        g1 = graph_for(name, dict(params, **{param: v}), random.Random(seed))
        g2 = graph_for(name, dict(params, **{param: w}), random.Random(seed))
        d1, d2 = _distance_fn(g1), _distance_fn(g2)
        if d1 is None or d2 is None:
            continue
        P1, P2 = g1.resolved("n"), g2.resolved("n")
        for _ in range(10):
            q = tuple(rng.uniform(-SPAN, SPAN) for _ in range(3))
            if t.field_region is not None:  # a sensitivity within reach of the origin: at q, |q|'s
                P1.reach = P2.reach = math.sqrt(sum(x * x for x in q))
            s = max(sensitivity(p, P1), sensitivity(p, P2))
            change = abs(d2(q) - d1(q))
            worst = max(worst, change / step)
            assert change <= s * step * (1.0 + 1e-6) + TOL, (name, param, v, w, q, change / step, s)
            checked += math.isfinite(s)  # an infinite one (extrude's height under a taper) says nothing
    assert checked >= 150, checked  # a few hundred points, most often


def test_a_sensitivity_is_declared_only_where_the_evaluators_scale_the_distance():
    """The CPU evaluator and the code generator multiply by the step factor the distance of a
    primitive's or a boolean's step and of a domain node's post step (sdf_nodes/evaluate.py,
    glsl/scene/codegen.py; a domain node with no post of its own whose point a field moves gets
    one from lowering); a sensitivity elsewhere would be reported on the node and never
    applied: the distance would overestimate. Each declared node, with fields on its declared
    parameters, has such a step carrying its fields."""
    wrong = []
    for name in sorted({n for n, _ in declared()}):
        steps = lower(fielded_graph(name)).steps
        if not any(s.node == "n" and s.fields and (isinstance(s, PostStep) or (isinstance(s, DistStep)))
                   for s in steps):
            wrong.append(name)
    assert wrong == []


@pytest.mark.parametrize("name, param, inputs", [
    ("columns_union", "radius", ("a", "b")), ("stairs_union", "count", ("a", "b")),
    ("transform", "rotation", ("shape",)), ("repeat", "period", ("shape",)), ("scale", "factor", ("shape",)), ("ellipsoid", "radii", ()),
])
def test_a_field_on_a_parameter_without_a_sensitivity_is_refused_on_the_node(name, param, inputs):
    g = Graph()
    kids = {k: g.add(k, "sphere", radius=0.3) for k in inputs}
    g.output = g.add("n", name, **kids, **{param: _wave(g, 0.1, 0.5)})
    problems = [pr for pr in g.validate() if pr.node == "n"]
    assert any(f"parameter {param} cannot vary over space" in pr.message for pr in problems), problems


# --- end to end: a field on a newly declared parameter keeps the distance a bound -------------

def _wave(g, amplitude, base, axis="x", frequency=3.0):
    """base + amplitude · sin(frequency · Position.axis): a field of Lipschitz bound
    amplitude · frequency."""
    g.add("pos", "position")
    g.add("xyz", "separate_xyz", vector=Link("pos"))
    g.add("f", "math", operation="multiply", a=Link("xyz", axis), b=frequency)
    g.add("sin", "math", operation="sine", a=Link("f"))
    return Link(g.add("w", "math", operation="multiply_add", a=Link("sin"), b=amplitude, c=base))


def sized_graphs():
    g = Graph()
    g.output = g.add("s", "capsule", a=[0.0, 0.0, -0.5], b=[0.0, 0.0, 0.5], radius=_wave(g, 0.1, 0.3, "z"))
    yield "capsule radius", g
    g = Graph()
    g.output = g.add("s", "cone", half_height=0.5, radius_bottom=_wave(g, 0.15, 0.4, "x"), radius_top=0.1)
    yield "cone radius_bottom", g
    g = Graph()
    g.add("b", "sphere", radius=0.3)
    g.output = g.add("s", "elongate", shape="b", amount=_wave(g, 0.15, 0.25, "z"))  # a float fills the vector
    yield "elongate amount", g
    g = Graph()
    g.add("b", "box", half_size=[0.3, 0.3, 0.3])
    g.output = g.add("s", "onion", shape="b", thickness=_wave(g, 0.05, 0.08, "x", 4.0))
    yield "onion thickness", g
    g = Graph()
    g.add("c", "circle", radius=_wave(g, 0.1, 0.4, "y"))
    g.output = g.add("s", "extrude", shape="c", half_height=0.4)
    yield "circle radius (extruded)", g

def test_the_end_to_end_graphs_do_vary():
    for name, g in sized_graphs():
        an = g.fields()
        assert g.validate() == [], name
        assert any(0.0 < f < 1.0 for f in an.step_factors().values()), name


@pytest.mark.parametrize("name, g", list(sized_graphs()), ids=[n for n, _ in sized_graphs()])
def test_a_field_on_a_declared_parameter_keeps_the_distance_a_bound(name, g):
    """No point of the ball of the reported radius around p lies on the other side of the
    surface (the unscaled implicit function's sign, judged by the sign of the distance)."""
    assert g.validate() == []
    ev = Evaluator(g)
    rng = random.Random(11)
    checked = 0
    for _ in range(50):
        p = tuple(rng.uniform(-1.2, 1.2) for _ in range(3))
        d = ev.distance(p)
        if abs(d) < 1e-3:
            continue
        sign = 1.0 if d > 0 else -1.0
        for _ in range(300):
            u = [rng.gauss(0, 1) for _ in range(3)]
            n = math.sqrt(sum(x * x for x in u))
            r = abs(d) * rng.random() ** (1 / 3)
            q = tuple(a + r * x / n for a, x in zip(p, u))
            assert sign * ev.distance(q) > -1e-9, (name, p, d, q)
        checked += 1
    assert checked > 30


def fielded_graph(name):
    """Node `name` with a field of Position on every parameter that declares a sensitivity:
    its value (mid-range, clear of the minimum) plus 0.05 · sin(3 x + a phase per param)."""
    t = CATALOG[name]
    rng = random.Random(zlib.crc32(name.encode()))
    g = graph_for(name, {}, rng)
    g.add("pos", "position")
    g.add("xyz", "separate_xyz", vector=Link("pos"))
    node = g.nodes["n"]
    for k, (n2, param) in enumerate(x for x in declared() if x[0] == name):
        p = t.param(param)
        v = g.resolved("n").__dict__[param]
        base = (sum(v) / 3.0 if isinstance(v, tuple) else v)
        if p.min is not None:
            base = max(base, p.min + 0.1)
        if p.max is not None:
            base = min(base, p.max - 0.1)
        g.add(f"f{k}", "math", operation="multiply_add", a=Link("xyz", "xyz"[k % 3]), b=3.0, c=0.7 * k)
        g.add(f"s{k}", "math", operation="sine", a=Link(f"f{k}"))
        g.add(f"w{k}", "math", operation="multiply_add", a=Link(f"s{k}"), b=0.05, c=base)
        node.links[param] = Link(f"w{k}")
    return g


FIELDED = sorted({n for n, _ in declared()})


@pytest.mark.gpu
def test_every_declared_sensitivity_compiles_and_the_gpu_agrees_with_the_cpu(renderer):
    """A field on each declared parameter: the shader evaluates it and divides by the same
    step factor as the CPU evaluator."""
    rng = random.Random(23)
    pts = [tuple(rng.uniform(-1.2, 1.2) for _ in range(3)) for _ in range(48)]
    for name in FIELDED:
        g = fielded_graph(name)
        assert g.validate() == [], (name, g.validate())
        k = g.fields().step_factor("n")
        assert k is not None and 0.0 < k < 1.0, (name, k)
        ev = Evaluator(g)
        cpu = [ev.distance(p) for p in pts]
        gpu = renderer.probe(g, pts)
        for p, d, gd in zip(pts, cpu, gpu):
            assert abs(gd - d) <= 2e-4 + 1e-4 * abs(d), (name, p, d, gd)


def test_extrudes_height_under_a_taper_is_refused_on_the_node():
    """Its sensitivity is 1 straight and unbounded under a taper (the scale at z moves with it)."""
    for taper, refused in ((0.0, False), (0.3, True)):
        g = Graph()
        g.add("c", "circle", radius=0.4)
        g.output = g.add("n", "extrude", shape="c", taper=taper, half_height=_wave(g, 0.05, 0.4))
        problems = [pr.message for pr in g.validate() if pr.node == "n"]
        # refused as any field without a bound over space is: per copy of a repetition only
        assert any("half_height" in m and ("no Lipschitz bound" in m or "not over space" in m)
                   for m in problems) == refused, (taper, problems)

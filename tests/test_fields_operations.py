"""Fields that vary over space on the sizes of booleans (sdf_nodes/nodes/booleans.py), on the
offsets of Translate and Profile Transform and on Rotate's angles (sdf_nodes/nodes/domain.py,
profiles.py).

The sensitivities are checked by finite differences with every other declared one
(tests/test_sensitivities.py); here they are also checked to be reached (a lower declaration
would fail there; the rotation's at gimbal lock, where it is). End to end, for each newly
allowed parameter: the distance the evaluators report never exceeds the distance to the
surface found by dense steps along the steepest and random directions (for the profiles
declared approx, never more than sqrt(2) times it, as at constant sizes), sphere tracing finds
the dense-step depth, the box is unbounded where a field varies over space and holds the
largest size or every offset a Cell gives per copy, bounding volumes keep every point's side,
the GPU agrees with the CPU, colours included, and every export format compiles."""
import math
import random
import zlib

import pytest

from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.catalog import LINKABLE
from sdf_nodes.fields import convert_interval, sensitivity
from sdf_nodes.graph import Link
from sdf_nodes.program import lower
from test_bounds import expensive, same_side
from test_export import check_all_formats
from test_fields import dense_depth, sphere_trace
from test_sensitivities import SPAN, declared, graph_for, moved, random_params

# Every parameter this work newly lets a field that varies over space drive.
MOVES = {"translate": ("offset",), "profile_transform": ("x", "y"), "rotate": ("rotation",)}
NEW = [(n, p) for n, p in declared() if CATALOG[n].role == "combine" or p in MOVES.get(n, ())]
NEW_TYPES = sorted({n for n, _ in NEW})
# The profiles declared approx overestimate by up to sqrt(2) at constant sizes already
# (tests/test_operations.py): a field keeps them within that.
APPROX = math.sqrt(2.0)


def waves(g, node, params, rng):
    """Each of `params` of `node` driven by base + amplitude sin(4 x_axis + phase): a size about
    one and a half times its default, amplitude 0.6 x that (a Lipschitz bound of 2.4 x base); an
    offset or angles 0.1 + 0.25 sin (a bound of 1; a float filling a vector, sqrt(3))."""
    g.add("pos", "position")
    g.add("xyz", "separate_xyz", vector=Link("pos"))
    t = CATALOG[g.nodes[node].type]
    for k, name in enumerate(params):
        if name in MOVES.get(t.name, ()):
            base, amplitude = 0.1, 0.25
        else:
            base = 1.5 * t.param(name).default + 0.05
            amplitude = 0.6 * base
        g.add(f"f{k}", "math", operation="multiply_add", a=Link("xyz", "xyz"[k % 3]), b=4.0, c=rng.uniform(0, 6))
        g.add(f"s{k}", "math", operation="sine", a=Link(f"f{k}"))
        g.add(f"w{k}", "math", operation="multiply_add", a=Link(f"s{k}"), b=amplitude, c=base)
        g.nodes[node].links[name] = Link(f"w{k}")
    return g


def fielded(name):
    """Node `name` (output "n") over test_sensitivities.graph_for's inputs (a sphere and a box;
    a box; a rectangle, extruded), a wave on each newly allowed param, the inputs coloured apart."""
    rng = random.Random(zlib.crc32(name.encode()))
    g = graph_for(name, {}, rng)
    for child, colour in (("a", [0.9, 0.2, 0.1]), ("b", [0.1, 0.3, 0.9]), ("c", [0.1, 0.3, 0.9])):
        if child in g.nodes:
            g.nodes[child].params["color"] = colour
    return waves(g, "n", [p for n, p in NEW if n == name], rng)


def raw(g):
    """(evaluator, the unscaled implicit function): the distance over the node's step factor
    (a profile's: its Extrude's distance, of the same sign)."""
    ev = Evaluator(g)
    k = g.fields().step_factor("n")
    return ev, (lambda p: ev.distance(p) / k)


def near_box(g):
    """The box of the node's inputs (its own is unbounded where a field varies over space)."""
    boxes = g.node_bounds(None, g.fields())
    kids = [boxes[c] for c in g.nodes["n"].inputs.values()]
    return (tuple(min(b[0][i] for b in kids) for i in range(3)), tuple(max(b[1][i] for b in kids) for i in range(3)))


def _unit(v):
    n = math.sqrt(sum(x * x for x in v)) or 1.0
    return tuple(x / n for x in v)


@pytest.mark.parametrize("name", NEW_TYPES)
def test_a_field_on_a_new_parameter_gives_a_step_factor_shown_on_the_node(name):
    g = fielded(name)
    assert g.validate() == [], g.validate()
    an = g.fields()
    t = CATALOG[name]
    P = t.resolve(an.params["n"])
    for k, v in (an.region("n") or {}).items():
        setattr(P, k, v)
    expected = 1.0 + sum(sensitivity(t.param(p), P) * convert_interval(an.interval(f"w{k}", "value"), "float",
                                                                      LINKABLE[t.param(p).kind])[2]
                         for k, p in enumerate(p for n, p in NEW if n == name))
    assert an.step_factors()["n"] == pytest.approx(1.0 / expected)
    assert 1.0 / expected < 0.95  # a field strong enough to matter


@pytest.mark.parametrize("name", NEW_TYPES)
def test_the_reported_distance_never_exceeds_the_dense_step_distance(name):
    """Along the steepest direction of the unscaled function and along random ones, no sign
    change lies nearer than the reported distance (over sqrt(2) for the approx profiles)."""
    g = fielded(name)
    ev, f = raw(g)
    c = APPROX if CATALOG[name].exactness == "approx" else 1.0
    rng = random.Random(zlib.crc32(name.encode()) + 1)
    checked = 0
    lo, hi = near_box(g)
    for _ in range(120):
        if checked == 20:
            break
        p = tuple(rng.uniform(a - 0.3, b + 0.3) for a, b in zip(lo, hi))  # near the shape
        d = ev.distance(p)
        if abs(d) < 1e-3:
            continue
        sign = 1.0 if d > 0 else -1.0
        e = 1e-5
        grad = [(f(tuple(x + (e if i == j else 0.0) for j, x in enumerate(p)))
                 - f(tuple(x - (e if i == j else 0.0) for j, x in enumerate(p)))) / (2 * e) for i in range(3)]
        dirs = [_unit([-sign * x for x in grad])] + [_unit([rng.gauss(0, 1) for _ in range(3)]) for _ in range(5)]
        reach = abs(d) / c * (1.0 - 1e-6)
        for u in dirs:
            hit = dense_depth(lambda q: sign * f(q), p, u, tmax=reach, h=reach / 40)
            assert hit is None, (name, p, d, u, hit)
        checked += 1
    assert checked == 20, checked


@pytest.mark.parametrize("name", ["smooth_union", "stairs_subtraction", "groove", "tongue", "translate",
                                  "profile_transform", "rotate"])
def test_sphere_tracing_a_fielded_operation_finds_the_dense_step_depth(name):
    g = fielded(name)
    ev, f = raw(g)
    lo, hi = near_box(g)
    rng = random.Random(3)
    found = 0
    for _ in range(8):  # rays through the middle of the shape's box, oblique to its faces
        aim = tuple(rng.uniform(0.7 * a + 0.3 * b, 0.3 * a + 0.7 * b) for a, b in zip(lo, hi))
        rd = _unit((0.5 + rng.uniform(-0.05, 0.05), 0.6 + rng.uniform(-0.05, 0.05), 1.0))
        ro = tuple(a - 2.5 * x for a, x in zip(aim, rd))
        traced, dense = sphere_trace(ev, ro, rd), dense_depth(f, ro, rd)
        if dense is None:
            assert traced is None, (name, ro, rd, traced)
        else:
            found += 1
            assert traced == pytest.approx(dense, abs=2e-4), (name, ro, rd)
    assert found >= 4


GLOBAL = [(n, p) for n, p in NEW if CATALOG[n].field_region is None]  # the rotation's: below


@pytest.mark.parametrize("name, param", GLOBAL, ids=[f"{n}.{p}" for n, p in GLOBAL])
def test_the_declared_sensitivity_is_reached(name, param):
    """Finite differences of the distance in the parameter come within 5% of the declared
    sensitivity: a lower one would fail tests/test_sensitivities.py's check that it bounds them."""
    t = CATALOG[name]
    p = t.param(param)
    rng = random.Random(zlib.crc32(f"{name}.{param}".encode()) + 7)
    worst = 0.0
    for trial in range(60):
        params = random_params(t, rng)
        v = params.get(param, p.default)
        w, step = moved(p, v, rng, (1e-3, 1e-2)[trial % 2])
        if step == 0.0:
            continue
        seed = rng.random()
        g1 = graph_for(name, dict(params, **{param: v}), random.Random(seed))
        g2 = graph_for(name, dict(params, **{param: w}), random.Random(seed))
        s = max(sensitivity(p, g1.resolved("n")), sensitivity(p, g2.resolved("n")))
        if s == 0.0:
            continue  # one step of stairs: min(a, b), which the radius does not move
        d1, d2 = Evaluator(g1).distance, Evaluator(g2).distance
        for _ in range(10):
            q = tuple(rng.uniform(-SPAN, SPAN) for _ in range(3))
            worst = max(worst, abs(d2(q) - d1(q)) / step / s)
    assert 0.95 <= worst <= 1.0 + 1e-6, worst


def cell_blend(kind="smooth_union", size="k", top=0.6):
    """Two balls blended, the blend's size a Cell's random value mapped to 0.05..top, repeated."""
    g = Graph()
    g.add("c", "cell", seed=3)
    g.add("r", "map_range", value=Link("c", "random"), to_min=0.05, to_max=top)
    g.add("a", "sphere", center=[-0.2, 0.0, 0.0], radius=0.25, color=[0.9, 0.2, 0.1])
    g.add("b", "sphere", center=[0.2, 0.1, 0.0], radius=0.2, color=[0.1, 0.3, 0.9])
    g.add("n", kind, a="a", b="b", **{size: Link("r")})
    g.output = g.add("rep", "repeat", shape="n", period=[1.2, 1.2, 0.0])
    return g


def test_the_rotations_sensitivity_is_reached_at_gimbal_lock():
    """At θy = π/2 the X and Z axes of Rz·Ry·Rx line up, and angles moving along (-1, 0, 1)
    turn the point about Z at sqrt(2) times their rate: a ball's distance then changes at
    sqrt(2) |p| per radian (within 1%), where |p| is large beside the ball's offset from p."""
    theta = (0.0, math.pi / 2, 0.0)
    delta = 1e-5
    moved_theta = (theta[0] - delta / math.sqrt(2.0), theta[1], theta[2] + delta / math.sqrt(2.0))
    p = (-0.05, 1.0, 0.0)  # beside the ball's centre (0, 1, 0), on the circle's tangent
    d = []
    for angles in (theta, moved_theta):
        g = Graph()
        g.add("c", "sphere", center=[0.0, 1.0, 0.0], radius=0.02)  # y: unmoved by the turn about y
        g.output = g.add("n", "rotate", shape="c", rotation=list(angles))
        d.append(Evaluator(g).distance(p))
    t = CATALOG["rotate"]
    P = t.resolve({"rotation": theta})
    P.reach = math.sqrt(sum(x * x for x in p))
    s = sensitivity(t.param("rotation"), P)
    assert 0.99 <= abs(d[1] - d[0]) / delta / s <= 1.0 + 1e-4


def test_a_rotation_by_a_field_uses_the_ball_beyond_its_reach_and_needs_a_bounded_shape():
    g = fielded("rotate")
    an = g.fields()
    reach, radius = an.region("n")["reach"], an.region("n")["radius"]
    lo, hi = g.node_bounds(None, an)["c"]
    assert radius == pytest.approx(max(math.sqrt(sum(x * x for x in (a, b, c))) for a in (lo[0], hi[0])
                                       for b in (lo[1], hi[1]) for c in (lo[2], hi[2])))
    assert reach > radius
    ev = Evaluator(g)
    for p in ((0.0, 0.0, 2.0), (1.5, -1.5, 0.3), tuple((reach + 1e-3) * x for x in _unit((1.0, 2.0, 3.0)))):
        r = math.sqrt(sum(x * x for x in p))
        assert r > reach and ev.distance(p) == pytest.approx(r - radius)
    g = Graph()
    g.add("c", "plane")
    g.output = g.add("n", "rotate", shape="c")
    waves(g, "n", ["rotation"], random.Random(1))
    assert any("needs a shape with finite bounds" in pr.message for pr in g.validate() if pr.node == "n")


@pytest.mark.parametrize("name", NEW_TYPES)
def test_the_box_is_unbounded_where_a_field_varies_over_space(name):
    """A stand-in's box distance could exceed the scaled distance there (primitives keep the same rule)."""
    g = fielded(name)
    lo, hi = g.node_bounds(None, g.fields())["n"]
    assert all(math.isinf(x) for x in (*lo, *hi)), (lo, hi)


@pytest.mark.parametrize("kind, size", [("smooth_union", "k"), ("round_union", "radius"), ("tongue", "height")])
def test_a_size_a_cell_gives_per_copy_keeps_the_copy_exact_and_its_box_the_largest(kind, size):
    g = cell_blend(kind, size)
    assert g.validate() == []
    an = g.fields()
    assert an.step_factor("n") is None  # constant in each copy: nothing to scale
    t = CATALOG[kind]
    boxes = g.node_bounds(None, an)
    want = t.bounds(t.resolve({size: 0.6}), {"a": boxes["a"], "b": boxes["b"]})
    least = t.bounds(t.resolve({size: 0.05}), {"a": boxes["a"], "b": boxes["b"]})
    assert [*boxes["n"][0], *boxes["n"][1]] == pytest.approx([*want[0], *want[1]])
    assert [*boxes["n"][0], *boxes["n"][1]] != pytest.approx([*least[0], *least[1]])
    lazy, every = Evaluator(g), Evaluator(g, copies="all")
    rng = random.Random(6)
    for _ in range(300):
        p = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.6, 0.6))
        assert lazy.distance(p) == pytest.approx(every.distance(p), abs=1e-12), p


def test_an_offset_a_cell_gives_per_copy_keeps_the_copy_exact_and_its_box_every_offset():
    g = Graph()
    g.add("c", "cell", seed=5)
    g.add("r", "map_range", value=Link("c", "random"), to_min=-0.1, to_max=0.35)
    g.add("s", "sphere", radius=0.3)
    g.add("n", "translate", shape="s", offset=Link("r"))  # a float fills the vector
    g.output = g.add("rep", "repeat", shape="n", period=[1.0, 1.0, 0.0])
    assert g.validate() == []
    an = g.fields()
    assert an.step_factor("n") is None
    lo, hi = g.node_bounds(None, an)["n"]
    assert [*lo, *hi] == pytest.approx([-0.4] * 3 + [0.65] * 3)
    lazy, every = Evaluator(g), Evaluator(g, copies="all")
    rng = random.Random(6)
    for _ in range(300):
        p = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.8, 0.8))
        assert lazy.distance(p) == pytest.approx(every.distance(p), abs=1e-12), p


def cell_turned():
    """A box off the origin turned about Z by a Cell's random angle per copy, repeated."""
    g = Graph()
    g.add("c", "cell", seed=9)
    g.add("r", "map_range", value=Link("c", "random"), to_min=0.0, to_max=3.0)
    g.add("a", "combine_xyz", z=Link("r"))
    g.add("s", "box", center=[0.25, 0.0, 0.0], half_size=[0.2, 0.1, 0.1], color=Link("a", "vector"))
    g.add("n", "rotate", shape="s", rotation=Link("a", "vector"))
    g.output = g.add("rep", "repeat", shape="n", period=[1.0, 1.0, 0.0])
    return g


def test_angles_a_cell_gives_per_copy_keep_the_copy_exact_and_its_box_the_ball():
    g = cell_turned()
    assert g.validate() == []
    an = g.fields()
    assert an.step_factor("n") is None
    radius = math.sqrt(0.45 ** 2 + 0.1 ** 2 + 0.1 ** 2)
    lo, hi = g.node_bounds(None, an)["n"]
    assert [*lo, *hi] == pytest.approx([-radius] * 3 + [radius] * 3)
    lazy, every = Evaluator(g), Evaluator(g, copies="all")
    rng = random.Random(6)
    for _ in range(300):
        p = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.6, 0.6))
        assert lazy.distance(p) == pytest.approx(every.distance(p), abs=1e-12), p


def test_a_translate_without_a_field_keeps_no_post_step():
    """The step lowering adds only scales: a Translate by numbers (or by a value folded in)
    has none, so its shader and its ray hooks below are as before."""
    g = Graph()
    g.add("s", "sphere", radius=0.3)
    g.add("v", "value", value=0.2)
    g.output = g.add("n", "translate", shape="s", offset=Link("v"))
    assert [type(s).__name__ for s in lower(g).steps] == ["PointStep", "DistStep"]


def test_bounding_volumes_keep_a_fielded_boolean_on_the_same_side():
    """Expensive subtrees blended by a smooth union whose k a field drives (its box is that of
    the largest k), in a union tree with another: every bounds mode keeps each point's side."""
    g = Graph()
    x = expensive(g, "x", (0.0, 0.0, 0.0))
    y = expensive(g, "y", (1.2, 0.0, 0.0))
    z = expensive(g, "z", (0.5, 2.5, 0.0))
    g.add("n", "smooth_union", a=x, b=y)
    waves(g, "n", ["k"], random.Random(2))
    g.output = g.add("top", "union", a="n", b=z)
    assert g.validate() == [] and 0.0 < g.fields().step_factor("n") < 1.0
    exact = Evaluator(g)
    rng = random.Random(8)
    pts = [tuple(rng.uniform(-2.0, 3.5) for _ in range(3)) for _ in range(1500)]
    f = exact.distances(pts)
    for mode in (True, "boxes", "unions"):
        fb = Evaluator(g, bounds=mode).distances(pts)
        bad = [(p, a, b) for p, a, b in zip(pts, f, fb) if not same_side(a, b)]
        assert not bad, (mode, bad[:3])


def test_columns_radius_and_counts_stay_refused_and_say_why():
    for name, param, why in (("columns_union", "radius", "flutes' phase"), ("stairs_union", "count", "")):
        g = Graph()
        g.add("a", "sphere", radius=0.3)
        g.add("b", "box", center=[0.3, 0.0, 0.0])
        g.output = g.add("n", name, a="a", b="b")
        waves(g, "n", [param], random.Random(1))
        problems = [pr.message for pr in g.validate() if pr.node == "n"]
        assert any(f"parameter {param} cannot vary over space" in m and why in m for m in problems), problems


@pytest.mark.gpu
def test_the_gpu_agrees_with_the_cpu_on_fielded_operations_colours_included(renderer):
    rng = random.Random(29)
    pts = [tuple(rng.uniform(-1.2, 1.2) for _ in range(3)) for _ in range(64)]
    graphs = [(name, fielded(name)) for name in NEW_TYPES] + [("per cell k", cell_blend()),
                                                              ("per cell angles", cell_turned())]
    for name, g in graphs:
        ev = Evaluator(g)
        gpu_d, gpu_m = renderer.probe(g, pts, with_material=True)
        for p, gd, gm in zip(pts, gpu_d, gpu_m):
            d, colour = ev.material(p)
            assert abs(gd - ev.distance(p)) <= 2e-4 + 1e-4 * abs(d), (name, p, gd, d)
            assert abs(gm[0] - d) <= 2e-4 + 1e-4 * abs(d), (name, p, gm, d)
            if abs(gm[0] - d) < 1e-5:
                assert gm[1:] == pytest.approx(colour, abs=1e-4), (name, p, gm, colour)


@pytest.mark.parametrize("name", ["smooth_union", "round_subtraction", "translate", "profile_transform", "rotate"])
def test_fielded_operations_export_valid_glsl(name):
    """The scaled boolean, the post step that only scales, the region's test and the inverse
    rotation computed per point, in every export format."""
    check_all_formats(fielded(name))

"""Booleans and domain operations against their definitions, and the lecture's pictures."""
import math
import random

import pytest

from sdf_nodes import Graph
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.vec import euler_xyz_matrix, mat3_mul

RNG = random.Random(3)
POINTS = [tuple(RNG.uniform(-2, 2) for _ in range(3)) for _ in range(200)]


def two_shapes(op, **params):
    g = Graph()
    g.add("box", "box", half_size=[1, 1, 1], color=[1, 0, 0])
    g.add("ball", "sphere", center=[0.8, 0, 0], radius=0.9, color=[0, 0, 1])
    g.output = g.add("op", op, a="box", b="ball", **params)
    return Evaluator(g), Evaluator(g, "box"), Evaluator(g, "ball")


@pytest.mark.parametrize("op, f", [
    ("union", lambda a, b: min(a, b)),
    ("subtraction", lambda a, b: max(a, -b)),
    ("intersection", lambda a, b: max(a, b)),
])
def test_sharp_booleans(op, f):
    ev, a, b = two_shapes(op)
    for p in POINTS:
        assert ev.distance(p) == pytest.approx(f(a.distance(p), b.distance(p)))


def test_smooth_union_formula_and_k_zero():
    ev, a, b = two_shapes("smooth_union", k=0.5)
    for p in POINTS:
        da, db = a.distance(p), b.distance(p)
        h = max(0.5 - abs(da - db), 0) / 0.5
        assert ev.distance(p) == pytest.approx(min(da, db) - h * h * 0.5 / 4)
        assert ev.distance(p) <= min(da, db) + 1e-12
    sharp, a, b = two_shapes("smooth_union", k=0.0)
    for p in POINTS:
        assert sharp.distance(p) == min(a.distance(p), b.distance(p))


@pytest.mark.parametrize("op, sharp", [("smooth_subtraction", "subtraction"), ("smooth_intersection", "intersection")])
def test_smooth_variants_meet_sharp_ones_far_from_the_seam(op, sharp):
    ev, a, b = two_shapes(op, k=0.3)
    sh, _, _ = two_shapes(sharp)
    for p in POINTS:
        da, db = a.distance(p), b.distance(p)
        other = -db if op == "smooth_subtraction" else db
        if abs(da - other) > 0.3:
            assert ev.distance(p) == pytest.approx(sh.distance(p))
        else:
            assert ev.distance(p) >= sh.distance(p) - 1e-12


def test_seed_subtraction_picture_box_with_spherical_hole():
    g = Graph()
    g.add("box", "box", half_size=[1, 1, 1])
    g.add("ball", "sphere", radius=1.25)
    g.output = g.add("cut", "subtraction", a="box", b="ball")
    ev = Evaluator(g)
    assert ev.distance((0, 0, 0)) > 0           # the centre is in the hole: outside
    assert ev.distance((0.95, 0.95, 0.95)) < 0  # the corners remain
    assert ev.distance((0, 0, 0.99)) > 0        # the face centre is cut through


def test_colours_survive_booleans():
    ev, _, _ = two_shapes("union")
    assert ev.material((-0.9, 0, 0))[1] == (1.0, 0.0, 0.0)
    assert ev.material((1.6, 0, 0))[1] == (0.0, 0.0, 1.0)
    ev, _, _ = two_shapes("subtraction")
    assert ev.material((-0.5, 0.9, 0))[1] == (1.0, 0.0, 0.0)
    ev, _, _ = two_shapes("smooth_union", k=1.0)
    mixed = ev.material((0.45, 1.0, 0))[1]
    assert 0.05 < mixed[0] < 0.95 and abs(mixed[0] + mixed[2] - 1.0) < 1e-9


def child_and(op, **params):
    g = Graph()
    g.add("c", "box", center=[0.3, 0.1, -0.2], half_size=[0.4, 0.3, 0.2])
    g.output = g.add("op", op, shape="c", **params)
    return Evaluator(g), Evaluator(g, "c")


def test_translate_rotate_scale():
    ev, c = child_and("translate", offset=[1, -2, 0.5])
    for p in POINTS:
        assert ev.distance(p) == pytest.approx(c.distance((p[0] - 1, p[1] + 2, p[2] - 0.5)))
    # 90 degrees about Z takes +X to +Y: the rotated shape at R·q is the child at q.
    ev, c = child_and("rotate", rotation=[0, 0, math.pi / 2])
    for p in POINTS:
        assert ev.distance((-p[1], p[0], p[2])) == pytest.approx(c.distance(p))
    rot = (0.3, -0.7, 1.1)
    R = euler_xyz_matrix(*rot)
    ev, c = child_and("rotate", rotation=list(rot))
    for p in POINTS:
        assert ev.distance(mat3_mul(R, p)) == pytest.approx(c.distance(p))
    ev, c = child_and("scale", factor=2.5)
    for p in POINTS:
        assert ev.distance(p) == pytest.approx(c.distance(tuple(x / 2.5 for x in p)) * 2.5)


def test_euler_order_matches_blender():
    # Blender's XYZ Euler applies X first, then Y, then Z: R = Rz·Ry·Rx.
    R = euler_xyz_matrix(math.pi / 2, 0, math.pi / 2)
    # Rx(90) takes +Y to +Z; Rz(90) leaves +Z alone.
    assert mat3_mul(R, (0, 1, 0)) == pytest.approx((0, 0, 1))
    # Rx(90) leaves +X; Rz(90) takes +X to +Y.
    assert mat3_mul(R, (1, 0, 0)) == pytest.approx((0, 1, 0))


def test_repeat_periodic_and_original_in_place():
    ev, c = child_and("repeat", period=[2, 3, 0])
    for p in POINTS[:50]:
        d = ev.distance(p)
        assert ev.distance((p[0] + 2, p[1], p[2])) == pytest.approx(d)
        assert ev.distance((p[0] - 4, p[1] + 6, p[2])) == pytest.approx(d)
    for p in [(0.3, 0.1, -0.2), (0.5, 0.2, 0.0)]:
        assert ev.distance(p) == pytest.approx(c.distance(p))
    # Z is not repeated
    assert ev.distance((0.3, 0.1, 5.8)) == pytest.approx(c.distance((0.3, 0.1, 5.8)))


@pytest.mark.parametrize("kind", ["repeat", "repeat_neighbors"])
def test_repeat_fills_the_gap_the_own_cell_alone_leaves(kind):
    # A box that overhangs its cell: its own cell's copy alone cuts it at the cell border.
    g = Graph()
    g.add("c", "box", center=[0.8, 0, 0], half_size=[0.5, 0.2, 0.2])
    g.output = g.add("r", kind, shape="c", period=[2, 0, 0])
    ev, child = Evaluator(g), Evaluator(g, "c")

    def own_cell(q):  # what repetition used to evaluate: q - period * round(q / period)
        return child.distance((q[0] - 2.0 * math.floor(q[0] / 2.0 + 0.5), q[1], q[2]))

    def copies(q):  # the definition: the nearest of the copies
        return min(child.distance((q[0] - 2.0 * k, q[1], q[2])) for k in range(-4, 5))
    p = (1.1, 0, 0)  # inside the overhanging box part that lies in the next cell
    assert ev.distance(p) < 0 < own_cell(p)
    for q in POINTS:
        assert ev.distance(q) == pytest.approx(copies(q), abs=1e-12)
        assert ev.distance(q) <= own_cell(q) + 1e-12


def test_limited_repeat_counts_and_mirror_and_polar():
    ev, c = child_and("repeat_limited", period=[2, 0, 0], count=[3, 1, 1])
    for k in (-1, 0, 1):
        assert ev.distance((0.3 + 2 * k, 0.1, -0.2)) == pytest.approx(-0.2)
    assert ev.distance((0.3 + 4, 0.1, -0.2)) > 1.0
    ev, c = child_and("mirror", axes=[True, False, False])
    for p in POINTS[:40]:
        assert ev.distance(p) == pytest.approx(c.distance((abs(p[0]), p[1], p[2])))
    g = Graph()
    g.add("s", "sphere", center=[2, 0, 0], radius=0.3)
    g.output = g.add("pol", "polar_repeat", shape="s", count=6)
    ev = Evaluator(g)
    for k in range(6):
        a = 2 * math.pi * k / 6
        assert ev.distance((2 * math.cos(a), 2 * math.sin(a), 0)) == pytest.approx(-0.3)


def test_modifiers():
    ev, c = child_and("round", radius=0.1)
    ev2, _ = child_and("onion", thickness=0.05)
    for p in POINTS[:50]:
        assert ev.distance(p) == pytest.approx(c.distance(p) - 0.1)
        assert ev2.distance(p) == pytest.approx(abs(c.distance(p)) - 0.05)
    g = Graph()
    g.add("s", "sphere", radius=0.5)
    g.output = g.add("e", "elongate", shape="s", amount=[1, 0, 0])
    ev = Evaluator(g)
    assert ev.distance((0.9, 0, 0)) == pytest.approx(-0.5)
    assert ev.distance((2.0, 0, 0)) == pytest.approx(0.5)
    assert ev.distance((0.0, 0, 1.0)) == pytest.approx(0.5)


def test_twist_and_bend_are_identity_at_rate_zero():
    for op in ("twist", "bend"):
        ev, c = child_and(op, rate=0.0)
        for p in POINTS[:30]:
            assert ev.distance(p) == pytest.approx(c.distance(p))


def test_transform_matches_translate_rotate_scale_chain():
    g = Graph()
    g.add("c", "box", center=[0.3, 0.1, -0.2], half_size=[0.4, 0.3, 0.2])
    g.add("t", "transform", shape="c", location=[1, 2, 3], rotation=[0.2, 0.4, 0.6], scale=[2, 2, 2])
    g.add("s", "scale", shape="c", factor=2)
    g.add("r", "rotate", shape="s", rotation=[0.2, 0.4, 0.6])
    g.add("m", "translate", shape="r", offset=[1, 2, 3])
    g.output = "t"
    a, b = Evaluator(g, "t"), Evaluator(g, "m")
    for p in POINTS:
        assert a.distance(p) == pytest.approx(b.distance(p))


# --- Edge-profile combinators (chamfer, round, stairs, columns, groove, tongue, engrave, pipe)
# against the formulas of tests/oracles.py and brute-force distances to the surface they make.

from oracles import COMBINERS, box_exact, brute_distance, sphere_exact, surface_samples  # noqa: E402
from sdf_nodes import CATALOG  # noqa: E402

BOX = ((0.2, 0.1, 0.0), (0.5, 0.4, 0.3))
BALL = ((0.4, 0.0, 0.25), 0.45)
PROFILES = sorted(COMBINERS)
SQRT2 = math.sqrt(2)


def profile_scene(name, params):
    g = Graph()
    g.add("a", "box", center=list(BOX[0]), half_size=list(BOX[1]), color=[1, 0, 0])
    g.add("b", "sphere", center=list(BALL[0]), radius=BALL[1], color=[0, 0, 1])
    g.output = g.add("op", name, a="a", b="b", **params)
    return g


def oracle_field(name):
    f = COMBINERS[name][1]
    return lambda p: f(box_exact(p, *BOX), sphere_exact(p, *BALL))


def test_every_combinator_has_an_oracle():
    combiners = {n for n, t in CATALOG.items() if t.role == "combine"}
    old = {"union", "subtraction", "intersection", "smooth_union", "smooth_subtraction", "smooth_intersection"}
    assert combiners - old == set(COMBINERS)


# Points near the blends: around the seam of the box and the ball, where the profiles act.
NEAR = [tuple(RNG.uniform(-0.6, 1.0) for _ in range(3)) for _ in range(300)]


@pytest.mark.parametrize("name", PROFILES)
def test_profile_matches_its_formula(name):
    params, _ = COMBINERS[name]
    ev = Evaluator(profile_scene(name, params))
    field = oracle_field(name)
    for p in NEAR:
        assert ev.distance(p) == pytest.approx(field(p), abs=1e-9), (name, p)


@pytest.mark.parametrize("name", PROFILES)
def test_profile_with_zero_size_is_the_sharp_operation(name):
    t = CATALOG[name]
    zero = {p.name: 0.0 for p in t.params if p.kind == "float"}
    g = profile_scene(name, zero)
    ev, a, b = Evaluator(g), Evaluator(g, "a"), Evaluator(g, "b")
    sharp = {"union": min, "subtraction": lambda x, y: max(x, -y), "intersection": max,
             "pipe": lambda x, y: math.hypot(x, y)}
    for p in NEAR[:100]:
        da, db, d = a.distance(p), b.distance(p), ev.distance(p)
        if name in ("groove", "tongue", "engrave"):
            assert (d < 0) == (da < 0) or min(abs(da), abs(db)) < 1e-9, (name, p)  # nothing cut or added
        else:
            assert (d < 0) == (sharp[name.split("_")[-1]](da, db) < 0), (name, p)  # the same surface


def expected_colour(name, da, db):
    """The colour rules, from the module's doc: red is a's colour, blue b's."""
    r = COMBINERS[name][0].get("radius", 0.0)

    def mixed(w):
        w = min(max(w, 0.0), 1.0)
        return (w, 0.0, 1.0 - w)
    if name.endswith("_subtraction") or name in ("groove", "tongue", "engrave"):
        return (1.0, 0.0, 0.0)
    if name == "round_union":
        return mixed(0.5 + 0.5 * (db - da) / r)
    if name == "round_intersection":
        return mixed(0.5 + 0.5 * (da - db) / r)
    if name == "pipe":
        return mixed(0.5 + 0.5 * (abs(db) - abs(da)) / r)
    if name.endswith("_union"):
        return (1.0, 0.0, 0.0) if da <= db else (0.0, 0.0, 1.0)
    return (1.0, 0.0, 0.0) if da >= db else (0.0, 0.0, 1.0)


@pytest.mark.parametrize("name", PROFILES)
def test_profile_colour_rule(name):
    params, _ = COMBINERS[name]
    ev = Evaluator(profile_scene(name, params))
    for p in NEAR:
        da, db = box_exact(p, *BOX), sphere_exact(p, *BALL)
        assert ev.material(p)[1] == pytest.approx(expected_colour(name, da, db), abs=1e-9), (name, p)


@pytest.mark.gpu
@pytest.mark.parametrize("name", PROFILES)
def test_gpu_profile_matches_its_formula_and_colour(renderer, name):
    params, _ = COMBINERS[name]
    field = oracle_field(name)
    # off the colour seam a = b, where float32 may pick the other side
    pts = [p for p in NEAR if abs(box_exact(p, *BOX) - sphere_exact(p, *BALL)) > 1e-3]
    gpu, mats = renderer.probe(profile_scene(name, params), pts, with_material=True)
    for p, d, m in zip(pts, gpu, mats):
        assert d == pytest.approx(field(p), abs=2e-4), (name, p)
        want = expected_colour(name, box_exact(p, *BOX), sphere_exact(p, *BALL))
        assert m[1:] == pytest.approx(want, abs=1e-4), (name, p)


C45 = math.cos(math.pi / 4)
H = 0.03


@pytest.mark.parametrize("name", PROFILES)
def test_profile_exactness_against_brute_force(name):
    """bound: |d| never exceeds the distance to the surface; approx (a profile that mixes both
    distances into one term): within the factor sqrt(2) that its gradient can reach."""
    params, _ = COMBINERS[name]
    t = CATALOG[name]
    ev = Evaluator(profile_scene(name, params))
    field = oracle_field(name)
    samples = surface_samples(lambda p: field(p) < 0, 1.0, H)
    assert len(samples) > 500
    lo, hi = profile_scene(name, params).bounds()  # the declared bounds hold the whole surface
    assert all(lo[i] - 1e-4 <= s[i] <= hi[i] + 1e-4 for s in samples for i in range(3)), name
    rng = random.Random(len(name))
    pts = [tuple(rng.uniform(-0.8, 1.1) for _ in range(3)) for _ in range(80)]
    factor = {"bound": 1.0, "approx": SQRT2}[t.exactness]
    worst = 0.0
    for p in pts:
        d = ev.distance(p)
        true = brute_distance(p, samples)  # >= the true distance, by at most ~H
        if true > H:
            assert (d < 0) == (field(p) < 0), (name, p, d)
        assert abs(d) <= factor * true + 2e-3, (name, p, d, true)
        if true > 2 * H:
            worst = max(worst, abs(d) / true)
    print(f"{name}: {t.exactness}, max |d|/distance {worst:.3f}")

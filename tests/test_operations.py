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

"""2D profiles against their outlines (brute force) and closed forms; Extrude and Revolve
against analytic solids; validation of what may link to what."""
import math
import random

import pytest

from oracles import (PROFILE_SHAPES, brute_distance, outline_samples, random_points, surface_samples)
from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator

PROFILES = sorted(n for n, t in CATALOG.items() if t.dims == 2 and t.role == "primitive")
H = 0.01
RNG = random.Random(23)


def profile_ev(name, params, z=0.0):
    g = Graph()
    g.add("n", name, **params)
    g.output = g.add("x", "extrude", shape="n", half_height=1e6)  # tall: the profile itself
    ev = Evaluator(g)
    return lambda x, y: ev.distance((x, y, z))


def test_every_profile_has_an_oracle():
    assert set(PROFILES) == set(PROFILE_SHAPES)
    assert all(CATALOG[n].category == "Profiles" for n in PROFILES + ["extrude", "revolve", "profile_transform"])


@pytest.mark.parametrize("name", sorted(PROFILE_SHAPES))
def test_profile_against_brute_force_outline(name):
    params, inside, half = PROFILE_SHAPES[name]
    assert CATALOG[name].exactness == "exact"
    f = profile_ev(name, params, z=0.3)  # any height: a profile ignores z
    samples = outline_samples(inside, half, H)
    assert len(samples) > 100
    for _ in range(150):
        x, y = RNG.uniform(-1.2 * half, 1.2 * half), RNG.uniform(-1.2 * half, 1.2 * half)
        d = f(x, y)
        true = min(math.hypot(x - s[0], y - s[1]) for s in samples)  # >= the true distance, by ~H
        if true > H:
            assert (d < 0) == inside(x, y), (name, x, y, d)
        assert abs(d) <= true + 1e-6, (name, x, y, d, true)
        assert abs(d) >= true - H, (name, x, y, d, true)


def test_profile_closed_forms():
    circle = profile_ev("circle", {"radius": 0.7})
    square = profile_ev("polygon", {"radius": 0.8, "sides": 4})  # an edge facing +X: axis-aligned
    rect = profile_ev("rectangle", {"half_x": 0.8 / math.sqrt(2), "half_y": 0.8 / math.sqrt(2)})
    # a star whose inner corners sit on the lines between its tips is the polygon of its tips,
    # which has a corner on +X: the regular polygon turned by half a sector
    star = profile_ev("star", {"radius": 0.6, "inner_radius": 0.6 * math.cos(math.pi / 6), "points": 6})
    hexagon = profile_ev("polygon", {"radius": 0.6, "sides": 6})
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    ring = profile_ev("arc", {"radius": 0.5, "aperture": math.pi, "thickness": 0.1})
    stroke = profile_ev("segment", {"ax": -0.5, "ay": 0.0, "bx": 0.5, "by": 0.0, "thickness": 0.2})
    for _ in range(200):
        x, y = RNG.uniform(-1.5, 1.5), RNG.uniform(-1.5, 1.5)
        assert circle(x, y) == pytest.approx(math.hypot(x, y) - 0.7, abs=1e-12)
        assert square(x, y) == pytest.approx(rect(x, y), abs=1e-9)
        assert star(x, y) == pytest.approx(hexagon(c * x + s * y, -s * x + c * y), abs=1e-9)
        assert ring(x, y) == pytest.approx(abs(math.hypot(x, y) - 0.5) - 0.1, abs=1e-9)
        along = max(abs(x) - 0.5, 0.0)
        assert stroke(x, y) == pytest.approx(math.hypot(along, y) - 0.2, abs=1e-9)


def solid(profile, params, op, **op_params):
    g = Graph()
    g.add("n", profile, **params)
    g.output = g.add("s", op, shape="n", **op_params)
    return g


def cylinder(p, r, h):
    """Distance to the capped cylinder, written from its three cases."""
    rho, z = math.hypot(p[0], p[1]), abs(p[2])
    if rho <= r and z <= h:
        return -min(r - rho, h - z)
    return math.hypot(max(rho - r, 0.0), max(z - h, 0.0))


POINTS = random_points(RNG, 1.5, 300, far=20)


def test_extruded_circle_is_the_capped_cylinder():
    ev = Evaluator(solid("circle", {"radius": 0.6}, "extrude", half_height=0.4))
    for p in POINTS:
        assert ev.distance(p) == pytest.approx(cylinder(p, 0.6, 0.4), abs=1e-9)


def test_rounded_extrusion_of_a_circle_is_the_rounded_cylinder():
    ev = Evaluator(solid("circle", {"radius": 0.6}, "extrude", half_height=0.4, rounding=0.1))
    for p in POINTS:
        # the cylinder 0.1 smaller every way, grown by 0.1
        assert ev.distance(p) == pytest.approx(cylinder(p, 0.5, 0.3) - 0.1, abs=1e-9)


def test_extrusion_commutes_with_union_of_profiles():
    g = Graph()
    g.add("c", "circle", radius=0.3)
    g.add("r", "rectangle", half_x=0.6, half_y=0.1)
    g.add("u", "union", a="c", b="r")
    g.add("x", "extrude", shape="u", half_height=0.25, rounding=0.05)
    g.add("xc", "extrude", shape="c", half_height=0.25, rounding=0.05)
    g.add("xr", "extrude", shape="r", half_height=0.25, rounding=0.05)
    g.output = g.add("ux", "union", a="xc", b="xr")
    a, b = Evaluator(g, "x"), Evaluator(g, "ux")
    for p in POINTS:  # the extrusion is increasing in the profile's distance
        assert a.distance(p) == pytest.approx(b.distance(p), abs=1e-12)


def test_tapered_extrusion_is_a_frustum_and_within_its_stated_factor():
    R, h, taper = 0.5, 0.4, 0.6
    ev = Evaluator(solid("circle", {"radius": R}, "extrude", half_height=h, taper=taper))

    def inside(p):  # the radius shrinks linearly from R at the bottom to R(1 - taper) at the top
        return abs(p[2]) < h and math.hypot(p[0], p[1]) < R * (1 - taper * (p[2] + h) / (2 * h))
    samples = surface_samples(inside, 0.6, 0.025)
    factor = math.sqrt(1 + (taper * R / (2 * h)) ** 2)
    for p in random_points(random.Random(4), 0.8, 80):
        d, true = ev.distance(p), brute_distance(p, samples)
        if true > 0.025:
            assert (d < 0) == inside(p), p
        assert abs(d) <= factor * true + 1e-3, (p, d, true)


def test_rounded_extrusion_of_a_rectangle_is_a_bound():
    g = solid("rectangle", {"half_x": 0.5, "half_y": 0.3}, "extrude", half_height=0.3, rounding=0.1)
    ev = Evaluator(g)

    def inside(p):
        # the rectangle in plan; within 0.1 of the top or bottom, a quarter circle of radius
        # 0.1 swept round the outline takes the edge away
        depth = min(0.5 - abs(p[0]), 0.3 - abs(p[1]))  # how far in from the outline
        above = abs(p[2]) - 0.2
        if depth <= 0 or above >= 0.1:
            return False
        return above <= 0 or depth > 0.1 - math.sqrt(0.01 - above * above)
    samples = surface_samples(inside, 0.6, 0.025)
    for p in random_points(random.Random(5), 0.8, 80):
        d, true = ev.distance(p), brute_distance(p, samples)
        if true > 0.025:
            assert (d < 0) == inside(p), p
        assert abs(d) <= true + 1e-3, (p, d, true)


def torus(p, R, r):
    return math.hypot(math.hypot(p[0], p[1]) - R, p[2]) - r


def test_revolved_offset_circle_is_the_torus():
    ev = Evaluator(solid("circle", {"radius": 0.2}, "revolve", offset=0.6))
    for p in POINTS:
        assert ev.distance(p) == pytest.approx(torus(p, 0.6, 0.2), abs=1e-9)


@pytest.mark.parametrize("angle", [1.0, 2.5, 4.5])
def test_partial_revolve_is_the_torus_sector_and_a_bound(angle):
    ev = Evaluator(solid("circle", {"radius": 0.2}, "revolve", offset=0.6, angle=angle))

    def inside(p):
        a = math.atan2(p[1], p[0]) % (2 * math.pi)
        return torus(p, 0.6, 0.2) < 0 and a < angle
    samples = surface_samples(inside, 0.85, 0.03)
    rng = random.Random(int(angle * 10))
    for p in random_points(rng, 1.0, 80):
        d, true = ev.distance(p), brute_distance(p, samples)
        if true > 0.03:
            assert (d < 0) == inside(p), (p, d)
        assert abs(d) <= true + 1e-3, (p, d, true)
        a = math.atan2(p[1], p[0]) % (2 * math.pi)
        if 0.05 < a < angle - 0.05 and math.hypot(p[0], p[1]) > 0.3:  # well inside the turn, outside it
            assert d == pytest.approx(max(torus(p, 0.6, 0.2), d), abs=1e-9)


def test_bounds_hold_the_solids():
    for g, inside, half in [
        (solid("star", {"radius": 0.6, "inner_radius": 0.25}, "extrude", half_height=0.3, taper=0.5),
         None, 0.8),
        (solid("rectangle", {"half_x": 0.2, "half_y": 0.3}, "revolve", offset=0.5), None, 1.0),
    ]:
        lo, hi = g.bounds()
        ev = Evaluator(g)
        for p in random_points(random.Random(8), half, 3000):
            if ev.distance(p) < 0:
                assert all(lo[i] <= p[i] <= hi[i] for i in range(3)), p


def test_validation_names_the_node_where_a_profile_meets_a_shape():
    g = Graph()
    g.add("c", "circle")
    g.add("ball", "sphere")
    g.add("moved", "translate", shape="c")
    g.add("mixed", "union", a="c", b="ball")
    g.add("flat", "extrude", shape="ball")
    g.add("both", "union", a="moved", b="flat")
    g.output = "both"
    by_node = {p.node: p.message for p in g.validate()}
    assert set(by_node) == {"moved", "mixed", "flat"}  # every node is checked, reachable or not
    assert "2D profile" in by_node["moved"] and "Extrude or Revolve" in by_node["moved"]
    assert "input a is a 2D profile and input b a 3D shape" in by_node["mixed"]
    assert "3D shape" in by_node["flat"] and "Extrude needs a 2D profile" in by_node["flat"]
    # "both" sits above the mistakes: its inputs have no kind, so it is not named again


def test_profiles_join_profiles_and_the_output_must_be_a_shape():
    g = Graph()
    g.add("c", "circle", radius=0.3)
    g.add("r", "rectangle")
    g.add("cut", "chamfer_subtraction", a="r", b="c", radius=0.05)
    g.output = "cut"
    problems = g.validate()
    assert [(p.node, "Extrude or Revolve" in p.message) for p in problems] == [("cut", True)]
    g.output = g.add("solid", "revolve", shape="cut", offset=1.0)
    assert g.validate() == []
    assert Evaluator(g).distance((1.0, 0.0, 0.0)) > 0  # the hole of the cut rectangle


def test_profile_colour_reaches_the_solid():
    g = solid("star", {"color": [0.1, 0.8, 0.2]}, "extrude", half_height=0.2)
    assert Evaluator(g).material((0.0, 0.0, 0.0))[1] == (0.1, 0.8, 0.2)


def test_profile_transform_turns_then_moves():
    g = Graph()
    g.add("r", "rectangle", half_x=0.4, half_y=0.1)
    g.add("m", "profile_transform", shape="r", x=0.3, y=-0.2, angle=math.pi / 2)
    g.output = g.add("x", "extrude", shape="m", half_height=1e6)
    ev = Evaluator(g)
    for _ in range(200):
        x, y = RNG.uniform(-1, 1), RNG.uniform(-1, 1)
        # a quarter turn stands the rectangle up: 0.1 wide in X, 0.4 tall in Y, about (0.3, -0.2)
        qx, qy = abs(x - 0.3) - 0.1, abs(y + 0.2) - 0.4
        want = math.hypot(max(qx, 0), max(qy, 0)) + min(max(qx, qy), 0)
        assert ev.distance((x, y, 0.5)) == pytest.approx(want, abs=1e-9)
    lo, hi = Graph.bounds(g, "m")
    assert lo[:2] == pytest.approx((0.2, -0.6)) and hi[:2] == pytest.approx((0.4, 0.2))


@pytest.mark.gpu
def test_gpu_partial_revolve_taper_and_rounding_match_the_cpu(renderer):
    g = Graph()
    g.add("s", "star", radius=0.4, inner_radius=0.2, points=5)
    g.add("m", "profile_transform", shape="s", x=0.1, angle=0.3)
    g.add("e", "extrude", shape="m", half_height=0.3, rounding=0.05, taper=0.4)
    g.add("a", "arc", radius=0.3, aperture=1.2, thickness=0.06)
    g.add("r", "revolve", shape="a", offset=0.8, angle=4.0)
    g.output = g.add("u", "round_union", a="e", b="r", radius=0.1)
    pts = random_points(random.Random(9), 1.3, 400)
    cpu = Evaluator(g)
    gpu = renderer.probe(g, pts)
    for p, d in zip(pts, gpu):
        assert d == pytest.approx(cpu.distance(p), abs=2e-4 + 1e-4 * abs(d)), p

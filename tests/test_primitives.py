"""Every primitive against its closed form, an independent brute-force oracle, and (for exact
ones) the unit-length gradient."""
import math
import random
import zlib

import pytest

from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator
from oracles import SHAPES, brute_distance, random_points, surface_samples

PRIMITIVES = [n for n, t in CATALOG.items() if t.role == "primitive" and t.dims == 3]  # profiles: test_profiles.py
H = 0.03  # surface sampling grid spacing


def evaluator(name, params):
    g = Graph()
    g.output = g.add("s", name, **params)
    return Evaluator(g)


def test_at_least_fifteen_primitives_and_all_have_oracles():
    assert len(PRIMITIVES) >= 15
    # the mesh grid has its oracles in test_mesh_grid.py: meshes against analytic shapes
    assert set(PRIMITIVES) - {"plane", "mesh_grid"} <= set(SHAPES)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_primitive_against_brute_force_surface_sampling(name):
    params, inside, half = SHAPES[name]
    t = CATALOG[name]
    ev = evaluator(name, params)
    samples = surface_samples(inside, half, H)
    assert len(samples) > 200
    rng = random.Random(zlib.crc32(name.encode()))
    for p in random_points(rng, half, 60, far=10):
        d = ev.distance(p)
        true = brute_distance(p, samples)  # >= the true distance, by at most ~H
        if true > H:
            assert (d < 0) == inside(p), (name, p, d)
        if t.exactness == "exact":
            assert abs(d) <= true + 1e-9 + 1e-3, (name, p, d, true)
            assert abs(d) >= true - H, (name, p, d, true)
        elif t.exactness == "bound":
            assert abs(d) <= true + 1e-3, (name, p, d, true)
    # points on the surface samples are at distance ~0
    for s in samples[:: max(1, len(samples) // 50)]:
        assert abs(ev.distance(s)) < (2 * H if t.exactness == "exact" else 0.2), (name, s)


@pytest.mark.parametrize("name", [n for n in PRIMITIVES if CATALOG[n].exactness == "exact"])
def test_exact_gradient_has_unit_length(name):
    params = SHAPES.get(name, ({},))[0]
    ev = evaluator(name, params)
    rng = random.Random(7)
    e = 1e-5
    norms = []
    for p in random_points(rng, 1.0, 150):
        g = [(ev.distance(tuple(p[j] + (e if j == i else 0) for j in range(3))) -
              ev.distance(tuple(p[j] - (e if j == i else 0) for j in range(3)))) / (2 * e) for i in range(3)]
        norms.append(math.sqrt(sum(x * x for x in g)))
    assert max(norms) <= 1.0 + 1e-3, (name, max(norms))
    # Central differences straddling a crease (the medial axis) read below 1; few points do.
    assert sum(abs(n - 1.0) < 1e-3 for n in norms) >= 0.9 * len(norms), name


def test_closed_forms():
    s = evaluator("sphere", {"center": [1, 2, 3], "radius": 0.5})
    assert s.distance((1, 2, 3)) == pytest.approx(-0.5)
    assert s.distance((4, 6, 3)) == pytest.approx(4.5)
    b = evaluator("box", {"half_size": [1, 2, 3]})
    assert b.distance((0, 0, 0)) == pytest.approx(-1.0)
    assert b.distance((2, 3, 4)) == pytest.approx(math.sqrt(3))
    assert b.distance((0, 5, 0)) == pytest.approx(3.0)
    p = evaluator("plane", {"normal": [0, 0, 2], "offset": 1})
    assert p.distance((5, 5, 3)) == pytest.approx(2.0)
    t = evaluator("torus", {"major_radius": 1, "minor_radius": 0.25})
    assert t.distance((1, 0, 0)) == pytest.approx(-0.25)
    assert t.distance((0, 0, 0)) == pytest.approx(0.75)
    c = evaluator("cylinder", {"radius": 1, "half_height": 2})
    assert c.distance((0, 0, 3)) == pytest.approx(1.0)
    assert c.distance((3, 0, 0)) == pytest.approx(2.0)
    cap = evaluator("capsule", {"a": [0, 0, 0], "b": [0, 0, 2], "radius": 0.5})
    assert cap.distance((0, 0, 3)) == pytest.approx(0.5)
    assert cap.distance((2, 0, 1)) == pytest.approx(1.5)


def test_unsigned_is_the_seeds_unsigned_distance():
    g = Graph()
    g.add("s", "sphere", radius=1.0)
    g.output = g.add("u", "unsigned", shape="s")
    ev = Evaluator(g)
    assert ev.distance((0, 0, 0)) == 0.0
    assert ev.distance((3, 0, 0)) == pytest.approx(2.0)

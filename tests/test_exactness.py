"""Every node type's exactness declaration against brute-force nearest-surface distances.

  exact  the true signed distance;
  bound  never more than the true distance (what sphere tracing needs);
  approx no promise (not checked).

The true distance is found without the node's distance formula: each case defines the node's
shape by an inside test written from its definition (union: inside a or b; translate: the
child inside at p - offset; a repetition: inside any of its copies, placed explicitly), samples
that shape's boundary densely (grid edges whose ends differ, bisected) and takes the distance
to the nearest sample. Operations get exact inputs (boxes and spheres, whose distances the
tests here write out and tests/test_primitives.py checks); primitives are checked there, by the
same method with the oracles of tests/oracles.py.

Tolerances. The samples lie on the surface to within H / 2^14 (the bisection), so the sampled
distance is never below the true one by more than that: |d| <= sampled + TOL (TOL = 1e-4, room
for the bisection and the float arithmetic) is necessary for |d| <= true. The sampled distance
exceeds the true one by at most the spacing of the samples, about H: an exact node must give
|d| >= sampled - H. So an overestimate above 1e-4 fails (the issue's were 0.5 m), and an exact
node's underestimate above H. Only points whose sampled distance is less than their distance to
the sampled region's edge are judged, since a nearer surface could lie outside it.

For an operation, *exact* means given exact inputs, outside the shape; inside it only a bound:
the union of overlapping shapes is min(a, b), whose depth is the deeper shape's, not the
union's (docs/nodes.md says so). Needs numpy (tests only).
"""
import math
import random

import pytest

from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.vec import euler_xyz_matrix

from oracles import COMBINERS, PROFILE_SHAPES, SHAPES

np = pytest.importorskip("numpy")

H = 0.03     # sampling grid spacing (m)
TOL = 1e-4   # bisection error and float arithmetic


# --- the true shapes, written from their definitions -------------------------------------------

def box_d(P, c, h):
    q = np.abs(P - np.asarray(c, float)) - np.asarray(h, float)
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(-1), 0.0)


def sphere_d(P, c, r):
    return np.linalg.norm(P - np.asarray(c, float), axis=-1) - r


def smin(a, b, k):
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - h * h * k * 0.25


def rot_z(P, a):
    c, s = math.cos(a), math.sin(a)
    return np.stack([c * P[:, 0] - s * P[:, 1], s * P[:, 0] + c * P[:, 1], P[:, 2]], -1)


BOX_A = dict(center=[0.2, 0.1, 0.0], half_size=[0.5, 0.4, 0.3])
BALL_B = dict(center=[0.4, 0.0, 0.2], radius=0.45)
OFF = dict(center=[0.3, 0.1, 0.05], half_size=[0.35, 0.25, 0.2])   # a box off the origin
BALL = dict(center=[0.3, 0.0, 0.0], radius=0.15)                  # the issue's off-centre sphere
OVER = dict(center=[0.8, 0.3, 0.0], half_size=[0.5, 0.2, 0.2])     # overhangs a 2 m cell
FAR = dict(center=[1.3, 0.2, 0.0], radius=0.3)                    # more than a cell off
BESIDE = dict(center=[0.25, 0.0, 0.0], half_size=[0.1, 0.1, 0.1])  # beside the origin
POLAR_BALL = dict(center=[0.8, 0.15, 0.0], radius=0.15)
SPOKE = dict(center=[0.5, 0.0, 0.0], half_size=[0.5, 0.05, 0.1])   # reaches the Z axis


def a_d(P):
    return box_d(P, BOX_A["center"], BOX_A["half_size"])


def b_d(P):
    return sphere_d(P, BALL_B["center"], BALL_B["radius"])


def off_d(P):
    return box_d(P, OFF["center"], OFF["half_size"])


def shape_d(params):
    if "radius" in params:
        return lambda P: sphere_d(P, params["center"], params["radius"])
    return lambda P: box_d(P, params["center"], params["half_size"])


def copies_inside(child, offsets):
    """Inside any copy of child, translated by each offset: what a lattice repetition means."""
    return lambda P: np.any([child(P - np.asarray(o, float)) < 0.0 for o in offsets], axis=0)


def turns_inside(child, n):
    """Inside any of n copies of child turned about Z: what polar repetition means."""
    return lambda P: np.any([child(rot_z(P, -2.0 * math.pi * k / n)) < 0.0 for k in range(n)], axis=0)


def combine(op, **params):
    g = Graph()
    g.add("a", "box", **BOX_A)
    g.add("b", "sphere", **BALL_B)
    g.output = g.add("n", op, a="a", b="b", **params)
    return g


def domain(op, child=OFF, **params):
    g = Graph()
    g.add("c", "sphere" if "radius" in child else "box", **child)
    g.output = g.add("n", op, shape="c", **params)
    return g


# euler_xyz_matrix is column-major (as GLSL's mat3 takes it): read row by row, it is R^T, and
# the rotated shape is inside where the child is inside at R^T p (P @ R for rows of points).
RT = np.array(euler_xyz_matrix(0.3, -0.4, 0.7)).reshape(3, 3)
PLANE = Graph()
PLANE.output = PLANE.add("n", "plane", normal=[0.3, -0.2, 1.0], offset=0.1)
PLANE_NORMAL = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
# The copies that reach the sampled cubes below, and a row more.
LINE = [(k, 0, 0) for k in range(-3, 3)]
GRID = [(2.0 * i, 1.5 * j, 0) for i in range(-2, 2) for j in range(-2, 3)]
FAR_GRID = [(i, 1.2 * j, 0) for i in range(-4, 2) for j in range(-2, 3)]
ROW = [((i - 0.5) * 2.0, (j - 1.0) * 1.5, 0) for i in range(2) for j in range(3)]

# name -> (node type, graph, inside test, half size of the sampled cube, extra points)
CASES = {
    "union": ("union", combine("union"), lambda P: (a_d(P) < 0) | (b_d(P) < 0), 1.2, ()),
    "subtraction": ("subtraction", combine("subtraction"), lambda P: (a_d(P) < 0) & (b_d(P) >= 0), 1.2, ()),
    "intersection": ("intersection", combine("intersection"), lambda P: (a_d(P) < 0) & (b_d(P) < 0), 1.2, ()),
    # The smooth operations' shapes are defined by their blend formula.
    "smooth_union": ("smooth_union", combine("smooth_union", k=0.3),
                     lambda P: smin(a_d(P), b_d(P), 0.3) < 0, 1.2, ()),
    "smooth_subtraction": ("smooth_subtraction", combine("smooth_subtraction", k=0.3),
                           lambda P: -smin(-a_d(P), b_d(P), 0.3) < 0, 1.2, ()),
    "smooth_intersection": ("smooth_intersection", combine("smooth_intersection", k=0.3),
                            lambda P: -smin(-a_d(P), -b_d(P), 0.3) < 0, 1.2, ()),
    "translate": ("translate", domain("translate", offset=[0.3, -0.2, 0.1]),
                  lambda P: off_d(P - [0.3, -0.2, 0.1]) < 0, 1.2, ()),
    "rotate": ("rotate", domain("rotate", rotation=[0.3, -0.4, 0.7]), lambda P: off_d(P @ RT.T) < 0, 1.2, ()),
    "scale": ("scale", domain("scale", factor=1.7), lambda P: off_d(P / 1.7) < 0, 1.6, ()),
    "transform": ("transform", domain("transform", location=[0.1, 0.2, 0], rotation=[0.3, -0.4, 0.7],
                                      scale=[1.5, 0.7, 1.1]),
                  lambda P: off_d(((P - [0.1, 0.2, 0]) @ RT.T) / [1.5, 0.7, 1.1]) < 0, 1.6, ()),
    "mirror": ("mirror", domain("mirror", axes=[True, False, True]),
               lambda P: off_d(np.stack([np.abs(P[:, 0]), P[:, 1], np.abs(P[:, 2])], -1)) < 0, 1.2, ()),
    "elongate": ("elongate", domain("elongate", amount=[0.3, 0.2, 0.1]),
                 lambda P: off_d(P - np.clip(P, [-0.3, -0.2, -0.1], [0.3, 0.2, 0.1])) < 0, 1.4, ()),
    # A shape that does not contain its origin: the stretched part between is empty.
    "elongate: shape beside its centre": ("elongate", domain("elongate", BESIDE, amount=[0.3, 0.3, 0.3]),
                                          lambda P: shape_d(BESIDE)(P - np.clip(P, -0.3, 0.3)) < 0, 1.2,
                                          [(0, 0, 0), (0.1, 0.05, 0)]),
    # Unsigned: the shape is the whole solid, at distance 0 from the points inside it.
    "unsigned": ("unsigned", domain("unsigned"), lambda P: off_d(P) < 0, 1.2, ()),
    "round": ("round", domain("round", radius=0.15), lambda P: off_d(P) < 0.15, 1.2, ()),
    "onion": ("onion", domain("onion", thickness=0.08), lambda P: np.abs(off_d(P)) < 0.08, 1.2, ()),
    # Repetitions, of shapes off-centre in their cells and overhanging them; the extra points
    # are the issue's, where the own cell alone read 0.64, 0.60 and 0.40.
    "repeat: off-centre sphere": ("repeat", domain("repeat", BALL, period=[1, 0, 0]),
                                  copies_inside(shape_d(BALL), LINE), 1.6, [(1.51, 0, 0), (0.49, 0.1, 0)]),
    "repeat: overhanging box, two axes": ("repeat", domain("repeat", OVER, period=[2, 1.5, 0]),
                                          copies_inside(shape_d(OVER), GRID), 1.6, [(1.1, 0.3, 0)]),
    "repeat_neighbors: overhanging box": ("repeat_neighbors", domain("repeat_neighbors", OVER, period=[2, 1.5, 0]),
                                          copies_inside(shape_d(OVER), GRID), 1.6, [(1.1, 0.3, 0)]),
    # More than half a cell off: the own and the nearest neighbour cell read 0.55 at x = 0.45,
    # inside the copy at 0.3 (a hole where repeat_neighbors used to be safe).
    "repeat_neighbors: sphere a cell away": ("repeat_neighbors", domain("repeat_neighbors", FAR, period=[1, 1.2, 0]),
                                             copies_inside(shape_d(FAR), FAR_GRID), 1.6, [(0.45, 0.2, 0)]),
    "repeat_limited: off-centre sphere": ("repeat_limited",
                                          domain("repeat_limited", BALL, period=[1, 0, 0], count=[3, 1, 1]),
                                          copies_inside(shape_d(BALL), [(-1, 0, 0), (0, 0, 0), (1, 0, 0)]), 1.6,
                                          [(-0.45, 0, 0), (1.5, 0, 0.05), (-1.2, 0, 0)]),
    "repeat_limited: overhanging box": ("repeat_limited",
                                        domain("repeat_limited", OVER, period=[2, 1.5, 0], count=[2, 3, 1]),
                                        copies_inside(shape_d(OVER), ROW), 2.0, ()),
    "polar_repeat: off-centre sphere": ("polar_repeat", domain("polar_repeat", POLAR_BALL, count=6),
                                        turns_inside(shape_d(POLAR_BALL), 6), 1.2, [(-0.7, 0.4, 0)]),
    "polar_repeat: spokes to the axis": ("polar_repeat", domain("polar_repeat", SPOKE, count=8),
                                         turns_inside(shape_d(SPOKE), 8), 1.2, [(0.02, 0.01, 0)]),
    "polar_repeat: many copies": ("polar_repeat", domain("polar_repeat", POLAR_BALL, count=24),
                                  turns_inside(shape_d(POLAR_BALL), 24), 1.2, ()),
    "plane": ("plane", PLANE, lambda P: P @ PLANE_NORMAL < 0.1, 1.0, ()),
}


def surface_samples(inside, half, h=H, iters=14):
    """Points on the boundary of {inside} within the cube [-half, half]^3."""
    axis = np.arange(-half, half + h / 2, h)
    P = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)
    v = inside(P.reshape(-1, 3)).reshape(P.shape[:3])
    out = []
    for ax in range(3):
        lo = tuple(slice(0, -1) if i == ax else slice(None) for i in range(3))
        hi = tuple(slice(1, None) if i == ax else slice(None) for i in range(3))
        cross = v[lo] != v[hi]
        a, b, va = P[lo][cross], P[hi][cross], v[lo][cross]
        for _ in range(iters):
            m = 0.5 * (a + b)
            same = (inside(m) == va)[:, None]
            a, b = np.where(same, m, a), np.where(same, b, m)
        out.append(0.5 * (a + b))
    return np.concatenate(out)


def nearest(points, samples):
    return np.concatenate([np.linalg.norm(points[i:i + 64, None] - samples[None], axis=-1).min(1)
                           for i in range(0, len(points), 64)])


def judged_points(name, inside, half, extra, samples):
    rng = random.Random(name)
    pts = [tuple(rng.uniform(-0.8 * half, 0.8 * half) for _ in range(3)) for _ in range(150)]
    # and near the surface, where a step that overshoots goes through it
    for s in samples[rng.sample(range(len(samples)), min(100, len(samples)))]:
        d = [rng.gauss(0, 1) for _ in range(3)]
        r = rng.uniform(0.0, 0.3) / math.sqrt(sum(x * x for x in d))
        pts.append(tuple(float(s[i] + d[i] * r) for i in range(3)))
    return np.array(pts + [tuple(map(float, p)) for p in extra])


@pytest.mark.parametrize("case", sorted(CASES))
def test_declaration_against_brute_force(case):
    type_name, g, inside, half, extra = CASES[case]
    t = CATALOG[type_name]
    samples = surface_samples(inside, half)
    assert len(samples) > 300
    P = judged_points(case, inside, half, extra, samples)
    true = nearest(P, samples)
    ok = true < half - np.abs(P).max(1)  # the nearest surface is inside the sampled cube
    assert ok.sum() >= 120 and ok[len(P) - len(extra):].all(), (case, ok.sum())
    d = np.array(Evaluator(g).distances([tuple(p) for p in P]))
    solid = inside(P)
    if type_name == "unsigned":  # the solid's own points are at distance 0 from it
        true = np.where(solid, 0.0, true)
    for p, di, ti, inn, judged in zip(P, d, true, solid, ok):
        if not judged:
            continue
        if ti > H and type_name != "unsigned":
            assert (di < 0) == inn, (case, tuple(p), di, ti)
        assert abs(di) <= ti + TOL, f"{case}: {abs(di):.4f} at {tuple(p)}, the surface is {ti:.4f} away"
        if t.exactness == "exact" and (t.role == "primitive" or not inn):
            assert abs(di) >= ti - H, f"{case}: {abs(di):.4f} at {tuple(p)} for an exact {ti:.4f}"


# Checked against brute force or closed forms in their own files: the edge combinators in
# tests/test_operations.py (distances to the surface they make), the 2D profiles, Revolve and
# Profile Transform in tests/test_profiles.py (outlines, the torus, a turned rectangle); the
# mesh grid in tests/test_mesh_grid.py (meshes against the analytic sphere, box and torus).
# Displace in tests/test_fields.py (its bound under random fields, against brute force).
ELSEWHERE = set(COMBINERS) | set(PROFILE_SHAPES) | {"revolve", "profile_transform", "displace", "mesh_grid"}


def test_every_exact_or_bound_declaration_is_checked():
    here = {c[0] for c in CASES.values()} | ELSEWHERE
    for name, t in CATALOG.items():
        if t.exactness == "approx" or t.role == "value":  # value nodes give no distance
            continue
        assert name in here or (t.role == "primitive" and name in SHAPES), name


def explicit(child, offsets, p):
    return min(child(np.array([p]) - np.asarray(o, float))[0] for o in offsets)


@pytest.mark.parametrize("case, point, was", [
    ("repeat: off-centre sphere", (1.51, 0, 0), 0.64),
    ("repeat_limited: off-centre sphere", (-0.45, 0, 0), 0.60),
    ("polar_repeat: off-centre sphere", (-0.7, 0.4, 0), 0.40),
])
def test_the_issues_examples_give_the_nearest_copy(case, point, was):
    """Where the own cell alone (copies="previous") overestimated, the nearest copy's distance."""
    type_name, g, _, _, _ = CASES[case]
    if type_name == "polar_repeat":
        child = shape_d(POLAR_BALL)
        true = min(child(rot_z(np.array([point], float), -2.0 * math.pi * k / 6))[0] for k in range(6))
    else:
        offsets = LINE if type_name == "repeat" else [(-1, 0, 0), (0, 0, 0), (1, 0, 0)]
        true = explicit(shape_d(BALL), offsets, point)
    assert Evaluator(g, copies="previous").distance(point) == pytest.approx(was, abs=0.01)
    for copies in ("lazy", "all"):
        assert Evaluator(g, copies=copies).distance(point) == pytest.approx(true, abs=1e-9)

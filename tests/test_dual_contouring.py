"""Dual contouring (glsl/mesh/dual_contouring.py): the QEF solver, manifold meshes on random
sign patterns, and on the GPU the invariants of the marching-cubes bake plus sharp features.

Tolerances, stated once:
- a box's vertices lie on its faces within 1e-4 of a voxel and its corners are found within 1 %
  of a voxel (the issue's bounds; measured about 2e-6 voxel for both at N = 32 and 64: the
  hermite roots are converged to 1e-6 voxel and the QEF is exact for planes);
- triangle normals of shapes made of axis-aligned boxes within 5 degrees of an axis (the issue's
  bound for sharp edges), for triangles of more than 1e-3 voxel^2 (a sliver of zero area has no
  meaningful normal); the dihedral angles at a box's edges within 5 degrees of 90;
- the sphere's volume and area within 1 % at N = 64, as for marching cubes.
"""
import math
import random

import pytest

from glsl.mesh import bake as mesh_mod
from glsl.mesh import dual_contouring as dc
from glsl.mesh.bake import Grid
from sdf_nodes import Graph
from sdf_nodes.evaluate import Evaluator
from scenes import random_graph
from test_mesh import box_minus_sphere, random_field, sphere

DC = "dual_contouring"


# --- the QEF (pure Python) ----------------------------------------------------------------------

def test_eigh3_diagonalises_a_symmetric_matrix():
    rng = random.Random(3)
    for _ in range(50):
        a00, a01, a02, a11, a12, a22 = (rng.uniform(-2, 2) for _ in range(6))
        A = [[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]]
        lam, vec = dc.eigh3(a00, a01, a02, a11, a12, a22)
        for l, v in zip(lam, vec):
            Av = [sum(A[r][c] * v[c] for c in range(3)) for r in range(3)]
            assert all(abs(Av[r] - l * v[r]) < 1e-9 for r in range(3))
            assert sum(x * x for x in v) == pytest.approx(1.0)


def _planes(normals, offsets, rng, per=4):
    """Points on the planes n . x = d, `per` each, scattered, with their normals."""
    P, N = [], []
    for n, d in zip(normals, offsets):
        for _ in range(per):
            q = [rng.uniform(-1, 1) for _ in range(3)]
            s = sum(n[a] * q[a] for a in range(3)) - d
            P.extend(q[a] - s * n[a] for a in range(3))
            N.extend(n)
    return P, N


def test_qef_finds_a_corner_an_edge_and_a_plane():
    rng = random.Random(1)
    s = 1 / math.sqrt(2)
    # Three planes: their common point, whatever the mass point.
    P, N = _planes([(1, 0, 0), (0, s, s), (0, 0, 1)], [0.3, 0.1, -0.2], rng)
    (x, y, z), _ = dc.solve_qef(P, N)
    assert (x, y, z) == pytest.approx((0.3, 0.1 / s + 0.2, -0.2), abs=1e-9)
    # Two planes: the point of their common line nearest the mass point.
    P, N = _planes([(1, 0, 0), (0, 1, 0)], [0.3, -0.4], rng)
    p, m = dc.solve_qef(P, N)
    assert p == pytest.approx((0.3, -0.4, m[2]), abs=1e-9)
    # One plane: the mass point moved onto it.
    P, N = _planes([(0, 0, 1)], [0.25], rng)
    p, m = dc.solve_qef(P, N)
    assert p == pytest.approx((m[0], m[1], 0.25), abs=1e-9)
    # Nearly parallel normals (a gently curved patch) constrain one direction only: the
    # truncated pseudo-inverse keeps the vertex near the mass point instead of far along it.
    P, N = _planes([(0, 0, 1), (0, math.sin(1e-3), math.cos(1e-3))], [0.0, 0.0], rng)
    p, m = dc.solve_qef(P, N)
    assert math.dist(p, m) < 1.0


# --- topology on random sign patterns (pure Python) ---------------------------------------------

@pytest.mark.parametrize("seed", range(24))
def test_random_fields_give_closed_manifolds(seed):
    """Random signs hit every ambiguous and tunnel configuration of the cells (the ties of the
    even seeds make symmetric cells, whose loops share a mass point)."""
    rng = random.Random(seed)
    n = rng.choice((3, 5, 7))
    grid = Grid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (n, n + 1, n - 1))
    m = mesh_mod.extract_cpu(grid, random_field(rng, ties=seed % 2 == 0), layers=rng.choice((1, 2, 3)), method=DC)
    assert m.triangle_count > 0
    assert m.topology_problems() == []


def test_random_fields_reach_the_split_faces():
    """The one place where the dual of marching cubes is not a manifold (a face whose two
    segments belong to one loop on both sides) occurs in the random fields above, so their
    manifold results cover the split that repairs it."""
    splits = 0
    for seed in range(24):
        rng = random.Random(seed)
        n = rng.choice((3, 5, 7))
        grid = Grid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (n, n + 1, n - 1))
        field = random_field(rng, ties=seed % 2 == 0)
        ex = dc.DualExtractor(grid, mesh_mod.FORCED32)
        for k0 in range(grid.cells[2]):
            samples, cells = mesh_mod.cpu_slab(grid, field, k0, 1)
            ex.add_slab(k0, 1, samples, cells)
        splits += len(ex.splits)
    assert splits > 10


def test_without_the_split_the_dual_is_not_manifold(monkeypatch):
    rng = random.Random(6)
    n = rng.choice((3, 5, 7))
    grid = Grid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (n, n + 1, n - 1))
    field = random_field(rng, ties=True)
    layers = rng.choice((1, 2, 3))
    monkeypatch.setattr(dc.DualExtractor, "_entry", lambda self, key, real=dc.DualExtractor._entry: tuple(
        (recs, ()) for recs, _ in real(self, key)))
    m = mesh_mod.extract_cpu(grid, field, layers=layers, method=DC)
    assert any("more than one triangle" in p for p in m.topology_problems())


def test_slab_thickness_does_not_change_the_mesh():
    rng = random.Random(7)
    field = random_field(rng, ties=False)
    grid = Grid((0.0, 0.0, 0.0), (0.5, 0.5, 0.5), (6, 5, 7))
    a = mesh_mod.extract_cpu(grid, field, layers=1, method=DC)
    b = mesh_mod.extract_cpu(grid, field, layers=7, method=DC)
    assert a.vertices == b.vertices and a.triangles == b.triangles


def test_unknown_method_is_a_one_line_error():
    with pytest.raises(mesh_mod.MeshError, match="method must be one of"):
        mesh_mod.bake(sphere(), 16, method="surface_nets")


# --- on the GPU -----------------------------------------------------------------------------------

def box(center=(0.2, 0.1, 0.0), half=(1.0, 0.6, 0.3)):
    g = Graph()
    g.output = g.add("b", "box", center=list(center), half_size=list(half))
    return g


def box_distance(p, center, half):
    q = [abs(p[a] - center[a]) - half[a] for a in range(3)]
    return math.sqrt(sum(max(x, 0.0) ** 2 for x in q)) + min(max(q), 0.0)


def facade():
    """A block with recessed windows on two facades and a passage: axis-aligned sharp edges,
    convex and concave, every feature at least two voxels wide at N = 64."""
    g = Graph()
    g.add("body", "box", center=[0, 0, 3], half_size=[3, 2, 3])
    g.add("win", "box", half_size=[0.4, 0.3, 0.5])
    g.add("rows", "repeat_limited", shape="win", period=[1.5, 0, 1.6], count=[4, 1, 3])
    g.add("at", "translate", shape="rows", offset=[0, 2, 3.4])
    g.add("both", "mirror", shape="at", axes=[False, True, False])
    g.add("passage", "box", center=[0, 0, 0.7], half_size=[0.8, 2.5, 0.7])
    g.add("cuts", "union", a="both", b="passage")
    g.output = g.add("f", "subtraction", a="body", b="cuts")
    return g.check()


def triangle_normals(m):
    """(area, unit normal) per triangle."""
    v, t = m.vertices, m.triangles
    out = []
    for n in range(0, len(t), 3):
        a, b, c = (v[3 * t[n + q]:3 * t[n + q] + 3] for q in range(3))
        u = [b[i] - a[i] for i in range(3)]
        w = [c[i] - a[i] for i in range(3)]
        x = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        length = math.sqrt(sum(q * q for q in x))
        out.append((0.5 * length, tuple(q / length for q in x) if length else (0.0, 0.0, 0.0)))
    return out


def off_axis(m, degrees=5.0):
    """Triangles of more than 1e-3 voxel^2 whose normal is more than `degrees` from every axis."""
    limit = math.cos(math.radians(degrees))
    floor = 1e-3 * m.grid.voxel ** 2
    return [n for a, n in triangle_normals(m) if a > floor and max(map(abs, n)) < limit]


@pytest.mark.gpu
def test_sphere_is_closed_and_accurate(renderer):
    m = mesh_mod.bake(sphere(), 64, renderer=renderer, method=DC)
    h = m.grid.voxel
    assert m.topology_problems() == []
    r = [math.sqrt(m.vertices[i] ** 2 + m.vertices[i + 1] ** 2 + m.vertices[i + 2] ** 2)
         for i in range(0, len(m.vertices), 3)]
    # A QEF vertex is the mass point moved onto the tangent plane: inside the sphere by about
    # the sagitta of a voxel-wide chord, far below the bound.
    assert max(abs(x - 1.0) for x in r) < 0.05 * h
    assert m.volume() == pytest.approx(4 / 3 * math.pi, rel=0.01)
    assert m.area() == pytest.approx(4 * math.pi, rel=0.01)
    n = m.normals
    cos = [sum(m.vertices[i + a] * n[i + a] for a in range(3)) / r[i // 3] for i in range(0, len(n), 3)]
    assert min(cos) > math.cos(math.radians(1.5))


@pytest.mark.gpu
@pytest.mark.parametrize("N", [32, 64])
def test_box_vertices_lie_on_its_faces_and_its_corners_are_sharp(renderer, N):
    center, half = (0.2, 0.1, 0.0), (1.0, 0.6, 0.3)
    m = mesh_mod.bake(box(center, half), N, renderer=renderer, method=DC, normals="flat")
    h = m.grid.voxel
    assert m.topology_problems() == []
    v = m.vertices
    pts = [v[i:i + 3] for i in range(0, len(v), 3)]
    assert max(abs(box_distance(p, center, half)) for p in pts) < 1e-4 * h
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                corner = (center[0] + sx * half[0], center[1] + sy * half[1], center[2] + sz * half[2])
                assert min(math.dist(p, corner) for p in pts) < 0.01 * h, corner
    assert m.volume() == pytest.approx(8 * half[0] * half[1] * half[2], rel=1e-4)
    # Marching cubes at the same grid cuts the corners off by most of a voxel.
    mc = mesh_mod.bake(box(center, half), N, renderer=renderer, normals="flat")
    w = mc.vertices
    assert min(math.dist(w[i:i + 3], (center[0] + half[0], center[1] + half[1], center[2] + half[2]))
               for i in range(0, len(w), 3)) > 0.3 * h


@pytest.mark.gpu
def test_box_edges_have_right_dihedral_angles(renderer):
    m = mesh_mod.bake(box(), 48, renderer=renderer, method=DC, normals="flat")
    normals = triangle_normals(m)
    t = m.triangles
    faces_of = {}
    for n in range(0, len(t), 3):
        for a, b in ((t[n], t[n + 1]), (t[n + 1], t[n + 2]), (t[n + 2], t[n])):
            faces_of.setdefault((min(a, b), max(a, b)), []).append(n // 3)
    creases = []
    for f, g in faces_of.values():
        cos = sum(x * y for x, y in zip(normals[f][1], normals[g][1]))
        if cos < math.cos(math.radians(30)):
            creases.append(math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
    # A box of 2 x 1.2 x 0.6 at about 24 voxels per unit has hundreds of edge triangles.
    assert len(creases) > 100
    assert max(abs(a - 90.0) for a in creases) < 5.0


@pytest.mark.gpu
def test_sharp_edges_of_a_facade_are_reproduced(renderer):
    g = facade()
    m = mesh_mod.bake(g, 64, renderer=renderer, method=DC, normals="flat")
    assert m.topology_problems() == []
    assert off_axis(m) == []
    # Marching cubes bevels every edge: thousands of triangles at about 45 degrees.
    assert len(off_axis(mesh_mod.bake(g, 64, renderer=renderer, normals="flat"))) > 1000


@pytest.mark.gpu
@pytest.mark.parametrize("make, volume", [
    (box, 8 * 0.18),
    (box_minus_sphere, 8 - 0.5 * 4 / 3 * math.pi * 0.6 ** 3),
])
def test_box_and_boolean_bake_closed(renderer, make, volume):
    g = make()
    m = mesh_mod.bake(g, 64, renderer=renderer, method=DC)
    assert m.topology_problems() == []
    assert m.volume() == pytest.approx(volume, rel=0.002)
    ev = Evaluator(g)
    v = m.vertices
    assert max(abs(ev.distance(v[i:i + 3])) for i in range(0, len(v), 3)) < 0.1 * m.grid.voxel


@pytest.mark.gpu
def test_random_scenes_bake_closed(renderer):
    rng = random.Random(5)
    for _ in range(5):
        g = random_graph(rng, 8)
        m = mesh_mod.bake(g, 32, bounds=((-3, -3, -3), (3, 3, 3)), renderer=renderer, normals="flat", method=DC)
        assert m.topology_problems() == [], g.dumps()


@pytest.mark.gpu
def test_clipped_shape_closes_with_flat_caps(renderer):
    g = Graph()
    g.add("ground", "plane")
    g.add("ball", "sphere", center=[0, 0, 0.3], radius=0.6)
    g.output = g.add("u", "union", a="ground", b="ball")
    m = mesh_mod.bake(g, 40, bounds=((-1, -1, -1), (1, 1, 1)), renderer=renderer, method=DC, normals="flat")
    assert m.topology_problems() == []
    cap = math.pi * 0.3 ** 2 * (3 * 0.6 - 0.3) / 3
    assert m.volume() == pytest.approx(4 + 4 / 3 * math.pi * 0.6 ** 3 - cap, rel=0.01)
    # The caps are flat at the box faces (their hermite planes are the boundary planes): every
    # vertex of the outermost layer of cells sits on its face, where the ground plane meets it
    # at a sharp edge instead of marching cubes' bevel.
    v = m.vertices
    h = m.grid.voxel
    xs = [abs(v[i]) for i in range(0, len(v), 3) if abs(v[i]) > 1 - h]
    assert len(xs) > 40 and all(x > 1 - 0.02 * h for x in xs)


@pytest.mark.gpu
def test_small_slabs_progress_and_cancel(renderer, monkeypatch):
    g = box_minus_sphere()
    whole = mesh_mod.bake(g, 32, renderer=renderer, method=DC)
    monkeypatch.setattr(mesh_mod, "SLAB_TEXELS", 3 * 35 * 35)  # two cell layers per slab
    calls = []
    sliced = mesh_mod.bake(g, 32, renderer=renderer, method=DC, progress=lambda d, t: calls.append((d, t)))
    assert sliced.vertices == whole.vertices and sliced.triangles == whole.triangles
    assert len(calls) > 10 and calls[-1][0] == calls[-1][1] and [d for d, _ in calls] == sorted(d for d, _ in calls)
    asked = []
    cancelled = mesh_mod.bake(g, 32, renderer=renderer, method=DC, cancel=lambda: asked.append(1) or len(asked) > 3)
    assert cancelled.cancelled and len(asked) == 4


# --- colours ---------------------------------------------------------------------------------------

def two_colours():
    g = Graph()
    g.add("block", "box", center=[-0.3, 0, 0], half_size=[0.6, 0.5, 0.4], color=[0.8, 0.1, 0.05])
    g.add("ball", "sphere", center=[0.4, 0.1, 0.1], radius=0.5, color=[0.1, 0.3, 0.9])
    g.output = g.add("u", "union", a="block", b="ball")
    return g.check()


@pytest.mark.gpu
@pytest.mark.parametrize("method", mesh_mod.METHODS)
def test_face_colours_are_the_scene_colour_at_each_face_centre(renderer, method):
    g = two_colours()
    m = mesh_mod.bake(g, 40, renderer=renderer, method=method, normals="flat", colors=True)
    assert m.topology_problems() == []
    assert len(m.face_colors) == 3 * m.triangle_count
    ev = Evaluator(g)
    c = m.centroids()
    seen, wrong = set(), []
    for n in range(m.triangle_count):
        want = ev.material(tuple(c[3 * n:3 * n + 3]))[1]
        got = tuple(m.face_colors[3 * n:3 * n + 3])
        seen.add(tuple(round(x, 3) for x in got))
        if max(abs(a - b) for a, b in zip(got, want)) > 1e-3:
            wrong.append((n, got, want))
    # Both colours and nothing between them: the border is sharp. A centre exactly on the
    # border (both distances equal to float precision) may round to either side on the GPU.
    assert seen == {(0.8, 0.1, 0.05), (0.1, 0.3, 0.9)}
    assert len(wrong) <= 2, wrong[:3]
    # Without colors=True the pass does not run.
    assert mesh_mod.bake(g, 16, renderer=renderer, method=method).face_colors is None


# --- simplification under a tolerance ------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(8))
def test_simplifying_random_meshes_keeps_them_closed_manifolds(seed):
    """Random sign patterns make the most tangled meshes there are (tunnels, pinches a voxel
    wide): simplifying them as far as the checks allow must leave closed 2-manifolds."""
    from glsl.mesh import simplify
    rng = random.Random(seed)
    n = rng.choice((5, 7))
    grid = Grid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (n, n + 1, n - 1))
    method = mesh_mod.METHODS[seed % 2]
    m = mesh_mod.extract_cpu(grid, random_field(rng, ties=False), method=method)
    v, t = simplify.simplify(m.vertices, m.triangles, target=4)
    s = mesh_mod.Mesh(v, t)
    assert s.triangle_count < m.triangle_count / 2
    assert s.topology_problems() == []


@pytest.mark.parametrize("kwargs, words", [
    ({"tolerance": 0}, "tolerance must be a distance above 0"),
    ({"tolerance": "1"}, "tolerance must be a distance above 0"),
    ({"target_triangles": 2}, "target must be a whole number"),
])
def test_bad_simplify_requests_are_one_line_errors(kwargs, words):
    with pytest.raises(mesh_mod.MeshError, match=words):
        mesh_mod.bake(sphere(), 16, **kwargs)


@pytest.mark.gpu
def test_a_box_simplifies_to_its_corners(renderer):
    center, half = (0.2, 0.1, 0.0), (1.0, 0.6, 0.3)
    m = mesh_mod.bake(box(center, half), 48, renderer=renderer, method=DC, normals="flat", tolerance=1e-4)
    assert m.topology_problems() == []
    # Every vertex on a face, the eight corners kept, and few triangles: the faces are flat.
    pts = [m.vertices[i:i + 3] for i in range(0, len(m.vertices), 3)]
    assert max(abs(box_distance(p, center, half)) for p in pts) < 1e-4 * m.grid.voxel
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                corner = (center[0] + sx * half[0], center[1] + sy * half[1], center[2] + sz * half[2])
                assert min(math.dist(p, corner) for p in pts) < 0.01 * m.grid.voxel
    assert m.timings["triangles_before_simplify"] > 5000 and m.triangle_count < 200
    assert m.volume() == pytest.approx(8 * half[0] * half[1] * half[2], rel=1e-4)


@pytest.mark.gpu
def test_simplified_facade_keeps_its_sharp_edges_with_a_fifth_of_the_triangles(renderer):
    g = facade()
    mc = mesh_mod.bake(g, 64, renderer=renderer, normals="flat")
    m = mesh_mod.bake(g, 64, renderer=renderer, method=DC, normals="flat", tolerance=0.05 * mc.grid.voxel)
    assert m.topology_problems() == []
    assert m.triangle_count <= mc.triangle_count / 5
    assert off_axis(m) == []


@pytest.mark.gpu
def test_simplified_sphere_stays_within_tolerance(renderer):
    m0 = mesh_mod.bake(sphere(), 64, renderer=renderer, method=DC)
    tol = 0.1 * m0.grid.voxel
    m = mesh_mod.bake(sphere(), 64, renderer=renderer, method=DC, tolerance=tol)
    assert m.topology_problems() == []
    assert m.triangle_count < 0.7 * m0.triangle_count  # a curved shape keeps most of them
    r = [math.sqrt(sum(m.vertices[i + a] ** 2 for a in range(3))) for i in range(0, len(m.vertices), 3)]
    assert max(abs(x - 1.0) for x in r) < 0.05 * m0.grid.voxel  # surviving vertices are input ones
    # The triangles between them: within the tolerance of the planes they replace, which on a
    # sphere bounds the chord's sagitta.
    c = m.centroids()
    assert max(abs(1.0 - math.sqrt(sum(c[i + a] ** 2 for a in range(3)))) for i in range(0, len(c), 3)) < 2 * tol
    assert m.volume() == pytest.approx(4 / 3 * math.pi, rel=0.01)
    assert len(m.normals) == 3 * m.vertex_count
    # A target alone: about that many triangles, still closed.
    t = mesh_mod.bake(sphere(), 32, renderer=renderer, method=DC, target_triangles=500, normals="flat")
    assert t.topology_problems() == [] and t.triangle_count <= 500


@pytest.mark.gpu
@pytest.mark.parametrize("binary", [True, False])
def test_face_colours_travel_in_ply(renderer, tmp_path, binary):
    from glsl.mesh import files as mesh_io
    m = mesh_mod.bake(two_colours(), 24, renderer=renderer, method=DC, colors=True, normals="flat")
    path = tmp_path / "c.ply"
    mesh_io.write_mesh(path, m, binary=binary)
    back = mesh_io.read_mesh(path)
    assert back.vertices == m.vertices and back.triangles == m.triangles
    # 8-bit sRGB in the file: within half a step of 255 in sRGB, which near 0.9 linear is 0.0043.
    assert max(abs(a - b) for a, b in zip(back.face_colors, m.face_colors)) < 0.005
    plain = mesh_mod.bake(two_colours(), 16, renderer=renderer, method=DC, normals="flat")
    mesh_io.write_mesh(tmp_path / "p.ply", plain)
    assert mesh_io.read_mesh(tmp_path / "p.ply").face_colors is None

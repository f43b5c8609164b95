"""Independent checks of baked meshes with two mesh libraries from the test environment
(requirements.txt): trimesh (every edge shared by exactly two faces, winding consistent, a
positive volume) and manifold3d (its own manifold validation, which refuses a mesh whose edges or
vertices are not 2-manifold). Our topology_problems() is the first line of checks; these agree
with it from code we did not write. numpy is for these libraries only (tests may use it)."""
import math
import random

import pytest

from glsl.mesh import bake as mesh_mod
from scenes import random_graph
from test_dual_contouring import box, facade, two_colours
from test_mesh import box_minus_sphere, sphere

np = pytest.importorskip("numpy")
trimesh = pytest.importorskip("trimesh")
manifold3d = pytest.importorskip("manifold3d")

def check(m):
    v = np.array(m.vertices, dtype=np.float32).reshape(-1, 3)  # writable copies: nanobind wants them
    t = np.array(m.triangles, dtype=np.int64).reshape(-1, 3)
    tm = trimesh.Trimesh(vertices=v.astype(np.float64), faces=t, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.is_volume
    assert tm.volume == pytest.approx(m.volume(), rel=1e-4)
    man = manifold3d.Manifold(manifold3d.Mesh(vert_properties=v,
                                              tri_verts=t.astype(np.uint32)))
    assert man.status() == manifold3d.Error.NoError
    assert man.num_tri() == m.triangle_count
    return tm, man


BAKES = [
    ("sphere mc", lambda r: mesh_mod.bake(sphere(), 48, renderer=r)),
    ("sphere dc", lambda r: mesh_mod.bake(sphere(), 48, renderer=r, method="dual_contouring")),
    ("box dc", lambda r: mesh_mod.bake(box(), 32, renderer=r, method="dual_contouring", normals="flat")),
    ("box-sphere dc", lambda r: mesh_mod.bake(box_minus_sphere(), 48, renderer=r, method="dual_contouring")),
    ("facade dc simplified", lambda r: mesh_mod.bake(facade(), 48, renderer=r, method="dual_contouring",
                                                     normals="flat", tolerance=0.01)),
    ("two colours dc", lambda r: mesh_mod.bake(two_colours(), 32, renderer=r, method="dual_contouring",
                                               colors=True)),
    ("clipped dc", lambda r: mesh_mod.bake(clipped(), 32, bounds=((-1, -1, -1), (1, 1, 1)), renderer=r,
                                           method="dual_contouring", normals="flat")),
]


def clipped():
    from sdf_nodes import Graph
    g = Graph()
    g.add("ground", "plane")
    g.add("ball", "sphere", center=[0, 0, 0.3], radius=0.6)
    g.output = g.add("u", "union", a="ground", b="ball")
    return g


@pytest.mark.gpu
@pytest.mark.parametrize("name, make", BAKES, ids=[b[0] for b in BAKES])
def test_libraries_agree_the_bakes_are_closed_manifolds(renderer, name, make):
    m = make(renderer)
    tm, man = check(m)
    if name.startswith("sphere"):
        assert man.genus() == 0 and tm.volume == pytest.approx(4 / 3 * math.pi, rel=0.01)


@pytest.mark.gpu
def test_libraries_agree_on_random_scenes(renderer):
    rng = random.Random(5)
    for n in range(4):
        g = random_graph(rng, 8)
        for method in mesh_mod.METHODS:
            m = mesh_mod.bake(g, 24, bounds=((-3, -3, -3), (3, 3, 3)), renderer=renderer, normals="flat",
                              method=method, tolerance=0.02 if n % 2 else None)
            if m.triangle_count:
                check(m)


def test_the_checks_refuse_a_flipped_triangle():
    from array import array
    m = mesh_mod.Mesh(array("f", [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]), array("i", [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 3, 2]))
    with pytest.raises(AssertionError):
        check(m)

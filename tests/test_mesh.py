"""Bake to mesh: the marching-cubes table, the extractor, the GPU passes, files and the CLI.

Tolerances, stated once:
- a vertex lies within half a voxel of the surface (the issue's bound); marching cubes does far
  better on smooth shapes (linear interpolation along an edge), which the sphere test shows with
  a tighter 0.05 voxel;
- at N = 64 a unit sphere spans about 60 voxels, and its mesh's volume and area are within 1% of
  4/3 pi and 4 pi (measured: 0.07% and 0.04%; inscribed chords make both slightly small);
- GPU samples agree with the CPU evaluator to 2e-4 m + 1e-4 relative, as in test_renderer;
- smooth normals of the sphere at N = 64 point along the radius within 1.5 degrees.
"""
import json
import math
import random

import pytest

from glsl.mesh import marching_cubes as mc
from glsl.mesh import bake as mesh_mod
from glsl.mesh import files as mesh_io
from glsl.mesh.bake import Grid, Mesh, MeshError
from scenes import random_graph
from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator
from array import array

ABS_TOL, REL_TOL = 2e-4, 1e-4


def sphere(radius=1.0, center=(0.0, 0.0, 0.0)):
    g = Graph()
    g.output = g.add("s", "sphere", center=list(center), radius=radius)
    return g


def box_minus_sphere():
    g = Graph()
    g.add("box", "box", half_size=[1, 1, 1])
    g.add("ball", "sphere", center=[0, 0, 1], radius=0.6)
    g.output = g.add("cut", "subtraction", a="box", b="ball")
    return g


# --- the table (pure Python) --------------------------------------------------------------------

def test_every_key_triangulates_each_crossing_once():
    keys = list(mc.all_keys())
    assert len(keys) == 654  # 254 cases, times the subsets of their ambiguous faces
    for key in keys:
        loops = mc.polygons(key)
        crossed = [e for e, (a, b, _) in enumerate(mc.EDGES) if ((key >> a) & 1) != ((key >> b) & 1)]
        assert sorted(e for loop in loops for e in loop) == crossed, key
        edges, tris, centres = mc.cell(key)
        assert tris and all(0 <= i < len(edges) + len(centres) for t in tris for i in t)


def _face_segments(key, f):
    """The directed segments a cell draws on face f, as pairs of edges named by their corners
    with the face's axis bit cleared (so a cell and its neighbour name them alike)."""
    axis = f // 2
    on_face = set(e for e in range(12) if f in mc.EDGE_FACES[e])
    def name(e):
        return frozenset(c & ~(1 << axis) for c in mc.EDGES[e][:2])
    segs = set()
    for loop in mc.polygons(key):
        for i in range(len(loop)):
            a, b = loop[i], loop[(i + 1) % len(loop)]
            if a in on_face and b in on_face and f in set(mc.EDGE_FACES[a]) & set(mc.EDGE_FACES[b]):
                segs.add((name(a), name(b)))
    return segs


def test_cells_sharing_a_face_draw_its_segments_in_opposite_directions():
    """What a cell draws on a face depends only on that face (its corner signs and its decider
    bit), and the neighbour across it draws the same segments reversed: no cracks, and every
    directed edge used once."""
    drawn = {}
    for key in mc.all_keys():
        case, faces = key & 255, key >> 8
        for f in range(6):
            axis, side = divmod(f, 2)
            corners = sorted(c & ~(1 << axis) for c in mc.FACES[f])
            signature = (axis, tuple((case >> (c | (side << axis))) & 1 for c in corners), (faces >> f) & 1)
            segs = _face_segments(key, f)
            if side == 0:
                segs = {(b, a) for a, b in segs}
            assert drawn.setdefault(signature, segs) == segs, (key, f)


def random_field(rng, ties):
    values = {}

    def value(i, j, k):
        if (i, j, k) not in values:
            values[(i, j, k)] = rng.choice((-1.0, 1.0, -0.5, 0.5)) if ties else rng.uniform(-1.0, 1.0)
        return values[(i, j, k)]
    return value


@pytest.mark.parametrize("seed", range(12))
def test_random_fields_give_closed_manifolds(seed):
    """Random signs hit every ambiguous configuration; values drawn from four levels make the
    asymptotic decider's two products tie exactly, which both neighbours must break alike."""
    rng = random.Random(seed)
    n = rng.choice((3, 5, 7))
    grid = Grid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (n, n + 1, n - 1))
    m = mesh_mod.extract_cpu(grid, random_field(rng, ties=seed % 2 == 0), layers=rng.choice((1, 2, 3)))
    assert m.triangle_count > 0
    assert m.topology_problems() == []


def test_slab_thickness_does_not_change_the_mesh():
    rng = random.Random(7)
    field = random_field(rng, ties=False)
    grid = Grid((0.0, 0.0, 0.0), (0.5, 0.5, 0.5), (6, 5, 7))
    a = mesh_mod.extract_cpu(grid, field, layers=1)
    b = mesh_mod.extract_cpu(grid, field, layers=7)
    assert a.vertices == b.vertices and a.triangles == b.triangles


# --- the topology checker itself ---------------------------------------------------------------

TETRA_V = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
TETRA_T = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]


def test_checker_accepts_a_tetrahedron_and_measures_it():
    m = Mesh(array("f", TETRA_V), array("i", TETRA_T))
    assert m.topology_problems() == []
    assert m.volume() == pytest.approx(1 / 6)
    assert m.area() == pytest.approx(1.5 + math.sqrt(3) / 2)


@pytest.mark.parametrize("change, words", [
    (lambda v, t: (v, t[:9]), "no opposite"),                        # a face missing: open
    (lambda v, t: (v, t[:9] + [1, 3, 2]), "no opposite"),            # a face flipped
    (lambda v, t: (v, t + t[:3]), "more than one triangle"),         # a face twice
    (lambda v, t: (v + [1, 1, 1], t), "no triangle"),                # a stray vertex
    (lambda v, t: (v + TETRA_V[3:6], t[:3] + [0, 1, 3]  # vertex 4 sits where vertex 1 does
                   + [0, 3, 2] + [4, 2, 3] + [1, 4, 3][:0] + [1, 2, 4] + [1, 4, 3][:0]), "position"),
    (lambda v, t: (v + [2, 2, 2, 3, 2, 2, 2, 3, 2],            # two tetrahedra sharing vertex 3
                   t + [3, 5, 4, 3, 4, 6, 3, 6, 5, 4, 5, 6]), "more than one fan"),
])
def test_checker_finds_what_breaks_a_manifold(change, words):
    v, t = change(list(TETRA_V), list(TETRA_T))
    problems = Mesh(array("f", v), array("i", t)).topology_problems()
    assert any(words in p for p in problems), problems


# --- grids ---------------------------------------------------------------------------------------

def test_grid_pads_the_shape_bounds_and_keeps_voxels_cubic():
    g = Graph()
    g.output = g.add("b", "box", half_size=[2, 1, 0.5])
    grid = mesh_mod.grid_for(g, 64)
    assert grid.cells[0] == 64 and grid.cells[1] == pytest.approx(64 * (2 + 0.28) / (4 + 0.28), abs=2)
    for a, half in enumerate((2, 1, 0.5)):
        pad = -half - grid.origin[a]
        assert 2 * grid.step[a] < pad < 3 * grid.step[a]
        assert grid.step[a] == pytest.approx(grid.step[0], rel=0.05)
        # The box's faces fall between grid planes, not on one.
        frac = (pad / grid.step[a]) % 1.0
        assert 0.1 < frac < 0.9


@pytest.mark.parametrize("kwargs, words", [
    ({"resolution": 4}, "between 8 and 2048"),
    ({"resolution": 4096}, "between 8 and 2048"),
    ({"resolution": 32.5}, "whole number"),
    ({"resolution": 32, "bounds": ((0, 0, 0), (1, 0, 1))}, "y1 > y0"),
    ({"resolution": 32, "bounds": ((0, 0, 0), (1, float("inf"), 1))}, "finite"),
])
def test_bad_grid_requests_are_one_line_errors(kwargs, words):
    with pytest.raises(MeshError, match=words) as e:
        mesh_mod.grid_for(sphere(), **kwargs)
    assert "\n" not in str(e.value)


def test_unbounded_shape_needs_bounds():
    g = Graph()
    g.output = g.add("p", "plane")
    with pytest.raises(MeshError, match="unbounded"):
        mesh_mod.grid_for(g, 32)
    grid = mesh_mod.grid_for(g, 32, ((-1, -1, -1), (1, 1, 0.5)))
    assert grid.cells == (32, 32, 24) and grid.origin == (-1, -1, -1) and grid.hi == pytest.approx((1, 1, 0.5))


# --- files (pure Python) -------------------------------------------------------------------------

@pytest.fixture
def small_mesh():
    rng = random.Random(3)
    m = mesh_mod.extract_cpu(Grid((0.0, 0.0, 0.0), (0.25, 0.25, 0.25), (4, 4, 4)), random_field(rng, False))
    m.normals = array("f", [0.0, 0.0, 1.0] * m.vertex_count)
    return m


@pytest.mark.parametrize("name, binary", [("m.obj", True), ("m.ply", True), ("m.ply", False)])
@pytest.mark.parametrize("with_normals", [True, False])
def test_mesh_files_read_back(small_mesh, tmp_path, name, binary, with_normals):
    if not with_normals:
        small_mesh.normals = None
    path = tmp_path / name
    mesh_io.write_mesh(path, small_mesh, binary=binary)
    back = mesh_io.read_mesh(path)
    assert back.vertices == small_mesh.vertices  # float32 written exactly (%.9g or raw bytes)
    assert back.triangles == small_mesh.triangles
    assert (back.normals is None) == (not with_normals)
    if with_normals:
        assert back.normals == small_mesh.normals
    head = path.read_bytes()[:120]
    if name.endswith(".ply"):
        assert head.startswith(b"ply\nformat " + (b"binary_little_endian" if binary else b"ascii"))
        assert f"element vertex {small_mesh.vertex_count}".encode() in path.read_bytes()[:400]


def test_mesh_file_errors_are_one_line(tmp_path, small_mesh):
    with pytest.raises(mesh_io.MeshFileError, match="cannot write"):
        mesh_io.write_mesh(tmp_path / "no" / "m.obj", small_mesh)
    with pytest.raises(mesh_io.MeshFileError, match=".obj or .ply"):
        mesh_io.write_mesh(tmp_path / "m.stl", small_mesh)
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
                                       b"property float x\nproperty float y\nproperty float z\nend_header\n\x00")
    with pytest.raises(mesh_io.MeshFileError, match="does not match"):
        mesh_io.read_mesh(tmp_path / "bad.ply")
    (tmp_path / "bad.obj").write_text("v 0 0 zero\n")
    with pytest.raises(mesh_io.MeshFileError, match="line 1"):
        mesh_io.read_mesh(tmp_path / "bad.obj")


@pytest.mark.parametrize("name, with_scene", [("mesh/sample.glsl", True), ("mesh/classify.glsl", False),
                                              ("mesh/normals.glsl", True), ("mesh/hermite.glsl", True)])
def test_bake_shaders_validate(tmp_path, name, with_scene):
    """The bake passes are GLSL 330 core as written (checked without a GPU)."""
    from conftest import validate_glsl
    from glsl.scene import codegen, library
    scene = codegen.generate(box_minus_sphere(), params="block", material=False).source if with_scene else ""
    ok, log = validate_glsl("\n".join(["#version 330 core", scene, library.read(name)]), "frag", tmp_path)
    assert ok, log


# --- on the GPU ----------------------------------------------------------------------------------

def close(gpu, cpu):
    return abs(gpu - cpu) <= ABS_TOL + REL_TOL * abs(cpu)


def vertex_distances(m, graph):
    ev = Evaluator(graph)
    v = m.vertices
    return [ev.distance((v[i], v[i + 1], v[i + 2])) for i in range(0, len(v), 3)]


@pytest.mark.gpu
def test_sphere_is_closed_accurate_and_smooth(renderer):
    m = mesh_mod.bake(sphere(), 64, renderer=renderer)
    h = m.grid.voxel
    assert m.topology_problems() == []
    r = [math.sqrt(m.vertices[i] ** 2 + m.vertices[i + 1] ** 2 + m.vertices[i + 2] ** 2)
         for i in range(0, len(m.vertices), 3)]
    assert max(abs(x - 1.0) for x in r) < 0.5 * h  # the bound
    assert max(abs(x - 1.0) for x in r) < 0.05 * h  # what linear interpolation gives
    assert m.volume() == pytest.approx(4 / 3 * math.pi, rel=0.01)
    assert m.area() == pytest.approx(4 * math.pi, rel=0.01)
    n = m.normals
    cos = [sum(m.vertices[i + a] * n[i + a] for a in range(3)) / r[i // 3] for i in range(0, len(n), 3)]
    # Unit normals along the radius, within 1.5 degrees: the gradient is taken over a whole
    # voxel (mesh.NORMAL_STEP), which bends it by about 1 degree at 30 voxels of radius.
    assert min(cos) > math.cos(math.radians(1.5))
    coarse = mesh_mod.bake(sphere(), 16, renderer=renderer, normals="flat")
    assert coarse.normals is None
    assert abs(coarse.volume() - 4 / 3 * math.pi) > abs(m.volume() - 4 / 3 * math.pi)  # converges


@pytest.mark.gpu
@pytest.mark.parametrize("make, volume", [
    (lambda: Graph.from_dict({"format": "sdf-scene", "version": 1, "output": "b",
                              "nodes": {"b": {"type": "box", "params": {"half_size": [1.0, 0.6, 0.3],
                                                                          "center": [0.2, 0.1, 0.0]}}}}),
     8 * 0.18),
    (box_minus_sphere, 8 - 0.5 * 4 / 3 * math.pi * 0.6 ** 3),
])
def test_box_and_boolean_bake_closed(renderer, make, volume):
    g = make()
    m = mesh_mod.bake(g, 64, renderer=renderer)
    assert m.topology_problems() == []
    assert m.volume() == pytest.approx(volume, rel=0.01)
    assert max(abs(d) for d in vertex_distances(m, g)) < 0.5 * m.grid.voxel


# Without heightfields: the bake's samples of some (one with max_steps 2, min_step 0.85 and a
# 0.11-wide grid) differ from the CPU evaluator's by up to 0.2, on main as here; that is for the
# heightfield's own tests, not for this random mix (issue 23's report). Without mesh grids: a
# mesh grid needs its file (tests/test_mesh_grid.py bakes one).
NO_HEIGHTFIELD = [n for n in CATALOG if n not in ("heightfield", "mesh_grid")]


@pytest.mark.gpu
def test_gpu_samples_match_the_cpu_evaluator(renderer):
    rng = random.Random(11)
    for n in range(4):
        g = random_graph(rng, 8, types=NO_HEIGHTFIELD) if n else box_minus_sphere()
        grid = mesh_mod.grid_for(g, 24, ((-2.5, -2.0, -1.5), (2.5, 2.0, 2.0)))
        samples, cells = mesh_mod.sample_grid(renderer, g, grid, k0=3, layers=5)
        ev = Evaluator(g)
        nx, ny, _ = grid.cells
        bad = []
        for _ in range(300):
            i, j, l = rng.randint(0, nx), rng.randint(0, ny), rng.randint(0, 5)
            cpu = ev.distance(grid.point(i, j, 3 + l))
            if grid.is_boundary(i, j, 3 + l) and not cpu > 0.0:
                cpu = mesh_mod.FORCED
            gpu = samples[(l * (ny + 1) + j) * (nx + 1) + i]
            if not close(gpu, cpu):
                bad.append(((i, j, 3 + l), gpu, cpu))
        # As in test_renderer: a point on a repetition cell boundary may round to the other cell.
        assert len(bad) <= 1, (g.dumps(), bad[:3])
        # The GPU's cell keys are the Python classify() of the GPU's own samples, bit for bit.
        px, plane = nx + 1, (nx + 1) * (ny + 1)
        for l in range(5):
            for j in range(ny):
                for i in range(nx):
                    base = l * plane + j * px + i
                    key = mc.classify([samples[base + x + y * px + z * plane] for x, y, z in mc.CORNERS])
                    c = 2 * ((l * ny + j) * nx + i)
                    assert (cells[c], cells[c + 1]) == (key & 255, key >> 8), (i, j, l)


@pytest.mark.gpu
def test_random_scenes_bake_closed(renderer):
    rng = random.Random(5)
    for _ in range(5):
        g = random_graph(rng, 8)
        m = mesh_mod.bake(g, 32, bounds=((-3, -3, -3), (3, 3, 3)), renderer=renderer, normals="flat")
        assert m.topology_problems() == [], g.dumps()


@pytest.mark.gpu
def test_clipped_shape_closes_with_flat_caps(renderer):
    g = Graph()
    g.add("ground", "plane")
    g.add("ball", "sphere", center=[0, 0, 0.3], radius=0.6)
    g.output = g.add("u", "union", a="ground", b="ball")
    m = mesh_mod.bake(g, 40, bounds=((-1, -1, -1), (1, 1, 1)), renderer=renderer)
    assert m.topology_problems() == []
    h = m.grid.voxel
    # Volume: the 2 x 2 x 1 block under the plane plus the ball above it (a sphere minus the cap
    # below z = 0), clipped 0.01 voxel inside the box faces.
    cap = math.pi * 0.3 ** 2 * (3 * 0.6 - 0.3) / 3
    assert m.volume() == pytest.approx(4 + 4 / 3 * math.pi * 0.6 ** 3 - cap, rel=0.02)
    on_cap = 0
    for i in range(0, len(m.vertices), 3):
        x = m.vertices[i]
        if abs(x) > 1 - 0.05 * h and abs(m.vertices[i + 2]) < 0.9:  # inside a side cap
            on_cap += 1
            assert m.normals[i:i + 3] == array("f", [math.copysign(1.0, x), 0.0, 0.0])
    assert on_cap > 0


@pytest.mark.gpu
def test_small_slabs_progress_and_cancel(renderer, monkeypatch):
    g = box_minus_sphere()
    whole = mesh_mod.bake(g, 32, renderer=renderer)
    monkeypatch.setattr(mesh_mod, "SLAB_TEXELS", 3 * 35 * 35)  # two cell layers per slab
    calls = []
    sliced = mesh_mod.bake(g, 32, renderer=renderer, progress=lambda d, t: calls.append((d, t)))
    assert sliced.vertices == whole.vertices and sliced.triangles == whole.triangles
    assert len(calls) > 10 and calls[-1][0] == calls[-1][1] and [d for d, _ in calls] == sorted(d for d, _ in calls)
    asked = []
    cancelled = mesh_mod.bake(g, 32, renderer=renderer, cancel=lambda: asked.append(1) or len(asked) > 3)
    assert cancelled.cancelled and len(asked) == 4


@pytest.mark.gpu
def test_box_outside_the_shape_gives_an_empty_mesh_and_a_warning(renderer):
    m = mesh_mod.bake(sphere(), 16, bounds=((5, 5, 5), (6, 6, 6)), renderer=renderer)
    assert m.triangle_count == 0 and m.vertex_count == 0 and "empty" in m.warnings[0]


@pytest.mark.gpu
def test_bench_bake_reports_counts(renderer):
    from bench import mesh_bake as mesh_bench
    b = mesh_bench.bench_bake(mesh_bench.building(), 48, renderer=renderer)
    assert b["triangles"] > 0 and b["vertices"] > 0 and b["seconds"] > 0


# --- the command line ----------------------------------------------------------------------------

@pytest.mark.gpu
def test_cli_bakes_obj_and_ply(tmp_path, run_cli):
    scene = tmp_path / "scene.json"
    box_minus_sphere().save(scene)
    for name, extra in (("out.obj", []), ("out.ply", ["--normals", "flat", "--ascii"])):
        r = run_cli("glsl", "mesh", str(scene), "-o", str(tmp_path / name), "--resolution", "24", *extra)
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith(f"wrote {tmp_path / name}")
        m = mesh_io.read_mesh(tmp_path / name)
        assert m.triangle_count > 0 and m.topology_problems() == []
        assert (m.normals is None) == (name == "out.ply")


@pytest.mark.gpu
def test_cli_bounds_clip(tmp_path, run_cli):
    scene = tmp_path / "scene.json"
    g = Graph()
    g.output = g.add("p", "plane")
    g.save(scene)
    r = run_cli("glsl", "mesh", str(scene), "-o", str(tmp_path / "p.ply"), "--resolution", "32",
                "--bounds", "-1", "-1", "-1", "1", "1", "0.5")
    assert r.returncode == 0, r.stderr
    m = mesh_io.read_mesh(tmp_path / "p.ply")
    # The 2 x 2 x 1 block under the plane. Marching cubes bevels its 12 edges (20 m in all) by
    # a voxel, h^2 / 2 of section each: 1% here (4% at N = 16).
    h = 2 / 32
    assert m.volume() == pytest.approx(4.0 - 20 * h * h / 2, rel=0.005) and m.topology_problems() == []


@pytest.mark.gpu
def test_cli_dual_contouring_keeps_the_block_sharp_with_colours(tmp_path, run_cli):
    """--method dual-contouring: the block under the plane keeps its edges (within 0.1 % of its
    volume, where marching cubes' bevels take 1 % at this grid, test above); --colors writes PLY
    face colours; --tolerance simplifies the flat faces away."""
    scene = tmp_path / "scene.json"
    g = Graph()
    g.output = g.add("p", "plane", color=[0.2, 0.4, 0.8])
    g.save(scene)
    common = ["--resolution", "32", "--bounds", "-1", "-1", "-1", "1", "1", "0.5", "--method", "dual-contouring"]
    r = run_cli("glsl", "mesh", str(scene), "-o", str(tmp_path / "dc.ply"), *common, "--colors")
    assert r.returncode == 0, r.stderr
    m = mesh_io.read_mesh(tmp_path / "dc.ply")
    assert m.volume() == pytest.approx(4.0, rel=1e-3) and m.topology_problems() == []
    assert m.face_colors is not None and len(m.face_colors) == 3 * m.triangle_count
    assert {tuple(round(c, 2) for c in m.face_colors[i:i + 3]) for i in range(0, len(m.face_colors), 3)} == {(0.2, 0.4, 0.8)}
    r = run_cli("glsl", "mesh", str(scene), "-o", str(tmp_path / "s.ply"), *common, "--tolerance", "0.001")
    assert r.returncode == 0, r.stderr
    s = mesh_io.read_mesh(tmp_path / "s.ply")
    assert s.triangle_count < m.triangle_count / 20 and s.volume() == pytest.approx(4.0, rel=1e-3)


@pytest.mark.parametrize("args, words", [
    (["-o", "{tmp}/x.stl"], "must be a .obj or .ply"),
    (["-o", "{tmp}/x.obj", "--tolerance", "-1"], "tolerance must be a distance above 0"),
    (["-o", "{tmp}/x.obj", "--resolution", "abc"], "whole number"),
    (["-o", "{tmp}/x.obj", "--resolution", "3"], "between 8 and 2048"),
    (["-o", "{tmp}/x.obj", "--bounds", "0", "0", "0", "1", "1"], "expected 6 arguments"),
    (["-o", "{tmp}/x.obj", "--bounds", "0", "0", "0", "1", "-1", "1"], "y1 > y0"),
    (["-o", "{tmp}/x.obj", "--bounds", "0", "0", "0", "1", "nan", "1"], "finite"),
    (["-o", "{tmp}/missing/x.obj"], "cannot write"),
    ([], "required: -o/--output"),
    (["-o", "{tmp}/x.obj", "--unbounded"], "unbounded"),
])
def test_cli_errors_are_one_line(tmp_path, run_cli, args, words):
    scene = tmp_path / "scene.json"
    g = Graph()
    if "--unbounded" in args:
        args = [a for a in args if a != "--unbounded"]
        g.output = g.add("p", "plane")
    else:
        g.output = g.add("s", "sphere")
    g.save(scene)
    r = run_cli("glsl", "mesh", str(scene), *[a.format(tmp=tmp_path) for a in args])
    assert r.returncode != 0
    assert words in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr


def test_cli_bad_scene_is_one_line(tmp_path, run_cli):
    (tmp_path / "s.json").write_text(json.dumps({"format": "sdf-scene", "version": 1, "nodes": {}}))
    r = run_cli("glsl", "mesh", str(tmp_path / "s.json"), "-o", str(tmp_path / "x.obj"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "no output node" in r.stderr

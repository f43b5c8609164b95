"""The heightfield node: images and function grids, the bound, the traversal methods against
analytic surfaces and against each other, cone maps against brute force, errors, the CLI.

Tolerances come from the grid: bilinear interpolation of a smooth surface f over spacings
dx, dy is off by at most (dx² + dy²)/8 · max|f''| (the interpolation remainder), a tilted
plane is reproduced exactly, and a 16-bit image quantises a value by at most 0.5/65535.
"""
import math
import os
import random
import re

import pytest

from glsl.render import camera as camera_mod
from glsl.scene import codegen
from glsl.heightfield import textures as hfm
from bench import heightfield_methods as bench_mod
from sdf_nodes import Graph, SceneError
from sdf_nodes import height_grid
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.errors import HeightfieldError
from sdf_nodes.height_grid import HeightGrid, function_values

OpenImageIO = pytest.importorskip("OpenImageIO")

SIZE = 4.0          # extent of the synthetic heightfields (m)
HEIGHT = 1.0        # world height of a value of 1
N = 65              # grid points per side: spacing SIZE / 64
SPACING = SIZE / (N - 1)
SIGMA = 0.6         # the Gaussian bump's width (m)
QUANT16 = HEIGHT * 0.5 / 65535


def plane_value(x, y):
    """A tilted plane in [0.1, 0.9]: bilinear interpolation reproduces it exactly."""
    return 0.1 + 0.5 * (x / SIZE + 0.5) + 0.3 * (y / SIZE + 0.5)


def bump_value(x, y):
    return 0.05 + 0.9 * math.exp(-(x * x + y * y) / (2 * SIGMA * SIGMA))


# |f''| of the bump is at most 0.9/σ² (on its axis); the interpolation remainder bounds the gap
# between the bilinear surface and the analytic one.
BUMP_TOL = HEIGHT * 2 * SPACING ** 2 / 8 * 0.9 / SIGMA ** 2 + QUANT16


def write_image(path, f, n=N, size=SIZE, fmt="uint16", channels=1, fill=None, rows=None):
    """An n x rows (default n x n) image of f at the grid points, written top row first (file
    order): file row 0 is the +Y edge. `fill` gives other channels' values (index -> value)."""
    from array import array
    rows = rows or n
    data = []
    for r in range(rows):
        y = size / 2 - r * size / max(rows - 1, 1)
        for c in range(n):
            x = -size / 2 + c * size / max(n - 1, 1)
            v = f(x, y)
            data.extend((fill or {}).get(k, v) for k in range(channels))
    buf = OpenImageIO.ImageBuf(OpenImageIO.ImageSpec(n, rows, channels, fmt))
    assert buf.set_pixels(OpenImageIO.ROI(0, n, 0, rows, 0, 1, 0, channels), array("f", data))
    assert buf.write(str(path), fmt), buf.geterror()
    return str(path)


def scene(image, method="relaxed_cone", base_dir=None, **params):
    g = Graph(base_dir=base_dir)
    params = {"size": [SIZE, SIZE, 1.0], "height": HEIGHT, **params}
    g.output = g.add("terrain", "heightfield", source="image", image=image, method=method, **params)
    return g


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    d = tmp_path_factory.mktemp("heights")
    return {
        "plane16": write_image(d / "plane.png", plane_value),
        "bump16": write_image(d / "bump.png", bump_value),
        "bumpexr": write_image(d / "bump.exr", bump_value, fmt="float"),
        "plane8": write_image(d / "plane8.png", plane_value, fmt="uint8"),
        "planetif": write_image(d / "plane.tif", plane_value, fmt="uint16"),
        "dir": str(d),
    }


# --- grids, images, the CPU side (no GPU) ------------------------------------------------------

def test_formats_read_as_stored_values(images):
    for key, tol in (("plane16", 1e-5), ("planetif", 1e-5), ("plane8", 0.5 / 255 + 1e-6)):
        ev = Evaluator(scene(images[key]))
        grid = ev.params["terrain"].grid
        assert (grid.width, grid.height) == (N, N)
        for (i, j) in ((0, 0), (N - 1, 0), (0, N - 1), (17, 40), (N - 1, N - 1)):
            x, y = -SIZE / 2 + i * SPACING, -SIZE / 2 + j * SPACING
            assert abs(grid.texel(i, j) - plane_value(x, y)) <= tol, (key, i, j)
    exr = Evaluator(scene(images["bumpexr"])).params["terrain"].grid
    assert exr.texel(32, 32) == pytest.approx(bump_value(0, 0), abs=1e-6)


def test_channels_and_luminance(tmp_path):
    path = write_image(tmp_path / "rgba.png", lambda x, y: 0.5, channels=4,
                       fill={0: 0.2, 1: 0.4, 2: 0.6, 3: 0.8}, n=5)
    expect = {"r": 0.2, "g": 0.4, "b": 0.6, "a": 0.8,
              "luminance": 0.2126 * 0.2 + 0.7152 * 0.4 + 0.0722 * 0.6}
    for channel, value in expect.items():
        grid = Evaluator(scene(path, channel=channel)).params["terrain"].grid
        assert grid.texel(2, 2) == pytest.approx(value, abs=1.0 / 65535), channel
    grey = write_image(tmp_path / "grey.png", lambda x, y: 0.3, n=4)
    with pytest.raises(HeightfieldError, match="no alpha channel"):
        Evaluator(scene(grey, channel="a"))
    assert Evaluator(scene(grey, channel="g")).params["terrain"].grid.texel(1, 1) == pytest.approx(0.3, abs=1e-4)


def test_any_size_not_only_powers_of_two(tmp_path):
    for n, rows in ((1, 1), (2, 2), (3, 1), (37, 20)):
        path = write_image(tmp_path / f"s{n}.png", bump_value, n=n, rows=rows)
        ev = Evaluator(scene(path))
        grid = ev.params["terrain"].grid
        assert (grid.width, grid.height) == (n, rows)
        assert math.isfinite(ev.distance((0.1, 0.2, 2.0)))
    # 37 x 20: the corner grid points carry the corner values
    assert grid.sample(*grid.texel_coords(SIZE / 2, SIZE / 2, (SIZE, SIZE))) == \
        pytest.approx(bump_value(SIZE / 2, SIZE / 2), abs=1e-4)
    assert grid.sample(*grid.texel_coords(-SIZE / 2, -SIZE / 2, (SIZE, SIZE))) == \
        pytest.approx(bump_value(-SIZE / 2, -SIZE / 2), abs=1e-4)


def test_top_row_of_the_image_lies_toward_plus_y(tmp_path):
    # bright top half (file rows first), dark bottom half
    path = write_image(tmp_path / "top.png", lambda x, y: 1.0 if y > 0 else 0.0, n=9)
    ev = Evaluator(scene(path))
    grid = ev.params["terrain"].grid
    assert grid.texel(4, 8) == 1.0 and grid.texel(4, 0) == 0.0  # row 8: +Y
    # the surface is high toward +Y: a point at z = 0.5 is inside there, outside toward -Y
    assert ev.distance((0.0, 1.5, 0.5)) < 0 < ev.distance((0.0, -1.5, 0.5))


def test_relative_image_paths_follow_the_scene_file(images, tmp_path):
    g = scene(os.path.basename(images["bump16"]))
    path = os.path.join(images["dir"], "scene.json")
    g.save(path)
    loaded = Graph.load(path)
    assert loaded.base_dir == images["dir"]
    assert loaded.validate() == []
    assert loaded.copy().base_dir == images["dir"] and loaded.subgraph("terrain").base_dir == images["dir"]
    # from another working directory the file is found all the same
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        assert Evaluator(Graph.load(path)).distance((0, 0, 3)) > 0
    finally:
        os.chdir(cwd)
    # without a base directory a relative path is relative to the working directory
    assert "not found" in str(scene("bump.png").validate()[0])


def test_grids_are_cached_by_path_mtime_and_size(tmp_path):
    path = write_image(tmp_path / "c.png", lambda x, y: 0.25, n=5)
    a = height_grid.grid_for(Evaluator(scene(path)).params["terrain"], None, "t")
    assert height_grid.grid_for(Evaluator(scene(path)).params["terrain"], None, "t") is a
    write_image(tmp_path / "c.png", lambda x, y: 0.75, n=5)
    os.utime(path, ns=(os.stat(path).st_atime_ns, os.stat(path).st_mtime_ns + 10 ** 9))
    b = Evaluator(scene(path)).params["terrain"].grid
    assert b is not a and b.texel(0, 0) == pytest.approx(0.75, abs=1e-4)


def test_function_sources_span_zero_to_one_and_are_seeded():
    for source in ("waves", "noise", "ridges"):
        vals = function_values(source, 33, 3.0, 4, 0.5, 1)
        assert min(vals) == 0.0 and max(vals) == pytest.approx(1.0)
        assert list(vals) == list(function_values(source, 33, 3.0, 4, 0.5, 1))
        assert list(vals) != list(function_values(source, 33, 3.0, 4, 0.5, 2))


def test_lipschitz_bound_holds_on_the_grid():
    """No two points of the bilinear surface are steeper apart than L, and L is attained."""
    vals = function_values("ridges", 17, 2.0, 3, 0.5, 4)
    grid = HeightGrid(17, 17, vals, ("test",))
    size, height = (3.0, 2.0, 1.0), 0.7
    L = grid.lipschitz(size, height)
    rng = random.Random(3)
    steepest = 0.0
    for _ in range(3000):
        x0, y0 = rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0)
        a = rng.uniform(0, 2 * math.pi)
        x1, y1 = x0 + 0.01 * math.cos(a), y0 + 0.01 * math.sin(a)
        s0 = height * grid.sample(*grid.texel_coords(x0, y0, size))
        s1 = height * grid.sample(*grid.texel_coords(x1, y1, size))
        steepest = max(steepest, abs(s1 - s0) / 0.01)
    assert steepest <= L * (1 + 1e-9)
    assert steepest >= 0.5 * L


def rugged(**params):
    """Ridged noise on a 3 x 2 m extent: steep crests beside gentle ground."""
    g = Graph()
    g.output = g.add("terrain", "heightfield", **{"source": "ridges", "resolution": 33, "frequency": 2.0,
                                                  "octaves": 3, "size": [3.0, 2.0, 1.0], "height": 0.8,
                                                  "outside": "clamp", **params})
    return g


@pytest.mark.parametrize("case", ["bump", "rugged"])
def test_distance_is_a_bound_against_brute_force(images, case):
    """|d| never exceeds the distance to a dense sampling of the bilinear surface, and on
    gentle ground it is most of it (AO and soft shadows read it as a distance)."""
    g = scene(images["bump16"], outside="clamp") if case == "bump" else rugged()
    ev = Evaluator(g)
    P = ev.params["terrain"]
    grid, (sx, sy) = P.grid, P.size[:2]
    surface = []
    for i in range(0, 201):
        for j in range(0, 201):
            x, y = -sx / 2 + i * sx / 200, -sy / 2 + j * sy / 200
            surface.append((x, y, P.height * grid.sample(*grid.texel_coords(x, y, P.size))))
    rng = random.Random(8)
    ratios = []
    for _ in range(150):
        p = (rng.uniform(-0.4, 0.4) * sx, rng.uniform(-0.4, 0.4) * sy, rng.uniform(-0.3, 1.2))
        d = ev.distance(p)
        true = math.sqrt(min((p[0] - s[0]) ** 2 + (p[1] - s[1]) ** 2 + (p[2] - s[2]) ** 2 for s in surface))
        assert abs(d) <= true + 2e-3, (p, d, true)
        if true > 0.02:
            ratios.append(abs(d) / true)
    global_scale = P.hf_info[0]
    assert sorted(ratios)[len(ratios) // 2] > global_scale + 0.05, (global_scale, sorted(ratios)[len(ratios) // 2])


def test_distance_is_1_lipschitz():
    """No two nearby points differ in distance by more than they are apart: what sphere
    tracing's step, soft shadows' penumbra estimate and AO take for granted."""
    ev = Evaluator(rugged())
    rng = random.Random(9)
    worst = 0.0
    for _ in range(4000):
        p = (rng.uniform(-1.6, 1.6), rng.uniform(-1.1, 1.1), rng.uniform(-0.2, 1.0))
        e = 10 ** rng.uniform(-4, -1)
        d = [rng.gauss(0, 1) for _ in range(3)]
        L = math.sqrt(sum(x * x for x in d))
        q = tuple(p[i] + e * d[i] / L for i in range(3))
        worst = max(worst, abs(ev.distance(q) - ev.distance(p)) / e)
    assert worst <= 1.0 + 1e-6, worst


@pytest.mark.parametrize("kind", ["missing", "empty", "truncated", "not_set"])
def test_bad_images_are_one_clear_line(kind, tmp_path, images):
    path = tmp_path / f"{kind}.png"
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        raw = open(images["bump16"], "rb").read()
        path.write_bytes(raw[:len(raw) // 2])
    g = scene("" if kind == "not_set" else str(path))
    words = {"missing": "not found", "empty": "empty (0 bytes)", "truncated": "truncated or corrupt",
             "not_set": "no image file is set"}[kind]
    if kind != "truncated":  # validation sees what needs no decoding
        problems = g.validate()
        assert len(problems) == 1 and words in str(problems[0]) and problems[0].node == "terrain"
    with pytest.raises(SceneError) as e:
        Evaluator(g)
    msg = str(e.value)
    assert "terrain" in msg and words in msg and "\n" not in msg
    if kind != "not_set":
        assert str(path.name) in msg


def test_huge_images_are_refused_from_the_header(tmp_path):
    """A 16k x 16k PNG is refused before any pixel is decoded (this one has none)."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 16384, 16384, 16, 0, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))
    path = tmp_path / "huge.png"
    path.write_bytes(png)
    with pytest.raises(HeightfieldError) as e:
        Evaluator(scene(str(path)))
    assert "16384x16384" in str(e.value) and "at most 16777216 texels" in str(e.value)


# --- the GPU side -------------------------------------------------------------------------------

def brute_cones(grid):
    """The exact discrete cone map: for each texel the smallest horizontal / vertical ratio to
    any higher texel, in grid spacings per value (1e6 where none is higher)."""
    w, h, v = grid.width, grid.height, grid.values
    out = []
    for j in range(h):
        for i in range(w):
            hi, best = v[j * w + i], 1e6
            for y in range(h):
                for x in range(w):
                    if v[y * w + x] > hi:
                        best = min(best, math.hypot(x - i, y - j) / (v[y * w + x] - hi))
            out.append(best)
    return out


@pytest.mark.gpu
def test_gpu_cone_map_matches_brute_force(renderer):
    tex = hfm.Textures(renderer.ctx)
    try:
        small = HeightGrid(16, 16, function_values("noise", 16, 2.0, 4, 0.5, 5), ("cones", 16))
        gpu, cpu = tex.cone_ratios(small, False), brute_cones(small)
        assert all(abs(a - b) <= 1e-5 * b for a, b in zip(gpu, cpu))
        # larger than the search radius: blocks far away make the map conservative, not exact
        big = HeightGrid(44, 40, function_values("ridges", 44, 2.0, 4, 0.5, 6)[:44 * 40], ("cones", 44))
        gpu, cpu = tex.cone_ratios(big, False), brute_cones(big)
        assert all(a <= b * (1 + 1e-5) for a, b in zip(gpu, cpu))
        assert sum(abs(a - b) <= 1e-5 * b for a, b in zip(gpu, cpu)) > 0.7 * len(cpu)
        # a relaxed cone is never narrower than the conservative one
        relaxed = tex.cone_ratios(big, True)
        assert all(r >= c * (1 - 1e-6) for r, c in zip(relaxed, gpu))
        assert sum(r > c * 1.01 for r, c in zip(relaxed, gpu)) > 0.2 * len(gpu)
        # computed once per content
        passes = tex.cone_passes
        tex.cones(big, False)
        assert tex.cone_passes == passes
    finally:
        tex.release()


@pytest.mark.gpu
def test_gpu_reach_map_matches_cpu_and_tiles_join(renderer, monkeypatch):
    grid = Evaluator(rugged(resolution=41)).params["terrain"].grid
    tex = hfm.Textures(renderer.ctx)
    try:
        rho = 1.5
        gpu, cpu = tex.reach_values(grid, rho), grid.reach(rho)
        assert len(gpu) == len(cpu) == 4 * 41 * 41
        assert all(abs(a - b) <= 1e-5 for a, b in zip(gpu, cpu))
        assert min(cpu) == 0.0 and 5.0 < max(cpu) <= height_grid.REACH_CAP
        whole = tex.cone_ratios(grid, True)
    finally:
        tex.release()
    # maps drawn in tiles (as large ones are) join without seams
    monkeypatch.setattr(hfm, "MAP_TILE", 16)
    tiled = hfm.Textures(renderer.ctx)
    try:
        assert list(tiled.reach_values(grid, rho)) == list(gpu)
        assert list(tiled.cone_ratios(grid, True)) == list(whole)
    finally:
        tiled.release()


@pytest.mark.gpu
@pytest.mark.parametrize("key", ["bump16", "plane16", "bumpexr", "rugged"])
def test_gpu_probe_matches_cpu_evaluator(renderer, images, key):
    g = (rugged(outside="open", center=[0.3, -0.2, 0.1], offset=0.2, color=[0.2, 0.5, 0.3]) if key == "rugged"
         else scene(images[key], center=[0.3, -0.2, 0.1], offset=0.2, color=[0.2, 0.5, 0.3]))
    rng = random.Random(4)
    pts = [(rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(-0.5, 2.0)) for _ in range(400)]
    ev = Evaluator(g)
    gpu, mats = renderer.probe(g, pts, with_material=True)
    for p, d, m in zip(pts, gpu, mats):
        assert abs(d - ev.distance(p)) <= 2e-5 + 1e-5 * abs(d), (p, d, ev.distance(p))
        assert m[1:] == pytest.approx((0.2, 0.5, 0.3), abs=1e-6)
    outside = rugged() if key == "rugged" else scene(images[key], outside="clamp")
    ev = Evaluator(outside)
    gpu = renderer.probe(outside, pts)
    assert all(abs(a - ev.distance(p)) <= 2e-5 + 1e-5 * abs(a) for a, p in zip(gpu, pts))


def vertical_rays(rng, n):
    return [((rng.uniform(-1.9, 1.9), rng.uniform(-1.9, 1.9), 3.0), (0.0, 0.0, -1.0)) for _ in range(n)]


def oblique_rays(rng, n, top=1.3):
    """Rays 20-60 degrees below the horizontal, from a height above the whole field, aimed at
    points within 1.2 m of its centre."""
    rays = []
    for _ in range(n):
        target = (rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), 0.0)
        a = rng.uniform(0, 2 * math.pi)
        elev = math.radians(rng.uniform(20, 60))
        d = (-math.cos(a) * math.cos(elev), -math.sin(a) * math.cos(elev), -math.sin(elev))
        o = tuple(target[i] - top / math.sin(elev) * d[i] for i in range(3))
        rays.append((o, d))
    return rays


PRECISE = {"refine_steps": 20, "step_texels": 0.25, "min_step": 0.05, "max_steps": 4000}


@pytest.mark.gpu
@pytest.mark.parametrize("method", bench_mod.METHODS)
@pytest.mark.parametrize("key, surface, tol", [("plane16", plane_value, QUANT16 + 1e-5),
                                               ("bump16", bump_value, BUMP_TOL + 1e-5),
                                               ("bumpexr", bump_value, BUMP_TOL + 1e-5)])
def test_ray_hits_lie_on_the_analytic_surface(renderer, images, method, key, surface, tol):
    # clamped: no walls, so every ray ends on the top surface (outside the extent, on the
    # edge heights continued; those hits are not compared)
    g = scene(images[key], method, outside="clamp", **PRECISE)
    rng = random.Random(11)
    rays = vertical_rays(rng, 100) + oblique_rays(rng, 200)
    hits = bench_mod.trace_rays(renderer, g, rays)
    checked = 0
    for (o, d), (t, lookups) in zip(rays, hits):
        assert t is not None, (method, o, d)
        p = tuple(o[i] + d[i] * t for i in range(3))
        if max(abs(p[0]), abs(p[1])) > SIZE / 2:
            continue
        checked += 1
        # vertical rays find the surface height itself; oblique ones a point on it
        # (sphere tracing stops a thousandth of a spacing short, in distance: 1e-4 in height)
        assert abs(p[2] - HEIGHT * surface(p[0], p[1])) <= tol + 1e-4, (method, p, HEIGHT * surface(p[0], p[1]))
        assert lookups > 0
    assert checked > 250


@pytest.mark.gpu
def test_methods_agree_and_cones_need_fewer_lookups(renderer, images):
    g = scene(images["bump16"])
    rng = random.Random(12)
    rays = oblique_rays(rng, 300)
    ref = bench_mod.trace_rays(renderer, bench_mod.with_method(g, "terrain", **bench_mod.REFERENCE), rays)
    lookups = {}
    for m in bench_mod.METHODS:
        got = bench_mod.trace_rays(renderer, bench_mod.with_method(g, "terrain", m), rays)
        # with default settings: bisection brackets a step of one spacing over 2^8, cone
        # methods a step of at least a quarter spacing over 2^8
        errors = [abs(a[0] - b[0]) for a, b in zip(got, ref)]
        assert max(errors) < 0.02 * SPACING / math.cos(math.radians(60)), (m, max(errors))
        lookups[m] = sum(f for _, f in got) / len(got)
    assert lookups["cone"] < lookups["bisection"] and lookups["relaxed_cone"] < lookups["cone"], lookups


def depth_image(renderer, g, w, h, **kw):
    img = renderer.render(g, w, h, ao=False, shadows="off", epsilon=2e-5, epsilon_relative=False,
                          max_steps=3000, **kw)
    return [img.normal_depth[4 * i + 3] if img.stats[4 * i + 2] > 0.5 else None for i in range(w * h)]


def compare_depths(a, b, tol):
    mismatched = sum(1 for x, y in zip(a, b) if (x is None) != (y is None))
    worst = max((abs(x - y) for x, y in zip(a, b) if x is not None and y is not None), default=0.0)
    return mismatched, worst


@pytest.mark.gpu
def test_full_renders_agree_between_methods(renderer, images):
    g = scene(images["bump16"])
    g.sections["camera"] = {"location": [5.0, -6.0, 3.5], "look_at": [0, 0, 0.3]}
    w, h = 64, 40
    sphere = depth_image(renderer, bench_mod.with_method(g, "terrain", "sphere"), w, h)
    assert sum(d is not None for d in sphere) > 0.3 * w * h
    for m in ("bisection", "cone", "relaxed_cone"):
        mismatched, worst = compare_depths(sphere, depth_image(renderer, bench_mod.with_method(g, "terrain", m), w, h), 0)
        assert mismatched <= 2 and worst < 5e-3, (m, mismatched, worst)


@pytest.mark.gpu
def test_accelerated_rays_still_stop_at_shapes_in_front(renderer, images):
    """A box between the camera and the terrain, and a ball half buried in it: the ray hooks
    jump to the terrain only where nothing is nearer."""
    g = scene(images["plane16"], "relaxed_cone")
    g.add("box", "box", center=[0.5, -1.0, 1.2], half_size=[0.3, 0.3, 0.6])
    g.add("ball", "sphere", center=[-0.8, 0.6, 0.5], radius=0.4)
    g.add("u1", "union", a="terrain", b="box")
    g.output = g.add("u2", "union", a="u1", b="ball")
    g.sections["camera"] = {"location": [3.0, -6.0, 3.0], "look_at": [0, 0, 0.5]}
    assert codegen.generate(g).ray_nodes == ["terrain"]
    w, h = 64, 40
    for m in ("bisection", "cone", "relaxed_cone"):
        mismatched, worst = compare_depths(depth_image(renderer, bench_mod.with_method(g, "terrain", "sphere"), w, h),
                                           depth_image(renderer, bench_mod.with_method(g, "terrain", m), w, h), 0)
        assert mismatched <= 1 and worst < 5e-3, (m, mismatched, worst)


@pytest.mark.gpu
@pytest.mark.parametrize("op", ["subtraction", "repeat", "smooth_union"])
def test_combinations_that_are_not_ray_safe_use_the_plain_bound(renderer, images, op):
    g = scene(images["bump16"], "cone", size=[1.6, 1.6, 1.0], height=0.6)
    if op == "repeat":
        g.output = g.add("r", "repeat", shape="terrain", period=[2.0, 2.0, 0.0])
    else:
        g.add("ball", "sphere", center=[0.0, 0.0, 0.5], radius=0.3)
        g.output = g.add("op", op, a="terrain", b="ball")
    assert codegen.generate(g).ray_nodes == []
    rng = random.Random(2)
    pts = [(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.3, 1.5)) for _ in range(300)]
    ev = Evaluator(g)
    gpu = renderer.probe(g, pts)
    assert all(abs(a - ev.distance(p)) <= 5e-5 + 1e-5 * abs(a) for a, p in zip(gpu, pts))
    g.sections["camera"] = {"location": [2.5, -3.0, 2.0], "look_at": [0, 0, 0.2]}
    img = renderer.render(g, 48, 32, ao=False)
    assert img.hit_fraction() > 0.2
    # no ray hook, so the method does not reach the shader: the image is sphere tracing's
    assert renderer.render(bench_mod.with_method(g, "terrain", "sphere"), 48, 32, ao=False).color == img.color


@pytest.mark.gpu
def test_shadow_feelers_cross_the_heightfield(renderer, images):
    """A low sun from +X: the terrain behind the bump (toward -X) lies in its shadow."""
    g = scene(images["bump16"], "relaxed_cone")
    g.sections["camera"] = {"location": [0.0, 0.0, 12.0], "rotation": [0, 0, 0], "lens": 50}
    w = h = 64
    cam = camera_mod.from_section(g.sections["camera"], w, h)
    kw = dict(ao=False, sun_direction=[1.0, 0.0, 0.25], shadows="hard", sky_strength=0.0)
    img = renderer.render(g, w, h, **kw)

    def pixel(x, y):
        c = camera_mod.transform_point(cam.view_projection, (x, y, HEIGHT * bump_value(x, y)))
        return int((c[0] + 1) / 2 * w), int((c[1] + 1) / 2 * h)
    behind = img.pixel(*pixel(-1.8, 0.0))[0]
    beside = img.pixel(*pixel(-1.8, 1.7))[0]
    assert behind < 0.2 * beside, (behind, beside)
    off = renderer.render(g, w, h, **{**kw, "shadows": "off"})
    assert off.pixel(*pixel(-1.8, 0.0))[0] > 0.5 * off.pixel(*pixel(-1.8, 1.7))[0]


@pytest.mark.gpu
def test_render_from_above_shows_the_image_upright(renderer, tmp_path):
    # the top half of the image is high: seen from above (camera +Y up) the top of the
    # rendered frame is nearer
    path = write_image(tmp_path / "half.png", lambda x, y: 0.8 if y > 0 else 0.1, n=17)
    g = scene(path, "cone")
    g.sections["camera"] = {"location": [0.0, 0.0, 10.0], "rotation": [0, 0, 0]}
    img = renderer.render(g, 32, 32, ao=False, shadows="off")
    top = img.pixel(16, 22, "normal_depth")[3]     # y = +1.3 m
    bottom = img.pixel(16, 9, "normal_depth")[3]   # y = -1.3 m
    assert top == pytest.approx(10.0 - 0.8 * HEIGHT, abs=0.01)
    assert bottom == pytest.approx(10.0 - 0.1 * HEIGHT, abs=0.01)


@pytest.mark.gpu
def test_textures_are_uploaded_once_and_follow_the_file(renderer, tmp_path):
    path = write_image(tmp_path / "live.png", lambda x, y: 0.2, n=9)
    g = scene(path, "cone", outside="clamp")
    pts = [(0.0, 0.0, 1.0)]
    assert renderer.probe(g, pts)[0] == pytest.approx((1.0 - 0.2) * Evaluator(g).params["terrain"].hf_info[0], abs=1e-4)
    renderer.render(g, 8, 8)
    passes = renderer._textures.cone_passes
    renderer.render(g, 8, 8)
    assert renderer._textures.cone_passes == passes
    write_image(tmp_path / "live.png", lambda x, y: 0.6, n=9)
    os.utime(path, ns=(os.stat(path).st_atime_ns, os.stat(path).st_mtime_ns + 10 ** 9))
    assert renderer.probe(g, pts)[0] == pytest.approx(0.4, abs=1e-4)


@pytest.mark.gpu
def test_bad_image_from_render_and_cli(renderer, tmp_path, images, run_cli):
    raw = open(images["bump16"], "rb").read()
    (tmp_path / "cut.png").write_bytes(raw[:len(raw) // 3])
    (tmp_path / "zero.png").write_bytes(b"")
    for name, words in (("cut.png", "truncated or corrupt"), ("zero.png", "empty (0 bytes)"),
                        ("gone.png", "not found")):
        g = scene(name, base_dir=str(tmp_path))
        with pytest.raises(SceneError, match=re.escape(words)):
            renderer.render(g, 8, 8)
        path = tmp_path / f"{name}.json"
        g.save(path)
        r = run_cli("glsl", "render", str(path), "-o", str(tmp_path / "out.png"), "--size", "16x16")
        assert r.returncode == 1, r.stderr
        lines = r.stderr.strip().split("\n")
        assert len(lines) == 1 and words in lines[0] and "terrain" in lines[0] and name in lines[0], r.stderr


@pytest.mark.gpu
def test_demo_terrain_renders(renderer, run_cli, tmp_path):
    from conftest import ROOT
    g = Graph.load(os.path.join(ROOT, "demos", "terrain.json"))
    assert g.validate() == [] and codegen.generate(g).ray_nodes == ["terrain"]
    img = renderer.render(g, 80, 45)
    # Steps count the traversal's lookups too: together still fewer than sphere tracing's.
    sphere = renderer.render(bench_mod.with_method(g, "terrain", "sphere"), 80, 45)
    assert 0.6 < img.hit_fraction() < 0.95 and img.mean_steps() < sphere.mean_steps()
    r = run_cli("sdf_nodes", "validate", os.path.join(ROOT, "demos", "terrain.json"))
    assert r.returncode == 0, r.stderr


def test_validate_cli_names_a_missing_image(tmp_path, run_cli):
    g = scene("nowhere.png")
    path = tmp_path / "lost.json"
    g.save(path)
    r = run_cli("sdf_nodes", "validate", str(path))
    assert r.returncode == 1
    lines = r.stderr.strip().split("\n")
    assert len(lines) == 1 and "node 'terrain'" in lines[0] and "nowhere.png" in lines[0] and "not found" in lines[0]


@pytest.mark.gpu
def test_bench_reports_every_method(renderer):
    res = bench_mod.bench(width=40, height=24, repeats=1, renderer=renderer)
    for m in bench_mod.METHODS:
        v = res[m]
        assert v["trace_lookups_per_pixel"] > 0 and v["frame_lookups_per_pixel"] > 0
        assert v["trace_ms"] >= 0 and v["frame_ms"] > 0 and v["trace_max_error"] >= 0
    assert res["relaxed_cone"]["trace_lookups_per_pixel"] < res["bisection"]["trace_lookups_per_pixel"]


def default_heightfield(method):
    g = Graph()
    g.output = g.add("terrain", "heightfield", method=method)
    g.sections["camera"] = {"location": [4.0, -5.0, 3.0], "look_at": [0.0, 0.0, 0.3]}
    return g


@pytest.mark.gpu
def test_sky_behind_the_heightfield_is_clean_for_every_method(renderer):
    """Default parameters, default shading: the rays that miss the heightfield's box show the
    background, as with plain sphere tracing (they once stepped to the traversal's 'nothing
    ahead' 1e20, where the relative epsilon counted a hit and the shading gave NaN)."""
    w, h = 160, 90
    ref = renderer.render(default_heightfield("sphere"), w, h)
    sky = [i for i in range(w * h) if ref.stats[4 * i + 2] < 0.5]
    assert 0.1 * w * h < len(sky) < 0.9 * w * h
    for method in ("cone", "bisection", "relaxed_cone"):
        img = renderer.render(default_heightfield(method), w, h)
        # `not <=` so that NaN counts as a difference
        bad = [i for i in sky if not all(abs(img.color[4 * i + c] - ref.color[4 * i + c]) <= 1 / 255
                                         for c in range(3))]
        assert bad == [], (method, len(bad), [tuple(img.color[4 * i:4 * i + 3]) for i in bad[:3]])


@pytest.mark.gpu
def test_steps_view_counts_the_traversal_lookups(renderer):
    """The steps view of a traversal method shows its lookups: rays that search the terrain
    cost more than those that miss its box, and the image is a heatmap, not one colour."""
    w, h = 80, 45
    for method in ("cone", "bisection", "relaxed_cone"):
        img = renderer.render(default_heightfield(method), w, h, view="steps")
        steps = img.stats[0::4]
        hit = img.stats[2::4]
        terrain = [s for s, k in zip(steps, hit) if k > 0.5]
        sky = [s for s, k in zip(steps, hit) if k < 0.5]
        assert sum(terrain) / len(terrain) > 2 * sum(sky) / len(sky) + 4, method
        colours = {tuple(round(c, 3) for c in img.color[4 * i:4 * i + 3]) for i in range(w * h)}
        assert len(colours) > 20, (method, len(colours))

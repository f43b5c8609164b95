"""The moderngl renderer against the CPU reference evaluator and against analytic images.

GPU arithmetic is float32: about 7 significant digits, and a distance here goes through at
most a few dozen operations on coordinates within 10 m, so differences up to ~1e-5 m are
rounding. The probe tolerance of 2e-4 m + 1e-4 relative leaves room for transcendental
functions (sin, atan, sqrt in pPolar and the Euler matrices), which GLSL computes to a few ulp.
"""
import math
import random

import pytest

from glsl.render import camera as camera_mod
from glsl.render.renderer import Renderer, RenderError, ShaderError, GLUnavailable
from scenes import graph_for, random_graph
from sdf_nodes import CATALOG, Graph
from sdf_nodes.evaluate import Evaluator

pytestmark = pytest.mark.gpu

ABS_TOL, REL_TOL = 2e-4, 1e-4


def close(gpu, cpu):
    return abs(gpu - cpu) <= ABS_TOL + REL_TOL * abs(cpu)


def sample_points(rng, n, half=2.0):
    return [tuple(rng.uniform(-half, half) for _ in range(3)) for _ in range(n)]


@pytest.mark.parametrize("type_name", sorted(CATALOG))
def test_probe_matches_cpu_for_every_node_type(renderer, type_name):
    g = graph_for(type_name)
    pts = sample_points(random.Random(5), 300)
    cpu = Evaluator(g)
    gpu, mats = renderer.probe(g, pts, with_material=True)
    for p, d, m in zip(pts, gpu, mats):
        ref_d, ref_c = cpu.material(p)
        assert close(d, cpu.distance(p)), (type_name, p, d, cpu.distance(p))
        assert close(m[0], ref_d), (type_name, p)
        assert all(abs(a - b) < 1e-4 for a, b in zip(m[1:], ref_c)), (type_name, p, m, ref_c)


def test_probe_matches_cpu_on_random_scenes(renderer):
    rng = random.Random(2024)
    for _ in range(15):
        g = random_graph(rng, 10)
        pts = sample_points(rng, 200, 3.0)
        cpu = Evaluator(g).distances(pts)
        gpu = renderer.probe(g, pts)
        bad = [(p, a, b) for p, a, b in zip(pts, gpu, cpu) if not close(a, b)]
        # A point on a repetition cell boundary may round to the other cell in float32;
        # with a few hundred random points that is rare but possible: allow one in 200.
        assert len(bad) <= 1, (g.dumps(), bad[:3])


def sphere_on_plane():
    g = Graph()
    g.add("ball", "sphere", center=[0, 0, 1], radius=1.0, color=[0.8, 0.3, 0.2])
    g.add("ground", "plane", color=[0.5, 0.5, 0.5])
    g.output = g.add("u", "union", a="ball", b="ground")
    g.sections["camera"] = {"location": [0, -8, 3], "look_at": [0, 0, 0.8], "lens": 50}
    return g


def cpu_trace(ev, origin, direction, t_max, eps, steps):
    t = 0.0
    for _ in range(steps):
        d = ev.distance(tuple(origin[i] + direction[i] * t for i in range(3)))
        if d < eps * max(t, 1e-3):
            # The renderer refines its hits onto the surface: go on to where the distance
            # vanishes (sphere tracing never passes it), in double precision.
            for _ in range(10000):
                d = ev.distance(tuple(origin[i] + direction[i] * t for i in range(3)))
                if d < 1e-9 * max(t, 1.0):
                    break
                t += d
            return t
        t += d
        if t > t_max:
            break
    return None


def pixel_ray(cam, x, y, w, h):
    inv = camera_mod.invert(cam.view_projection)
    ndc = ((x + 0.5) / w * 2 - 1, (y + 0.5) / h * 2 - 1)
    near = camera_mod.transform_point(inv, (ndc[0], ndc[1], -1.0))
    far = camera_mod.transform_point(inv, (ndc[0], ndc[1], 1.0))
    d = tuple(b - a for a, b in zip(near, far))
    L = math.sqrt(sum(v * v for v in d))
    return near, tuple(v / L for v in d), L


def test_depth_image_matches_cpu_sphere_tracing(renderer):
    g = sphere_on_plane()
    w, h = 32, 24
    cam = camera_mod.from_section(g.sections["camera"], w, h)
    img = renderer.render(g, w, h, camera=cam, ao=False, shadows="off")
    ev = Evaluator(g)
    checked = 0
    for y in range(h):
        for x in range(w):
            o, d, L = pixel_ray(cam, x, y, w, h)
            t = cpu_trace(ev, o, d, min(L, 100.0), 0.0005, 256)
            hit = img.pixel(x, y, "stats")[2] > 0.5
            assert hit == (t is not None), (x, y)
            if t is not None:
                p = tuple(o[i] + d[i] * t for i in range(3))
                depth = -camera_mod.transform_point(cam.view, p)[2]
                gpu_depth = img.pixel(x, y, "normal_depth")[3]
                assert gpu_depth == pytest.approx(depth, rel=1e-4), (x, y)
                checked += 1
    assert checked > 200


def project(cam, p, w, h):
    c = camera_mod.transform_point(cam.view_projection, p)
    return int((c[0] + 1) / 2 * w), int((c[1] + 1) / 2 * h)


def test_beauty_matches_analytic_lambert_shading(renderer):
    """No AO, no shadows: colour = albedo · (sun · max(n·l, 0) + sky · (0.6 + 0.4 n_z))."""
    g = Graph()
    g.output = g.add("ball", "sphere", radius=1.0, color=[0.8, 0.4, 0.2])
    g.sections["camera"] = {"location": [0, -6, 0], "look_at": [0, 0, 0]}
    s = dict(ao=False, shadows="off", sun_direction=[0.3, -0.8, 0.5], sun_color=[1, 1, 1],
             sun_strength=1.0, sky_color=[0.2, 0.3, 0.4], sky_strength=1.0, background=[0, 0, 0])
    w = h = 64
    img = renderer.render(g, w, h, **s)
    cam = camera_mod.from_section(g.sections["camera"], w, h)
    l = [v / math.sqrt(0.98) for v in s["sun_direction"]]
    errors = []
    for y in range(0, h, 2):
        for x in range(0, w, 2):
            o, d, L = pixel_ray(cam, x, y, w, h)
            b = sum(o[i] * d[i] for i in range(3))
            c = sum(v * v for v in o) - 1.0
            disc = b * b - c
            if disc < 0.05:  # skip the silhouette, where a pixel may go either way
                assert disc >= 0 or img.pixel(x, y, "stats")[2] == 0.0
                continue
            t = -b - math.sqrt(disc)
            n = [o[i] + d[i] * t for i in range(3)]
            sun = max(sum(n[i] * l[i] for i in range(3)), 0.0)
            sky = 0.6 + 0.4 * n[2]
            ref = [(0.8, 0.4, 0.2)[i] * (sun + s["sky_color"][i] * sky) for i in range(3)]
            got = img.pixel(x, y)[:3]
            errors.append(max(abs(a - b) for a, b in zip(got, ref)))
    assert len(errors) > 100
    assert max(errors) < 0.01, max(errors)


def test_step_heatmap_mean_falls_as_max_steps_rises(renderer):
    g = sphere_on_plane()
    means = []
    for n in (32, 64, 128, 256, 512):
        img = renderer.render(g, 64, 36, max_steps=n, view="steps")
        means.append(img.mean_steps() / n)
    assert all(a > b for a, b in zip(means, means[1:])), means
    # and more rays hit the surface with more steps
    hit32 = renderer.render(g, 64, 36, max_steps=8).hit_fraction()
    hit512 = renderer.render(g, 64, 36, max_steps=512).hit_fraction()
    assert hit512 > hit32


def test_ao_darkens_a_concave_corner_not_an_open_plane(renderer):
    g = Graph()
    g.add("floor", "plane")
    g.add("wall", "box", center=[0, 2, 1], half_size=[3, 0.2, 1])
    g.output = g.add("u", "union", a="floor", b="wall")
    g.sections["camera"] = {"location": [0, -6, 4], "look_at": [0, 1, 0]}
    w, h = 96, 64
    cam = camera_mod.from_section(g.sections["camera"], w, h)
    img = renderer.render(g, w, h, shadows="off", ao_samples=5, ao_step=0.1)
    corner = project(cam, (0, 1.78, 0.02), w, h)
    open_floor = project(cam, (0, -1.5, 0), w, h)
    ao_corner = img.pixel(*corner, "stats")[3]
    ao_open = img.pixel(*open_floor, "stats")[3]
    assert ao_open > 0.99, ao_open
    assert ao_corner < 0.8, ao_corner


def test_shadow_falls_where_the_geometry_says(renderer):
    g = sphere_on_plane()
    w, h = 96, 64
    cam = camera_mod.from_section(g.sections["camera"], w, h)
    kw = dict(ao=False, sun_direction=[0, 0, 1], shadows="hard")
    img = renderer.render(g, w, h, **kw)
    # the sun is straight above: the floor under the ball (beyond its silhouette from the
    # camera) is shadowed, the floor beside it is not
    under = project(cam, (0.85, 0.35, 0), w, h)   # inside the unit disc below the ball
    beside = project(cam, (2.5, 0.35, 0), w, h)
    for px in (under, beside):  # both pixels see the floor, not the ball
        assert img.pixel(*px, "normal_depth")[2] > 0.999
    assert img.pixel(*under)[0] < 0.5 * img.pixel(*beside)[0]
    off = renderer.render(g, w, h, ao=False, sun_direction=[0, 0, 1], shadows="off")
    assert off.pixel(*under)[0] == pytest.approx(off.pixel(*beside)[0], rel=0.02)


def test_parameter_change_needs_no_compile_and_changes_the_image(renderer):
    g = sphere_on_plane()
    # live frames, and final renders too small to fold, keep the parameters in the uniform block
    for interactive, size in ((True, (320, 180)), (False, (32, 24))):
        renderer.render(g, *size, interactive=interactive)  # the one compile
        before = renderer.compiles
        a = renderer.render(g, *size, interactive=interactive)
        g.nodes["ball"].params["radius"] = 0.5 if g.nodes["ball"].params.get("radius") != 0.5 else 0.7
        b = renderer.render(g, *size, interactive=interactive)
        assert renderer.compiles == before
        assert a.color != b.color


def test_large_final_renders_fold_parameters_on_software_and_match(renderer):
    """On llvmpipe a final render of FOLD_MIN_PIXELS or more compiles the parameters in as
    constants (several times faster there); the picture is the interactive one."""
    from glsl.render.renderer import FOLD_MIN_PIXELS
    g = sphere_on_plane()
    assert 320 * 180 >= FOLD_MIN_PIXELS
    live = renderer.render(g, 320, 180, interactive=True)
    before = renderer.compiles
    final = renderer.render(g, 320, 180)
    assert renderer.compiles == before + (1 if renderer.fold else 0)
    diff = max(abs(a - b) for a, b in zip(live.color, final.color))
    assert diff < 1e-3, diff


def test_tiles_give_the_same_image_and_report_progress(renderer):
    g = sphere_on_plane()
    whole = renderer.render(g, 70, 50, tile=512)
    seen = []
    tiled = renderer.render(g, 70, 50, tile=16, progress=lambda d, t: seen.append((d, t)))
    assert tiled.color == whole.color and tiled.normal_depth == whole.normal_depth
    assert seen[-1] == (20, 20) and len(seen) == 20


def test_cancel_between_tiles(renderer):
    g = sphere_on_plane()
    calls = []
    img = renderer.render(g, 64, 64, tile=16, cancel=lambda: len(calls) >= 3,
                          progress=lambda d, t: calls.append(d))
    assert img.cancelled and len(calls) == 3


def test_over_relaxation_saves_steps_at_equal_image(renderer):
    g = sphere_on_plane()
    plain = renderer.render(g, 96, 64, over_relax=1.0)
    relaxed = renderer.render(g, 96, 64, over_relax=1.6)
    assert relaxed.mean_steps() < plain.mean_steps()
    diff = sum(abs(a - b) for a, b in zip(plain.color, relaxed.color)) / len(plain.color)
    assert diff < 1.0 / 255, diff


def test_supersampling_smooths_edges(renderer):
    g = sphere_on_plane()
    one = renderer.render(g, 64, 48, samples=1)
    many = renderer.render(g, 64, 48, samples=8)
    vals_one = set(round(v, 3) for v in one.color[0::4])
    vals_many = set(round(v, 3) for v in many.color[0::4])
    assert len(vals_many) > len(vals_one)  # edge pixels take in-between values
    mean1 = sum(one.color[0::4]) / (64 * 48)
    mean8 = sum(many.color[0::4]) / (64 * 48)
    assert mean8 == pytest.approx(mean1, rel=0.05)


def test_max_steps_clamped_with_a_warning(renderer):
    img = renderer.render(sphere_on_plane(), 16, 16, max_steps=5_000_000)
    assert img.warnings and "clamped to 10000" in img.warnings[0]


def test_bad_settings_are_clear(renderer):
    with pytest.raises(RenderError, match="max_distance must be at least"):
        renderer.render(sphere_on_plane(), 16, 16, max_distance=-1.0)
    with pytest.raises(RenderError, match="image size"):
        renderer.render(sphere_on_plane(), 0, 16)


def test_shader_compile_error_names_the_node(renderer, monkeypatch):
    import dataclasses
    bad = dataclasses.replace(CATALOG["torus"], glsl="fTorus({p} - {center}, {major_radius})")
    monkeypatch.setitem(CATALOG, "torus", bad)
    g = Graph()
    g.add("ball", "sphere")
    g.add("ring", "torus")
    g.output = g.add("u", "union", a="ball", b="ring")
    with pytest.raises(ShaderError) as e:
        renderer.render(g, 8, 8)
    assert e.value.node == "ring" and "ring" in str(e.value) and "\n" not in str(e.value)


def test_no_context_is_a_clear_error():
    with pytest.raises(GLUnavailable, match="no OpenGL 3.3 context"):
        Renderer(backend="nonexistent-backend")


def test_camera_matches_blender_projection():
    # lens 50 mm on a 36 mm sensor: the horizontal half angle is atan(18/50).
    cam = camera_mod.from_section({"location": [0, 0, 0], "rotation": [math.pi / 2, 0, 0]}, 1920, 1080)
    x = math.tan(math.atan(18 / 50)) * 10
    c = camera_mod.transform_point(cam.view_projection, (x, 10, 0))  # looking along +Y
    assert c[0] == pytest.approx(1.0) and c[1] == pytest.approx(0.0, abs=1e-9)
    # vertical fit on a portrait frame uses the sensor height... under AUTO the width spans the
    # larger side, here the height
    cam = camera_mod.from_section({"location": [0, 0, 0], "rotation": [math.pi / 2, 0, 0]}, 1080, 1920)
    c = camera_mod.transform_point(cam.view_projection, (0, 10, x))
    assert c[1] == pytest.approx(1.0)
    # shift_x 0.5 moves the frame by half its larger side
    cam = camera_mod.from_section({"location": [0, 0, 0], "rotation": [math.pi / 2, 0, 0], "shift_x": 0.5}, 1920, 1080)
    c = camera_mod.transform_point(cam.view_projection, (x, 10, 0))
    assert c[0] == pytest.approx(0.0, abs=1e-9)
    # orthographic: ortho_scale spans the larger side
    cam = camera_mod.from_section({"type": "orthographic", "ortho_scale": 4, "location": [0, -5, 0],
                                   "look_at": [0, 0, 0]}, 200, 100)
    c = camera_mod.transform_point(cam.view_projection, (2, 0, 1))
    assert c[0] == pytest.approx(1.0) and c[1] == pytest.approx(1.0)


def test_default_camera_frames_the_scene(renderer):
    g = Graph()
    g.add("b", "box", center=[10, 5, 2], half_size=[1, 1, 1])
    g.add("floor", "plane")
    g.output = g.add("u", "union", a="b", b="floor")
    img = renderer.render(g, 64, 48, ao=False, shadows="off", max_distance=1000)
    # the box fills a good part of the frame and is centred
    box_pixels = [(x, y) for y in range(48) for x in range(64)
                  if img.pixel(x, y, "normal_depth")[3] < 1e9 and abs(img.pixel(x, y, "normal_depth")[2]) < 0.99]
    assert len(box_pixels) > 0.1 * 64 * 48
    cx = sum(p[0] for p in box_pixels) / len(box_pixels)
    assert 20 < cx < 44


def test_ten_thousand_node_chain_is_reported_too_large_for_the_driver(renderer):
    g = Graph()
    prev = g.add("s0", "sphere")
    for i in range(1, 10000):
        prev = g.add(f"t{i}", "translate", shape=prev, offset=[0.0001, 0, 0])
    g.output = prev
    with pytest.raises(ShaderError, match="too large for this GPU driver") as e:
        renderer.render(g, 8, 8)
    assert "\n" not in str(e.value)


def test_bounding_volumes_are_safe_and_match_on_the_gpu():
    """With bounding volumes the field far from an expensive subtree is its box's distance:
    never more than the exact field, equal near the surface, and the GPU agrees with the CPU."""
    from sdf_nodes import demos
    g = demos.load("city")
    exact, bounded = Evaluator(g), Evaluator(g, bounds="boxes")
    rng = random.Random(4)
    pts = [(rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(0, 40)) for _ in range(300)]
    skipped = 0
    for p in pts:
        a, b = exact.distance(p), bounded.distance(p)
        assert b <= a + 1e-9, (p, a, b)
        if abs(a) < 0.5:
            assert b == pytest.approx(a), p
        skipped += b < a - 1e-6
    assert skipped > 30  # the boxes really stand in somewhere
    with Renderer(bounds="boxes") as r:
        gpu = r.probe(g, pts)
        assert " > sdf_params[" in codegen_source(g, "boxes") and " > sdf_params[" not in codegen_source(g, False)
    cpu = bounded.distances(pts)
    assert sum(not close(x, y) for x, y in zip(gpu, cpu)) <= 1


def codegen_source(g, bounds):
    from glsl.scene import codegen
    return codegen.generate(g, bounds=bounds).source


def test_neighbour_checked_repetition_evaluates_only_repeated_axes(renderer):
    g = Graph()
    g.add("c", "box", center=[0.8, 0, 0], half_size=[0.5, 0.2, 0.2])
    g.output = g.add("r", "repeat_neighbors", shape="c", period=[2, 3, 0])
    ev = Evaluator(g)
    # At most two candidate cells on each repeated axis, one on Z: 4, not 8.
    assert CATALOG["repeat_neighbors"].copies.layout(g.resolved("r"), g.bounds("c"))["rep_cells"] == 4
    pts = [(0.1 * i, -0.07 * i, 0.05 * i) for i in range(50)]
    assert all(close(a, b) for a, b in zip(renderer.probe(g, pts), ev.distances(pts)))



def test_a_second_renderer_in_the_same_thread_does_not_disturb_the_first(renderer):
    """moderngl does not switch contexts on its own: every Renderer call makes its context
    current, so another context made in between (a bake, a second renderer) changes nothing."""
    g = sphere_on_plane()
    before = renderer.render(g, 24, 16)
    other = Renderer()
    other.render(g, 8, 8)
    after = renderer.render(g, 24, 16)
    assert after.color == before.color
    other.release()
    assert renderer.render(g, 24, 16).color == before.color
    assert renderer.probe(g, [(0.0, 0.0, 3.0)])[0] == pytest.approx(1.0, abs=1e-5)


def test_renderer_attached_to_an_existing_context_leaves_it_alive():
    import moderngl
    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        r = Renderer(ctx=ctx)
        img = r.render(sphere_on_plane(), 16, 12)
        assert img.hit_fraction() > 0.2
        r.release()
        assert r.ctx is None
        ctx.__enter__()
        assert ctx.buffer(reserve=16).size == 16  # the context it was handed still works
    finally:
        ctx.release()

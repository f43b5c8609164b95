"""The benchmark package: the hand-written city shader stays the demo's scene (a benchmark of
generated against hand-written code means nothing if they draw different cities), the scale
scenes have the buildings they claim, and `python -m bench` writes its JSON."""
import json
import random

import pytest

from bench import bounds, city_speed, handwritten, interpreter as interpreter_bench, repetition, scale, seed_city
from bench.timing import image_diff
from glsl.scene import codegen
from glsl.render.renderer import GLSL_VERSION, shading_source
from sdf_nodes.evaluate import evaluate

from conftest import validate_glsl


def fragment(cells=None):
    """The fragment shader the renderer builds around the hand-written scene code."""
    return "\n".join([GLSL_VERSION, handwritten.handwritten_source(cells), shading_source()])


@pytest.mark.parametrize("cells", [None, 8])
def test_handwritten_city_passes_glslang(cells, tmp_path):
    ok, log = validate_glsl(fragment(cells), "frag", tmp_path)
    assert ok, log


def probe_points(n=1500, seed=7):
    """Points over a block and across its borders (the neighbour cells), and near every
    facade of every house, where the windows are."""
    rnd = random.Random(seed)
    pts = [(rnd.uniform(-40, 40), rnd.uniform(-40, 40), rnd.uniform(-1, 33)) for _ in range(n // 3)]
    g = handwritten.city()
    for node in ("a", "b", "c", "d"):
        P = g.nodes[node].params
        cx, cy, _ = P["center"]
        hw, hd = 0.5 * P["width"], 0.5 * P["depth"]
        top = P["storeys"] * P["storey_height"]
        for _ in range(n // 6):
            u, z, off = rnd.uniform(-1.1, 1.1), rnd.uniform(0, top + 1), rnd.uniform(-0.9, 0.9)
            side = rnd.choice((-1, 1))
            if rnd.random() < 0.5:
                pts.append((cx + u * hw, cy + side * (hd + off), z))
            else:
                pts.append((cx + side * (hw + off), cy + u * hd, z))
    return g, pts


@pytest.mark.gpu
def test_handwritten_city_is_the_demo(renderer):
    """Distance and colour at points over the city, then the picture: the hand-written shader
    against the generated one. Fails when either demos/city.json or the shader changes alone."""
    g, pts = probe_points()
    gen_d, gen_m = renderer.probe(g, pts, with_material=True)
    for cells in (None, 8):
        src = handwritten.handwritten_source(cells)
        d, m = renderer.probe(g, pts, with_material=True, scene_source=src)
        worst = max(abs(a - b) for a, b in zip(gen_d, d))
        assert worst < 1e-5, f"distances differ by {worst} m"
        bad = [i for i, (a, b) in enumerate(zip(gen_m, m)) if max(abs(x - y) for x, y in zip(a[1:], b[1:])) > 1e-6]
        assert len(bad) <= len(pts) // 500, f"colours differ at {len(bad)} points, e.g. {pts[bad[0]]}"
    a = renderer.render(g, 48, 27)
    b = renderer.render(g, 48, 27, scene_source=handwritten.handwritten_source())
    mean, worst, off = image_diff(a, b)
    assert mean < handwritten.SAME_MEAN_255 and off == 0, (mean, worst, off)


def test_scale_scenes_have_their_buildings():
    f, g = scale.flat(4, 2), scale.growing(4, 2)
    assert sum(n.type == "building" for n in g.nodes.values()) == 8
    assert f.nodes["grid"].params["count"] == [4, 2, 1]
    # Flat: the shader text does not depend on N; growing: it does.
    assert codegen.generate(scale.flat(1, 1)).source == codegen.generate(scale.flat(64, 64)).source
    assert len(codegen.generate(g).source) > len(codegen.generate(scale.growing(2, 1)).source)
    # The same city both ways (CPU evaluation), in and between the houses.
    rnd = random.Random(3)
    pts = [(rnd.uniform(-40, 40), rnd.uniform(-20, 20), rnd.uniform(0, 16)) for _ in range(200)]
    for a, b in zip(evaluate(f, pts), evaluate(g, pts)):
        assert abs(a - b) < 1e-9


@pytest.mark.gpu
def test_bench_compilation_writes_json(tmp_path, run_cli):
    out = tmp_path / "bench.json"
    r = run_cli("bench", "--only", "compilation", "-o", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["machine"]["gl_renderer"] and data["machine"]["shader_cache"] == "off"
    (res,) = data["results"]
    assert res["name"] == "compilation" and [row["nodes"] for row in res["rows"]] == [10, 100, 1000]
    assert all(row["driver_compile_link_ms"] > 0 for row in res["rows"])


@pytest.mark.gpu
def test_repetition_bench_compares_the_same_city(renderer):
    res = repetition.run(renderer, size=(32, 18), repeats=1, progress=lambda m: None)
    assert {(r["path"], r["variant"]) for r in res["rows"]} == {(p, m) for p in ("live", "final") for m in repetition.MODES}
    assert res["same_image"] and all(r["steps"] > 0 for r in res["rows"])


def test_bounds_bench_compares_the_same_pictures(renderer):
    res = bounds.run(renderer, size=(32, 18), repeats=1, progress=lambda m: None, paths=("live",), only=("city",),
                     compile_times=False)
    assert {(r["scene"], r["variant"]) for r in res["rows"]} == {("city", m) for m in bounds.MODES}
    rows = {r["variant"]: r for r in res["rows"]}
    assert rows["unions"]["same_image"] and rows["all"]["same_image"]


def test_interpreter_bench_draws_the_edit_without_a_compile_and_the_same_picture(renderer):
    res = interpreter_bench.run(renderer, edit_size=(16, 9), frame_size=(32, 18), repeats=1, progress=lambda m: None)
    assert res["compiles_per_interpreted_edit"] == 0 and res["compiles_per_recompile"] == 1
    assert res["same_picture_mean_difference"] < 0.01


@pytest.mark.parametrize("variant", ["handwritten", "generated"])
def test_seed_city_twin_passes_glslang(variant, tmp_path):
    src = seed_city.handwritten_source() if variant == "handwritten" else codegen.generate(seed_city.city()).source
    ok, log = validate_glsl("\n".join([GLSL_VERSION, src, shading_source()]), "frag", tmp_path)
    assert ok, log


@pytest.mark.gpu
def test_seed_city_twin_is_the_demo(renderer):
    """The hand-written seed city against the generated one, distance and colour at points over
    its lots, their borders and the facades, then the bench's pictures at a tiny size."""
    g = seed_city.city()
    P = g.nodes["building"].params
    rnd = random.Random(11)
    pts = [(rnd.uniform(-30, 30), rnd.uniform(-30, 30), rnd.uniform(-1, 15)) for _ in range(600)]
    for _ in range(900):  # near the facades, where the windows and the rooms are
        u, z, off, side = rnd.uniform(-1.1, 1.1), rnd.uniform(0, 13), rnd.uniform(-0.9, 0.9), rnd.choice((-1, 1))
        x, y = (u * P["width"] / 2, side * (P["depth"] / 2 + off)) if rnd.random() < 0.5 else \
            (side * (P["width"] / 2 + off), u * P["depth"] / 2)
        pts.append((x + 14.0 * rnd.randint(-2, 2), y + 10.0 * rnd.randint(-2, 2), z))
    gen_d, gen_m = renderer.probe(g, pts, with_material=True)
    d, m = renderer.probe(g, pts, with_material=True, scene_source=seed_city.handwritten_source())
    worst = max(abs(a - b) for a, b in zip(gen_d, d))
    assert worst < 1e-5, f"distances differ by {worst} m"
    bad = [i for i, (a, b) in enumerate(zip(gen_m, m)) if max(abs(x - y) for x, y in zip(a[1:], b[1:])) > 1e-6]
    assert len(bad) <= len(pts) // 500, f"colours differ at {len(bad)} points, e.g. {pts[bad[0]]}"
    res = seed_city.run(renderer, size=(32, 18), repeats=1, progress=lambda msg: None, compile_times=False)
    assert {r["variant"] for r in res["rows"]} == {"generated_final", "generated_live", "handwritten", "searched_final"}
    assert res["same_image"] and all(r["steps"] > 0 for r in res["rows"])


@pytest.mark.gpu
def test_city_speed_bench_compares_the_same_city(renderer):
    res = city_speed.run(renderer, size=(32, 18), repeats=1, progress=lambda msg: None)
    rows = {(r["path"], r["variant"]): r for r in res["rows"]}
    assert set(rows) == {(p, v) for p, vs in city_speed.configs(renderer).items() for v in vs}
    assert rows["live", "today"]["copies"] == "previous" and rows["live", "today"]["params"] == "block"
    assert not rows["live", "today"]["clearance"] and rows["live", "clearance"]["clearance"]
    assert rows["live", "new_rest"]["params"] == "constants" and rows["live", "new_rest"]["copies"] == renderer.copies
    assert res["same_image"] and all(r["steps"] > 0 for r in res["rows"])
    assert all(res[f"{p}_{t}"] > 0 for p in ("live", "final") for t in ("repetition", "bounds", "clearance"))

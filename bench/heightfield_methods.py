"""5. Heightfields: the methods side by side, texture lookups per pixel, error and time. Aim
for cone stepping: a third of the lookups of increments plus bisection, or fewer, at equal
maximum error. `run()` is its row in `make bench`; by hand:

    python -m bench.heightfield_methods [SCENE.json] [--size 320x180] [--json]

For each traversal method (sphere, bisection, cone, relaxed_cone) of the scene's first
heightfield (default: a built-in terrain) this measures, on the same camera rays:

  trace   the method's own search alone (bench/shaders/heightfield_trace.glsl runs the scene's ray
          hooks per pixel): height and cone lookups per pixel, the largest and mean distance
          along the ray between its hits and a reference's (bisection with 1/20-spacing steps
          and 30 halvings), the pixels where it found another surface (a miss for a hit or the
          other way, or a hit more than a grid spacing off: a crest stepped over, or grazed and
          taken for a hit), and the time of the pass
  frame   a whole beauty frame through the renderer's shader (the method's search, the
          marcher's remaining steps, normals, AO, shadow feelers): lookups per pixel and time

A lookup is one bilinear height or one cone-ratio read (four texelFetch each here; one filtered
fetch on hardware that filters). `bench()` returns the numbers as a dict for the benchmark
that compares methods at equal maximum error; `trace_rays()` traces arbitrary rays (tests).
"""
import argparse
import json
import math
import os
import sys
import time
from array import array

from glsl.render import camera as camera_mod
from glsl.scene import codegen, library
from glsl._siblings import sdf_nodes
from glsl.cli_common import parse_size
from glsl.render.renderer import GLSL_VERSION, SHADING_FILES, Renderer, settings_source, render_settings, scene_camera

TRACE_SHADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders", "heightfield_trace.glsl")
METHODS = ("sphere", "bisection", "cone", "relaxed_cone")
REFERENCE = {"method": "bisection", "step_texels": 0.05, "refine_steps": 30, "max_steps": 100000}
COUNTING = "#define SDF_COUNT_FETCHES 1\n#define SDF_TRACE_SPHERE 1\nint sdfFetches = 0;"


def _read_trace():
    with open(TRACE_SHADER, encoding="utf-8") as f:
        return f.read()


def heightfield_nodes(graph):
    return [n for n in graph.reachable() if graph.nodes[n].type == "heightfield"]


def demo_graph():
    """A terrain with a ridge and valleys, seen at a low angle: many grazing rays."""
    g = sdf_nodes.Graph()
    g.output = g.add("terrain", "heightfield", source="ridges", frequency=2.0, octaves=5, resolution=256,
                     size=[8.0, 8.0, 1.0], height=1.5, color=[0.5, 0.45, 0.35])
    g.sections["camera"] = {"location": [6.0, -7.0, 3.2], "look_at": [0.0, 0.0, 0.4], "lens": 35}
    return g


def _resolved(graph, node):
    P = sdf_nodes.catalog.CATALOG["heightfield"].resolve(graph.nodes[node].params)
    return P, sdf_nodes.height_grid.grid_for(P, graph.base_dir, node)


def _spacing(graph, node):
    P, grid = _resolved(graph, node)
    return min(grid.spacing(P.size))


def _surface_check(graph, node, spacing):
    """A search that ran out of steps returns how far the ray is known to be free, which is no
    hit: results are kept as hits only where the point lies on the surface (within a quarter
    of a spacing vertically: a bisected bracket ends far nearer) or on the box's walls."""
    P, grid = _resolved(graph, node)

    def check(rays, results):
        out = []
        for (o, d), (t, lookups) in zip(rays, results):
            if t is not None:
                q = [o[i] + d[i] * t - P.center[i] for i in range(3)]
                gap = q[2] - (P.offset + P.height * grid.sample(*grid.texel_coords(q[0], q[1], P.size)))
                wall = P.outside == "open" and max(abs(q[0]) / P.size[0], abs(q[1]) / P.size[1]) > 0.5 - 1e-4
                if abs(gap) > 0.25 * spacing and not (wall and gap < 0):
                    t = None
            out.append((t, lookups))
        return out
    return check


def with_method(graph, node, method, **params):
    g = graph.copy()
    g.nodes[node].params.update(method=method, **params)
    return g


def _trace_program(renderer, graph):
    graph.check()
    compiled = codegen.generate(graph, params="block")
    if not compiled.ray_nodes:
        raise ValueError("the scene has no heightfield that camera rays reach directly (under "
                         "unions and intersections only)")
    source = "\n".join([GLSL_VERSION, COUNTING, compiled.source, _read_trace()])
    prog, vao = renderer._program(source, compiled)
    return compiled, prog, vao


def trace_rays(renderer, graph, rays, t_max=1000.0, timing=None):
    """[(t or None, lookups)] for rays [(origin, unit direction)]: what the first ray-hooked
    heightfield's method finds along each, as march() would start from."""
    compiled, prog, vao = _trace_program(renderer, graph)
    n = len(rays)
    if n == 0:
        return []
    width = min(n, 1024)
    height = (n + width - 1) // width
    origins = array("f", bytes(16 * width * height))
    dirs = array("f", bytes(16 * width * height))
    for i, (o, d) in enumerate(rays):
        origins[4 * i:4 * i + 3] = array("f", [float(x) for x in o])
        dirs[4 * i:4 * i + 3] = array("f", [float(x) for x in d])
    ctx, mgl = renderer.ctx, renderer._moderngl
    textures = [ctx.texture((width, height), 4, data=a.tobytes(), dtype="f4") for a in (origins, dirs)]
    try:
        for t in textures:
            t.filter = (mgl.NEAREST, mgl.NEAREST)
        renderer._upload_params(compiled)
        renderer._bind_textures(prog, compiled, graph)
        # Units past the scene's textures: the heightfield's own start at 1.
        unit = 1 + len(compiled.textures)
        for name, tex, u in (("uRayOrigins", textures[0], unit), ("uRayDirections", textures[1], unit + 1)):
            tex.use(location=u)
            if name in prog:
                prog[name].value = u
        if "uTMax" in prog:
            prog["uTMax"].value = float(t_max)
        fbo = renderer._framebuffer(width, height, 1)
        fbo.use()
        ctx.viewport = (0, 0, width, height)
        ctx.finish()
        start = time.perf_counter()
        vao.render(mode=mgl.TRIANGLES, vertices=3)
        ctx.finish()
        if timing is not None:
            timing.append(time.perf_counter() - start)
        out = array("f")
        out.frombytes(fbo.read(components=4, dtype="f4", attachment=0))
    finally:
        for t in textures:
            t.release()
    return [(out[4 * i] if out[4 * i] >= 0.0 else None, int(out[4 * i + 1])) for i in range(n)]


def camera_rays(graph, width, height):
    """The centre ray of every pixel, bottom row first, as the renderer casts them."""
    cam = scene_camera(graph, width, height)
    inv = camera_mod.invert(cam.view_projection)
    rays = []
    for y in range(height):
        for x in range(width):
            ndc = ((x + 0.5) / width * 2 - 1, (y + 0.5) / height * 2 - 1)
            near = camera_mod.transform_point(inv, (ndc[0], ndc[1], -1.0))
            far = camera_mod.transform_point(inv, (ndc[0], ndc[1], 1.0))
            d = tuple(b - a for a, b in zip(near, far))
            L = math.sqrt(sum(v * v for v in d))
            rays.append((near, tuple(v / L for v in d)))
    return rays


def frame(renderer, graph, width, height, count=True, **overrides):
    """Draw one whole frame with the renderer's shader; with count, one that also counts
    lookups per pixel (returned as a list). Returns (seconds, lookups or None)."""
    settings, _ = render_settings(graph, **overrides)
    compiled, source = renderer.compile(graph)
    if count:
        # The renderer's fragment shader, its main renamed, called from a main that adds the
        # pixel's lookups to the colour's alpha (otherwise 1).
        shading = [settings_source(), *(library.read(f) for f in SHADING_FILES)]
        source = "\n".join([GLSL_VERSION, COUNTING, compiled.source, *shading[:-1],
                            "#define main sdfRaymarchMain", shading[-1], "#undef main",
                            "void main() {\n    sdfFetches = 0;\n    sdfRaymarchMain();\n"
                            "    outColor.a = float(sdfFetches);\n}\n"])
    prog, vao = renderer._program(source, compiled)
    cam = scene_camera(graph, width, height)
    renderer._upload_params(compiled)
    renderer._bind_textures(prog, compiled, graph)
    renderer._set_uniforms(prog, settings, cam, width, height, graph)
    fbo = renderer._framebuffer(width, height, 3)
    fbo.use()
    renderer.ctx.viewport = (0, 0, width, height)
    prog["uTileOffset"].value = (0.0, 0.0)
    renderer.ctx.finish()
    start = time.perf_counter()
    vao.render(mode=renderer._moderngl.TRIANGLES, vertices=3)
    renderer.ctx.finish()
    seconds = time.perf_counter() - start
    if not count:
        return seconds, None
    data = array("f")
    data.frombytes(fbo.read(components=4, dtype="f4", attachment=0))
    return seconds, list(data[3::4])


def bench(graph=None, width=320, height=180, methods=METHODS, params=None, repeats=3, renderer=None,
          **overrides):
    """{method: numbers} for the first heightfield of graph (default demo_graph()). params:
    {method: {param: value}} for each method's settings (step_texels, tolerance, ...);
    overrides: render settings for the frames (shadows="off", ...)."""
    graph = graph or demo_graph()
    own = renderer is None
    r = renderer or Renderer()
    try:
        node = heightfield_nodes(graph)[0]
        spacing = _spacing(graph, node)
        rays = camera_rays(graph, width, height)
        surface = _surface_check(graph, node, spacing)
        ref = surface(rays, trace_rays(r, with_method(graph, node, **REFERENCE), rays))
        results = {}
        for m in methods:
            g = with_method(graph, node, m, **((params or {}).get(m, {})))
            trace_rays(r, g, rays[:64])  # the first call compiles and uploads (cone maps)
            times = []
            for _ in range(repeats):
                got = trace_rays(r, g, rays, timing=times)
            got = surface(rays, got)
            # A ray that misses where the reference hits (or the other way), or hits more than a
            # grid spacing away, found another surface (a crest it stepped over, or grazed and
            # took for a hit): it is counted, not averaged into the error of the others.
            wrong, errors = 0, []
            for a, b in zip(got, ref):
                if (a[0] is None) != (b[0] is None) or (a[0] is not None and abs(a[0] - b[0]) > spacing):
                    wrong += 1
                elif a[0] is not None:
                    errors.append(abs(a[0] - b[0]))
            frame(r, g, width, height, count=False, **overrides)
            frame_times = [frame(r, g, width, height, count=False, **overrides)[0] for _ in range(repeats)]
            _, lookups = frame(r, g, width, height, **overrides)
            n = width * height
            results[m] = {
                "trace_lookups_per_pixel": sum(f for _, f in got) / n,
                "trace_max_error": max(errors, default=0.0),
                "trace_p99_error": _percentile(errors, 0.99),
                "trace_median_error": _percentile(errors, 0.5),
                "trace_wrong_pixels": wrong,  # of hit_pixels (the reference's)
                "trace_ms": 1000.0 * min(times),
                "frame_lookups_per_pixel": sum(lookups) / n,
                "frame_ms": 1000.0 * min(frame_times),
            }
        results["_setup"] = {"size": [width, height], "device": r.device, "node": node, "spacing": spacing,
                             "hit_pixels": sum(1 for t, _ in ref if t is not None)}
        return results
    finally:
        if own:
            r.release()


def _percentile(values, q):
    if not values:
        return 0.0
    ordered = sorted(values)
    return ordered[min(int(q * len(ordered)), len(ordered) - 1)]


SIZE = (160, 90)


def run(renderer, progress=print):
    progress("heightfield methods on the terrain demo")
    res = bench(width=SIZE[0], height=SIZE[1], repeats=2, renderer=renderer)
    setup = res.pop("_setup")
    rows = []
    for method, r in res.items():
        rows.append({"method": method, "lookups_per_pixel": r["trace_lookups_per_pixel"],
                     "p99_error_m": r["trace_p99_error"], "wrong_pixels": r["trace_wrong_pixels"],
                     "frame_ms": r["frame_ms"]})
    base = res["bisection"]["trace_lookups_per_pixel"]
    cone = res["cone"]["trace_lookups_per_pixel"]
    return {"name": "heightfield", "size": f"{SIZE[0]}x{SIZE[1]}", "grid_spacing_m": setup["spacing"],
            "hit_pixels": setup["hit_pixels"], "rows": rows,
            "cone_over_bisection_lookups": cone / base,
            "cone_over_bisection_frame_time": res["cone"]["frame_ms"] / res["bisection"]["frame_ms"],
            "aim": "cone stepping at most a third of the lookups of increments plus bisection",
            "met": cone <= base / 3 and res["cone"]["trace_p99_error"] <= res["bisection"]["trace_p99_error"]}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bench.heightfield_methods", description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", help="scene file (default: a built-in terrain)")
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON")
    ap.add_argument("--set", action="append", default=[], metavar="METHOD.PARAM=VALUE",
                    help="a method's setting, e.g. bisection.step_texels=0.25 (repeatable)")
    args = ap.parse_args(argv)
    w, h = parse_size(args.size)
    graph = sdf_nodes.Graph.load(args.scene).check() if args.scene else None
    params = {}
    for item in args.set:
        try:
            key, value = item.split("=", 1)
            method, name = key.split(".", 1)
            params.setdefault(method, {})[name] = float(value) if "." in value or "e" in value else int(value)
        except ValueError:
            ap.error(f"--set {item!r}: expected METHOD.PARAM=VALUE")
    res = bench(graph, w, h, repeats=args.repeats, params=params)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    setup = res.pop("_setup")
    print(f"{setup['size'][0]}x{setup['size'][1]} on {setup['device']}, node '{setup['node']}', "
          f"{setup['hit_pixels']} pixels hit")
    print(f"{'method':<14}{'trace lookups/px':>17}{'median err':>12}{'p99 err':>10}{'max err':>10}"
          f"{'wrong px':>10}{'trace ms':>10}{'frame lookups/px':>18}{'frame ms':>10}")
    for m, v in res.items():
        print(f"{m:<14}{v['trace_lookups_per_pixel']:>17.1f}{v['trace_median_error']:>12.1e}"
              f"{v['trace_p99_error']:>10.1e}{v['trace_max_error']:>10.1e}{v['trace_wrong_pixels']:>10d}"
              f"{v['trace_ms']:>10.1f}{v['frame_lookups_per_pixel']:>18.1f}{v['frame_ms']:>10.1f}")
    print(f"errors in metres along the ray against the reference; wrong: another surface found "
          f"(a miss, or more than one spacing = {setup['spacing']:.3g} m off)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

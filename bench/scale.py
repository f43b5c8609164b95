"""7. Scale: frame time against the number of buildings, for the same city built two ways.
  flat     one building under a repeat_limited node, count = (nx, ny, 1): exactly N buildings
           from a shader whose size does not depend on N;
  growing  N building nodes in a balanced tree of unions: the shader carries every building,
           and each step of every ray measures all of them.
Both give the same geometry at each N (the images are compared), framed whole by the default
camera, so flat and growing are timed side by side on the same picture.

The growing series stops at two walls, and says which: the compile time (llvmpipe compiles
large shaders slowly, growing faster than N) and the driver's uniform-block limit (every
building's parameters live in one block; GL_MAX_UNIFORM_BLOCK_SIZE is 64 KiB on llvmpipe),
which the renderer reports as a ShaderError before compiling."""
from glsl.scene import codegen
from glsl.render.renderer import ShaderError
from sdf_nodes import Graph

from .timing import cold_compile, image_diff, side_by_side_frames

SIZE = (160, 90)
PERIOD = 16.0                      # one building per 16 m cell: 6 m streets
GRIDS = [(1, 1), (2, 2), (4, 4), (8, 4), (8, 8), (16, 16), (32, 32), (64, 64)]
COMPILE_CAP_S = 60.0
# One building, the city's ochre house without its stairwell: 4 storeys, 4 x 4 arched windows.
HOUSE = dict(width=10.0, depth=10.0, storeys=4, storey_height=3.3, windows_x=4, windows_y=4,
             window_width=1.0, window_height=1.8, arch=1.0, color=[0.8, 0.6, 0.35],
             interior_color=[0.2, 0.16, 0.12])


def _finish(g, top, nx, ny):
    g.add("ground", "plane", color=[0.16, 0.16, 0.17])
    g.output = g.add("scene", "union", a=top, b="ground")
    # The city demo's shading; rays long enough to cross the framed city from the camera.
    g.sections["render"] = {"ao": True, "shadows": "soft", "max_steps": 512,
                            "max_distance": 8.0 * PERIOD * max(nx, ny) + 200.0,
                            "sun_direction": [0.55, -0.35, 0.62]}
    g.check()
    return g


def flat(nx, ny):
    g = Graph()
    g.add("house", "building", **HOUSE)
    g.add("grid", "repeat_limited", shape="house", period=[PERIOD, PERIOD, 0.0], count=[nx, ny, 1])
    return _finish(g, "grid", nx, ny)


def growing(nx, ny):
    g = Graph()
    ox, oy = 0.5 * (nx - 1), 0.5 * (ny - 1)
    level = [g.add(f"h{j}_{i}", "building", **{**HOUSE, "center": [(i - ox) * PERIOD, (j - oy) * PERIOD, 0.0]})
             for j in range(ny) for i in range(nx)]
    k = 0
    while len(level) > 1:  # pairs of pairs: a balanced tree, depth log2(N)
        nxt = []
        for a in range(0, len(level) - 1, 2):
            nxt.append(g.add(f"u{k}", "union", a=level[a], b=level[a + 1]))
            k += 1
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    return _finish(g, level[0], nx, ny)


def driver_limit(renderer):
    """The most explicit buildings whose parameters fit the driver's uniform block."""
    one, two = (codegen.generate(growing(n, 1)).block_size for n in (1, 2))
    per, base = two - one, 2 * one - two
    limit_slots = int(renderer.ctx.info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384)) // 16
    n = (limit_slots - base) // per
    for m, fits in ((n, True), (n + 1, False)):  # confirm with the renderer's own check
        try:
            renderer._check_limits(codegen.generate(growing(m, 1)))
            ok = True
        except ShaderError:
            ok = False
        assert ok == fits, f"uniform-block limit not at {n} buildings"
    return {"max_explicit_buildings": n, "slots_per_building": per,
            "block_limit_kib": 16 * limit_slots / 1024}


def run(renderer, size=SIZE, grids=GRIDS, repeats=3, compile_cap_s=COMPILE_CAP_S, progress=print):
    w, h = size
    rows = []
    last = None            # (N, seconds) of the last growing shader compiled
    stops = {}             # "driver_limit" / "compile_cap" -> what happened, first N
    # One building, timed in every round too: flat(N) / flat(1) is then a ratio measured side
    # by side even where no growing shader runs beside it.
    one = flat(1, 1)
    for nx, ny in grids:
        n = nx * ny
        f = flat(nx, ny)
        row = {"buildings": n, "flat_compile_s": cold_compile(renderer, f),
               "flat_glsl_kb": len(codegen.generate(f).source) / 1024}
        g = growing(nx, ny)
        compiled = codegen.generate(g)
        row["growing_glsl_kb"] = len(compiled.source) / 1024
        row["growing_block_kib"] = 16 * compiled.block_size / 1024
        skip = None
        try:
            renderer._check_limits(compiled)
        except ShaderError as e:
            skip = "over the driver's uniform-block limit"
            stops.setdefault("driver_limit", f"at {n} buildings: {e}")
        if skip is None and "compile_cap" in stops:
            skip = "compile cap"
        if skip is None and last is not None:
            # A compile cannot be interrupted: grow the last one's time quadratically (llvmpipe
            # grows faster than linearly here) and do not start one that would pass the cap.
            predicted = last[1] * (n / last[0]) ** 2
            if predicted > compile_cap_s:
                skip = "compile cap"
                stops["compile_cap"] = (f"at {n} buildings: {last[1]:.1f} s at {last[0]} extrapolates "
                                        f"(quadratically) to {predicted:.0f} s > {compile_cap_s:.0f} s")
        variants = {"flat_1": lambda: renderer.render(one, w, h), "flat": lambda: renderer.render(f, w, h)}
        if skip is None:
            progress(f"scale: compiling {n} explicit buildings")
            row["growing_compile_s"] = cold_compile(renderer, g)
            last = (n, row["growing_compile_s"])
            if row["growing_compile_s"] > compile_cap_s:
                stops["compile_cap"] = f"after {n} buildings: {last[1]:.0f} s > {compile_cap_s:.0f} s"
            variants["growing"] = lambda: renderer.render(g, w, h)
        else:
            row["growing"] = skip
        t = side_by_side_frames(variants, repeats=repeats)
        row["flat_frame_ms"] = 1000 * t["flat"]["frame"]
        row["flat_steps"] = t["flat"]["image"].mean_steps()
        row["flat_over_flat_1"] = t["flat"]["frame"] / t["flat_1"]["frame"]
        if "growing" in t:
            row["growing_frame_ms"] = 1000 * t["growing"]["frame"]
            row["growing_steps"] = t["growing"]["image"].mean_steps()
            row["ratio_growing_over_flat"] = t["growing"]["frame"] / t["flat"]["frame"]
            row["mean_abs_diff_255"] = image_diff(t["flat"]["image"], t["growing"]["image"])[0]
        rows.append(row)
        progress("scale: " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                                       for k, v in row.items()))
    return {"name": "scale", "size": f"{w}x{h}", "period_m": PERIOD, "compile_cap_s": compile_cap_s,
            "growing_compile_cap": stops.get("compile_cap", "not reached"),
            "growing_driver_limit": stops.get("driver_limit", "not reached"),
            **driver_limit(renderer),
            "rows": rows,
            "aim": "flat: frame time independent of N; growing: where it stops, and why",
            "met": "-"}

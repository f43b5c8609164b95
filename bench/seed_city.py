"""Issue 17: a seed-style city from nodes against its hand-written GLSL twin. The lecture's last
picture (demos/seed/10-repeating-two-axes.json: one `building` node, windows with round tops,
four storeys with a stairwell, under a `repeat` in X and Y, on a ground plane) as the renderer
generates it, against bench/handwritten/seed_city.glsl, the same scene typed out in the seed
shader's style (pos.xy = frac(pos.xy), then one building), both through the renderer's own
shading (raymarch.glsl, main_renderer.glsl) with the same settings and camera.

  generated_final  the generated text with the numbers folded in (codegen "constants"): what
                   final renders run on llvmpipe (aim: at most 1.1x the hand-written frame)
  generated_live   the generated code reading its numbers from the uniform block: what a live
                   viewport frame runs (aim: at most 1.5x)
  handwritten      the twin (constants, as a hand-writer types them)
  searched_final   diagnostic: the same city with the building 1 um off its lot's centre, so that
                   the generator cannot prove the own copy the nearest and folds the search of
                   the neighbours' boxes (sdf_nodes/repetition.py) into the shader: what the
                   final path ran before it evaluated a centred symmetric shape's own copy alone
                   (searched_final / generated_final is the factor of that specialisation)

The pictures must be the same (mean difference under 1/255)."""
import os

from glsl.scene import codegen
from sdf_nodes import Graph

from .scenes import ROOT
from .timing import cold_compile, image_diff, side_by_side_frames

SIZE = (640, 360)
SCENE = os.path.join(ROOT, "demos", "seed", "10-repeating-two-axes.json")
SHADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "handwritten", "seed_city.glsl")
SAME_MEAN_255 = 1.0  # the "same picture": a mean difference under one grey level
AIM_FINAL, AIM_LIVE = 1.1, 1.5


def city():
    g = Graph.load(SCENE)
    g.check()
    return g


def handwritten_source():
    with open(SHADER, encoding="utf-8") as f:
        return f.read()


def off_centre(graph, offset=1e-6):
    """The city with its building `offset` metres off its lot's centre along X: below float32's
    resolution at the city's coordinates, enough to defeat the proof that the own copy is the
    nearest (glsl/scene/codegen.py _own_copy_nearest)."""
    g = graph.copy()
    c = list(g.nodes["building"].params.get("center", (0.0, 0.0, 0.0)))
    g.nodes["building"].params["center"] = [c[0] + offset, c[1], c[2]]
    return g.check()


def variants(renderer, graph):
    """{name: (scene_source or None, interactive)}; None: the renderer's own generated code."""
    def folded(g):
        return codegen.generate(g, params="constants", bounds=renderer.bounds, copies=renderer.copies).source
    return {
        "generated_final": (folded(graph), False),
        "generated_live": (None, True),
        "handwritten": (handwritten_source(), False),
        "searched_final": (folded(off_centre(graph)), False),
    }


def run(renderer, size=SIZE, repeats=5, progress=print, compile_times=True):
    w, h = size
    graph = city()
    srcs = variants(renderer, graph)
    compile_s = {}
    for name, (src, _) in srcs.items():
        compile_s[name] = cold_compile(renderer, graph, src) if compile_times else None
        progress(f"seed city: {name} compiled")
    progress(f"seed city: timing {len(srcs)} variants at {w}x{h}, {repeats} rounds")
    t = side_by_side_frames({name: (lambda s=src, i=live: renderer.render(graph, w, h, scene_source=s, interactive=i))
                             for name, (src, live) in srcs.items()}, repeats=repeats)
    hand = t["handwritten"]
    rows = []
    for name in srcs:
        r = t[name]
        mean, worst, off = image_diff(hand["image"], r["image"])
        rows.append({"variant": name, "frame_ms": 1000 * r["frame"], "call_ms": 1000 * r["call"],
                     "over_handwritten": r["frame"] / hand["frame"], "compile_s": compile_s[name],
                     "steps": r["image"].mean_steps(), "mean_abs_diff_255": mean, "max_diff_255": worst,
                     "pixels_off": off, "same_image": mean < SAME_MEAN_255})
    final = t["generated_final"]["frame"] / hand["frame"]
    live = t["generated_live"]["frame"] / hand["frame"]
    same = all(r["same_image"] for r in rows)
    return {"name": "seed_city", "scene": os.path.relpath(SCENE, ROOT), "size": f"{w}x{h}",
            "device": renderer.device, "bounds": renderer.bounds, "copies": renderer.copies,
            "ratio_final_over_handwritten": final, "ratio_live_over_handwritten": live,
            "factor_uniform_block": t["generated_live"]["frame"] / t["generated_final"]["frame"],
            "factor_own_copy_alone": t["searched_final"]["frame"] / t["generated_final"]["frame"],
            "same_image": same, "max_mean_abs_diff_255": max(r["mean_abs_diff_255"] for r in rows),
            "rows": rows,
            "aim": f"generated / hand-written <= {AIM_FINAL} final (folded), <= {AIM_LIVE} live (block), same picture",
            "met": same and final <= AIM_FINAL and live <= AIM_LIVE}

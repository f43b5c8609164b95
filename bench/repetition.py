"""Issue 17: repetition that evaluates one cell where one suffices. The city demo (its 24 m block
repeated every 34 m in X and Y by a repeat_neighbors node) rendered three ways, side by side, on
the live path (interactive: parameters in the uniform block) and the final path (what F12 and
the CLI run: on a software rasteriser the parameters folded into the text):

  previous  the code before: the own and the nearest neighbour cell on each axis, four
            evaluations of the block at every step (codegen copies="previous", which generates
            that shader byte for byte)
  all       the new search's every candidate, in index order: for the city the same four cells,
            through the new functions (the neighbour-checked reference)
  lazy      what the renderer runs now: the own cell, and a neighbour only where its bounding
            box is nearer than the best distance so far (sdf_nodes/repetition.py)

previous / lazy is the factor of the repetition technique alone (everything else is the same);
previous / all and all / lazy split it into the rewritten functions and the laziness. The
pictures must be the same (mean difference under 1/255)."""
import os

from glsl.scene import codegen
from glsl.render.renderer import FOLD_MIN_PIXELS, Renderer
from sdf_nodes import Graph

from .scenes import ROOT
from .timing import cold_compile, image_diff, side_by_side_frames

SIZE = (640, 360)
CITY = os.path.join(ROOT, "demos", "city.json")
MODES = ("previous", "all", "lazy")
SAME_MEAN_255 = 1.0  # the "same picture": a mean difference under one grey level


def run(renderer, size=SIZE, repeats=3, progress=print):
    w, h = size
    graph = Graph.load(CITY)
    graph.check()
    # The modes share the bench's context: each renderer only generates its own code.
    renderers = {m: renderer if m == "lazy" else Renderer(ctx=renderer.ctx, copies=m) for m in MODES}
    final_folds = renderer.fold and w * h >= FOLD_MIN_PIXELS
    try:
        compile_s = {}
        for m, r in renderers.items():
            folded = codegen.generate(graph, params="constants", copies=m).source
            compile_s[m] = (cold_compile(r, graph), cold_compile(r, graph, folded) if final_folds else None)
            progress(f"repetition: {m} compiled")
        variants = {}
        for m, r in renderers.items():
            variants[f"live_{m}"] = lambda r=r: r.render(graph, w, h, interactive=True)
            variants[f"final_{m}"] = lambda r=r: r.render(graph, w, h)
        progress(f"repetition: timing {len(variants)} variants at {w}x{h}, {repeats} rounds")
        t = side_by_side_frames(variants, repeats=repeats)
    finally:
        for m, r in renderers.items():
            if r is not renderer:
                r.release()  # its objects; the context is the bench's
    rows, res = [], {}
    for path in ("live", "final"):
        ref = t[f"{path}_previous"]
        for m in MODES:
            r = t[f"{path}_{m}"]
            mean, worst, off = image_diff(ref["image"], r["image"])
            rows.append({"path": path, "variant": m, "frame_ms": 1000 * r["frame"], "call_ms": 1000 * r["call"],
                         "previous_over_this": ref["frame"] / r["frame"],
                         "compile_s": compile_s[m][0 if path == "live" else 1],
                         "steps": r["image"].mean_steps(), "mean_abs_diff_255": mean, "max_diff_255": worst,
                         "pixels_off": off, "same_image": mean < SAME_MEAN_255})
        res[f"factor_{path}"] = ref["frame"] / t[f"{path}_lazy"]["frame"]
        res[f"factor_{path}_functions"] = ref["frame"] / t[f"{path}_all"]["frame"]
        res[f"factor_{path}_laziness"] = t[f"{path}_all"]["frame"] / t[f"{path}_lazy"]["frame"]
    same = all(r["same_image"] for r in rows)
    return {"name": "repetition", "scene": "demos/city.json", "size": f"{w}x{h}",
            "final_path": "constants (folded)" if final_folds else "uniform block", **res,
            "same_image": same, "max_mean_abs_diff_255": max(r["mean_abs_diff_255"] for r in rows),
            "rows": rows,
            "aim": "lazy faster than previous on both paths, same picture (mean difference < 1/255)",
            "met": same and res["factor_live"] > 1.0 and res["factor_final"] > 1.0}

"""Issue 17: bounding volumes that pay for themselves. Two scenes, each rendered four ways side by
side on the live path (interactive: parameters in the uniform block) and the final path (what F12
and the CLI run: on a software rasteriser the parameters folded into the text):

  off     no bounding volumes (what llvmpipe runs by default before this benchmark)
  boxes   the stand-ins: every expensive input of a boolean is its box's distance where the point
          is farther than the box's margin and the slack above it (sdf_nodes.program BoundBlock)
  unions  trees of unions skip what their boxes show is farther than the best distance so far,
          the tree's own unions a hierarchy of boxes (exact: the same field)
  all     unions skip, and the other booleans' inputs get the stand-ins

Scenes: the city demo (a block of four houses and a pavement, repeated), and a many-shape union
(scale.py's `growing` city: 16 explicit buildings in a balanced tree of unions, framed whole).
Every ray is a camera ray of a full frame (coherent: neighbouring pixels run together), so the
figure is what a branch costs where the pixels of one SIMD group mostly agree.

off / X is the factor of X; the pictures must be the same (mean difference under 1/255)."""
import os

from glsl.render.renderer import FOLD_MIN_PIXELS, Renderer
from glsl.scene import codegen
from sdf_nodes import Graph

from . import scale
from .scenes import ROOT
from .timing import cold_compile, image_diff, side_by_side_frames

SIZE = (320, 180)
CITY = os.path.join(ROOT, "demos", "city.json")
MODES = {"off": False, "boxes": "boxes", "unions": "unions", "all": True}
SAME_MEAN_255 = 1.0


def scenes():
    city = Graph.load(CITY)
    city.check()
    return [("city", city), ("union_16", scale.growing(4, 4))]


def run(renderer, size=SIZE, repeats=3, progress=print, paths=("live", "final"), only=None, compile_times=True):
    """only: the names of the scenes to run (default every one); compile_times: measure each
    variant's cold compile (several seconds each on llvmpipe)."""
    w, h = size
    renderers = {m: Renderer(ctx=renderer.ctx, bounds=b, copies=renderer.copies) for m, b in MODES.items()}
    final_folds = renderer.fold and w * h >= FOLD_MIN_PIXELS
    rows, res = [], {}
    try:
        for name, graph in scenes():
            if only is not None and name not in only:
                continue
            compile_s = {m: (None, None) for m in MODES}
            for m, r in (renderers.items() if compile_times else ()):
                folded = codegen.generate(graph, params="constants", bounds=MODES[m]).source
                compile_s[m] = (cold_compile(r, graph), cold_compile(r, graph, folded) if final_folds else None)
            progress(f"bounds: {name} compiled")
            variants = {}
            for m, r in renderers.items():
                if "live" in paths:
                    variants[f"live_{m}"] = lambda r=r, g=graph: r.render(g, w, h, interactive=True)
                if "final" in paths:
                    variants[f"final_{m}"] = lambda r=r, g=graph: r.render(g, w, h)
            progress(f"bounds: {name}, timing {len(variants)} variants at {w}x{h}, {repeats} rounds")
            t = side_by_side_frames(variants, repeats=repeats)
            for path in paths:
                ref = t[f"{path}_off"]
                for m in MODES:
                    r = t[f"{path}_{m}"]
                    mean, worst, off = image_diff(ref["image"], r["image"])
                    rows.append({"scene": name, "path": path, "variant": m, "frame_ms": 1000 * r["frame"],
                                 "off_over_this": ref["frame"] / r["frame"],
                                 "compile_s": compile_s[m][0 if path == "live" else 1],
                                 "steps": r["image"].mean_steps(), "mean_abs_diff_255": mean,
                                 "max_diff_255": worst, "pixels_off": off, "same_image": mean < SAME_MEAN_255})
                    if m != "off":
                        res[f"{name}_{path}_{m}"] = ref["frame"] / r["frame"]
    finally:
        for r in renderers.values():
            r.release()  # its objects; the context is the bench's
    same = all(r["same_image"] for r in rows)
    return {"name": "bounds", "size": f"{w}x{h}", "device": renderer.device,
            "final_path": "constants (folded)" if final_folds else "uniform block", **res,
            "same_image": same, "max_mean_abs_diff_255": max(r["mean_abs_diff_255"] for r in rows),
            "rows": rows,
            "aim": "a bounding mode faster than off on both scenes (off / mode > 1), same picture",
            "met": same and all(any(res.get(f"{n}_{p}_{m}", 0) > 1.0 for m in MODES if m != "off")
                                for n, _ in scenes() if only is None or n in only for p in paths)}

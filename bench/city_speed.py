"""Issue 17: the city demo at 640x360, the code the issue was filed against ("today") against the
renderer's current defaults ("new"), on the live path and the final path, with the factor of each
technique on its own. Every variant is a program of the same renderer (the bench's context),
rendered side by side, interleaved:

  today   copies="previous" (the own and the nearest neighbour cell per axis), no bounding
          volumes, rays run to their end (clearance=False), and on the live path the uniform
          block throughout (no folding at rest); final renders folded their parameters already
          where Renderer.fold does (llvmpipe)
  new     the renderer's defaults: copies="lazy", bounds as Renderer picks them for the device
          (off on software rasterisers, "unions" on a GPU), rays that stop where they leave the
          scene's boxes (clearance), and on the live path the block while the view moves, then
          the folded program once it rests (glsl/service/server.py RestFold; its shader is the
          one codegen.generate(params="constants") writes with the renderer's bounds and
          copies, here drawn as a whole frame)

Each technique applied alone to today's code, today / that variant (above 1: faster):

  repetition      copies previous -> lazy
  bounds          bounds off -> "unions" (what a GPU runs; llvmpipe keeps it off, bench/bounds.py)
  clearance       rays to their end -> rays (camera rays and shadow feelers) that stop where they
                  move away from every box that holds the scene (glsl/render/raymarch.glsl)
  specialisation  the live path's block -> folded (what folding at rest gives a resting view)

`combined_*` is today / new: the whole change the renderer makes on this device. The pictures
must be the same as today's (mean difference under 1/255)."""
import os

from glsl.render.renderer import Renderer
from sdf_nodes import Graph

from .scenes import ROOT
from .timing import image_diff, side_by_side_frames

SIZE = (640, 360)
CITY = os.path.join(ROOT, "demos", "city.json")
SAME_MEAN_255 = 1.0  # the "same picture"
AIM = 10.0
TECHNIQUES = ("repetition", "bounds", "clearance", "specialisation")


def configs(renderer):
    """{variant: (copies, bounds, clearance, params)} for each path; the final path's params are
    what final renders use on this device (folded where Renderer.fold, else the block)."""
    final = "constants" if renderer.fold else "block"
    today = ("previous", False, False)
    new = (renderer.copies, renderer.bounds, renderer.clearance)
    return {
        "live": {"today": (*today, "block"),
                 "repetition": ("lazy", False, False, "block"),
                 "bounds": ("previous", "unions", False, "block"),
                 "clearance": ("previous", False, True, "block"),
                 "specialisation": (*today, "constants"),
                 "new_moving": (*new, "block"),
                 "new_rest": (*new, "constants")},
        "final": {"today": (*today, final),
                  "repetition": ("lazy", False, False, final),
                  "bounds": ("previous", "unions", False, final),
                  "clearance": ("previous", False, True, final),
                  "new": (*new, final)},
    }


def run(renderer, size=SIZE, repeats=5, progress=print):
    w, h = size
    graph = Graph.load(CITY)
    graph.check()
    paths = configs(renderer)
    # One program per distinct configuration: on llvmpipe "new" is "repetition" (bounds stay off)
    # and the final path's programs are the live path's folded ones; each is timed once.
    distinct = sorted({c for p in paths.values() for c in p.values()}, key=str)
    renderers = {}
    for copies, bounds, clearance, _ in distinct:
        key = (copies, bounds, clearance)
        if key not in renderers:
            renderers[key] = (renderer if key == (renderer.copies, renderer.bounds, renderer.clearance)
                              else Renderer(ctx=renderer.ctx, copies=copies, bounds=bounds, clearance=clearance))
    try:
        def variant(c):
            r, params = renderers[c[:3]], c[3]
            return lambda: r.render(graph, w, h, params=params)
        progress(f"city speed: {len(distinct)} programs at {w}x{h}, {repeats} rounds (the first round compiles)")
        t = side_by_side_frames({c: variant(c) for c in distinct}, repeats=repeats)
    finally:
        for r in renderers.values():
            if r is not renderer:
                r.release()  # its objects; the context is the bench's
    rows, res = [], {}
    for path, variants in paths.items():
        ref = t[variants["today"]]
        for name, c in variants.items():
            r = t[c]
            mean, worst, off = image_diff(ref["image"], r["image"])
            rows.append({"path": path, "variant": name, "copies": c[0], "bounds": c[1], "clearance": c[2], "params": c[3],
                         "frame_ms": 1000 * r["frame"], "today_over_this": ref["frame"] / r["frame"],
                         "steps": r["image"].mean_steps(), "mean_abs_diff_255": mean, "max_diff_255": worst,
                         "pixels_off": off, "same_image": mean < SAME_MEAN_255})
            if name in TECHNIQUES:
                res[f"{path}_{name}"] = ref["frame"] / r["frame"]
    live, final = paths["live"], paths["final"]
    res["combined_live_moving"] = t[live["today"]]["frame"] / t[live["new_moving"]]["frame"]
    res["combined_live_rest"] = t[live["today"]]["frame"] / t[live["new_rest"]]["frame"]
    res["combined_final"] = t[final["today"]]["frame"] / t[final["new"]]["frame"]
    same = all(r["same_image"] for r in rows)
    return {"name": "city_speed", "scene": "demos/city.json", "size": f"{w}x{h}", "device": renderer.device,
            "new_bounds": renderer.bounds, "new_copies": renderer.copies, "final_params": final["today"][3], **res,
            "same_image": same, "max_mean_abs_diff_255": max(r["mean_abs_diff_255"] for r in rows),
            "rows": rows,
            "aim": f"new >= {AIM:g}x faster than today on the live and final paths, same picture (mean < 1/255)",
            "met": same and min(res["combined_live_rest"], res["combined_final"]) >= AIM}

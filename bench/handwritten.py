"""1. Generated code against hand-written code: the city demo's generated shader against
bench/handwritten/city.glsl, the same scene typed out by hand from the lecture's pseudo-code (docs/building.md),
both through the renderer's own shading (raymarch.glsl, main_renderer.glsl) at the same size.
Aim: the generated frame within 5 % of the hand-written one, at the same image.

Four variants, interleaved, so that the gap can be read step by step:
  generated            what the renderer runs: parameters in the uniform block
  generated_constants  the same generated text with the numbers folded in (codegen "constants")
  handwritten_8_cells  the hand-written shader with the generated code's 2x2x2 neighbour loop
  handwritten          the hand-written shader as written: 2x2 cells (Z is not repeated)
generated / generated_constants is the price of uniforms, generated_constants /
handwritten_8_cells that of the generated code's shape, handwritten_8_cells / handwritten that
of the repeat_neighbors node's duplicate cells."""
import os

from glsl.scene import codegen
from sdf_nodes import Graph

from .scenes import ROOT
from .timing import cold_compile, image_diff, side_by_side_frames

SIZE = (160, 90)
CITY = os.path.join(ROOT, "demos", "city.json")
SHADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "handwritten", "city.glsl")
# The same picture: on average under a tenth of a grey level apart, and at most one pixel in a
# thousand off by more than one grey level (a ray grazing an edge may land either side of it
# when two shaders round differently).
SAME_MEAN_255 = 0.1
SAME_OFF_FRACTION = 1e-3


def city():
    g = Graph.load(CITY)
    g.check()
    return g


def handwritten_source(cells=None):
    """The hand-written scene code: map() and mapMaterial(), optionally with CITY_CELLS set."""
    with open(SHADER, encoding="utf-8") as f:
        text = f.read()
    return (f"#define CITY_CELLS {cells}\n" if cells else "") + text


def variants(graph):
    """{name: scene_source or None (the generated code through the uniform block)}."""
    return {
        "generated": None,
        "generated_constants": codegen.generate(graph, params="constants").source,
        "handwritten_8_cells": handwritten_source(8),
        "handwritten": handwritten_source(),
    }


def run(renderer, size=SIZE, repeats=5, progress=print):
    w, h = size
    graph = city()
    sources = variants(graph)
    compile_s = {}
    for name, src in sources.items():
        compile_s[name] = cold_compile(renderer, graph, src)
        progress(f"handwritten: {name} compiled in {compile_s[name]:.2f} s")
    progress(f"handwritten: timing {len(sources)} variants at {w}x{h}, {repeats} rounds")
    t = side_by_side_frames({name: (lambda src=src: renderer.render(graph, w, h, scene_source=src))
                             for name, src in sources.items()}, repeats=repeats)
    ref, hand = t["generated"], t["handwritten"]
    rows = []
    for name in sources:
        r = t[name]
        mean, worst, off = image_diff(ref["image"], r["image"])
        rows.append({"variant": name, "frame_ms": 1000 * r["frame"], "call_ms": 1000 * r["call"],
                     "ratio_to_handwritten": r["frame"] / hand["frame"],
                     "compile_s": compile_s[name], "steps": r["image"].mean_steps(),
                     "mean_abs_diff_255": mean, "max_diff_255": worst, "pixels_off": off,
                     "same_image": mean < SAME_MEAN_255 and off < SAME_OFF_FRACTION})
    ratio = ref["frame"] / hand["frame"]
    by = {r["variant"]: r for r in rows}
    return {"name": "generated_vs_handwritten", "scene": "demos/city.json", "size": f"{w}x{h}",
            "ratio_generated_over_handwritten": ratio,
            "ratio_call_generated_over_handwritten": ref["call"] / hand["call"],
            # The gap, factor by factor (their product is the ratio above).
            "factor_uniform_block": ref["frame"] / t["generated_constants"]["frame"],
            "factor_code_shape": t["generated_constants"]["frame"] / t["handwritten_8_cells"]["frame"],
            "factor_duplicate_cells": t["handwritten_8_cells"]["frame"] / hand["frame"],
            "same_image": all(r["same_image"] for r in rows),
            "max_diff_255": max(r["max_diff_255"] for r in rows),
            "mean_abs_diff_255": by["handwritten"]["mean_abs_diff_255"],
            "rows": rows,
            "aim": "generated frame within 5 % of hand-written, same image",
            "met": ratio <= 1.05 and all(r["same_image"] for r in rows)}

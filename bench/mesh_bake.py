"""Bake to mesh: seconds and triangles for 128^3 and 256^3 on the building scene (`run()`, its
row in `make bench`). By hand, `python -m bench.mesh_bake [N ...]` bakes a building-like scene (a
box with rows of recessed windows, a passage and roof vents: many subtracted repeated boxes)
and prints seconds, triangles and vertices per resolution. `make bench` calls
bench_bake() directly."""
import sys
import time

from glsl._siblings import sdf_nodes
from glsl.mesh import bake as mesh_mod
from glsl.render.renderer import Renderer


def building():
    """8 x 6 x 12 m block, 42 recessed windows on each long facade and 28 on each short one,
    a passage through the ground floor and a row of roof vents; every cut is a repeated box."""
    g = sdf_nodes.Graph()
    g.add("body", "box", center=[0, 0, 6], half_size=[4, 3, 6])
    # Long facades (+-Y): 6 x 7 windows 0.7 x 1.0 m, 0.3 m deep, mirrored onto both sides.
    g.add("win_y", "box", half_size=[0.35, 0.3, 0.5])
    g.add("win_y_rows", "repeat_limited", shape="win_y", period=[1.2, 0, 1.6], count=[6, 1, 7])
    g.add("win_y_at", "translate", shape="win_y_rows", offset=[0, 3, 6.4])
    g.add("win_y_both", "mirror", shape="win_y_at", axes=[False, True, False])
    # Short facades (+-X): 4 x 7 windows.
    g.add("win_x", "box", half_size=[0.3, 0.35, 0.5])
    g.add("win_x_rows", "repeat_limited", shape="win_x", period=[0, 1.2, 1.6], count=[1, 4, 7])
    g.add("win_x_at", "translate", shape="win_x_rows", offset=[4, 0, 6.4])
    g.add("win_x_both", "mirror", shape="win_x_at", axes=[True, False, False])
    # A passage through the ground floor and five roof vents.
    g.add("passage", "box", center=[0, 0, 1.0], half_size=[1.0, 3.5, 1.0])
    g.add("vent", "box", half_size=[0.25, 0.25, 0.6])
    g.add("vents", "repeat_limited", shape="vent", period=[1.4, 0, 0], count=[5, 1, 1])
    g.add("vents_at", "translate", shape="vents", offset=[0, 0, 12])
    g.add("cut1", "union", a="win_y_both", b="win_x_both")
    g.add("cut2", "union", a="passage", b="vents_at")
    g.add("cuts", "union", a="cut1", b="cut2")
    g.output = g.add("building", "subtraction", a="body", b="cuts")
    return g.check()


def bench_bake(graph, N, renderer=None, normals="smooth"):
    """Bake graph at resolution N and time it: {seconds, triangles, vertices, ...}, with the
    split into GPU sampling, Python extraction and normals."""
    t0 = time.perf_counter()
    m = mesh_mod.bake(graph, N, normals=normals, renderer=renderer)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "triangles": m.triangle_count, "vertices": m.vertex_count,
            "cells": m.grid.cells, "active_cells": m.timings.get("cells", 0),
            "sample_s": m.timings.get("sample", 0.0), "extract_s": m.timings.get("extract", 0.0),
            "normals_s": m.timings.get("normals", 0.0)}


def run(renderer, progress=print):
    rows = []
    for n in (128, 256):
        progress(f"bake at {n}")
        r = bench_bake(building(), n, renderer=renderer)
        rows.append({"resolution": n, "seconds": r["seconds"], "triangles": r["triangles"],
                     "vertices": r["vertices"], "gpu_sample_s": r["sample_s"], "python_extract_s": r["extract_s"]})
    return {"name": "mesh_bake", "rows": rows}


def main(argv=None):
    sizes = [int(a) for a in (argv if argv is not None else sys.argv[1:])] or [128, 256]
    g = building()
    with Renderer() as r:
        print(f"device: {r.device}")
        for n in sizes:
            b = bench_bake(g, n, renderer=r)
            print(f"N={n:4d} grid {'x'.join(map(str, b['cells']))}: {b['seconds']:7.2f} s "
                  f"(GPU sampling {b['sample_s']:.2f} s, extraction {b['extract_s']:.2f} s, "
                  f"normals {b['normals_s']:.2f} s), {b['triangles']} triangles, "
                  f"{b['vertices']} vertices, {b['active_cells']} cells crossed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

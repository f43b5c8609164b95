"""Bake to mesh: marching cubes against dual contouring, side by side on the same scenes and grids
(`run()`, its row in `make bench`), and seconds and triangles of the building by hand:
`python -m bench.mesh_bake [N ...]` bakes a building-like scene (a box with rows of recessed
windows, a passage and roof vents: many subtracted repeated boxes) and prints seconds, triangles
and vertices per resolution. `make bench` calls run().

The issue's items (bench/README.md, "mesh_bake", says how each is measured):
- building, box - sphere and a torus at 128^3 and 256^3: triangles and the symmetric Hausdorff
  error against the exact surface (sampled with the CPU evaluator), for both methods at the same
  grid; aim: dual contouring <= 1/3 of marching cubes' error on the building at <= 1/5 of its
  triangles;
- dihedral angles at a box's edges within 5 degrees of 90;
- time (and peak Python memory of the extraction) at 128^3 and 256^3, as ratios DC / MC.
"""
import math
import random
import sys
import time
import tracemalloc

from glsl._siblings import sdf_nodes
from sdf_nodes.evaluate import Evaluator  # the bench runs from the checkout, beside sdf_nodes
from glsl.mesh import bake as mesh_mod
from glsl.render.renderer import Renderer

METHODS = ("marching_cubes", "dual_contouring")
# The adaptive variant: dual contouring simplified under this tolerance, in voxels of the grid
# (the bake's setting is in metres; per voxel here so every scene and size asks alike).
TOLERANCE_VOXELS = 0.1
VARIANTS = {"mc": ("marching_cubes", None), "dc": ("dual_contouring", None),
            "dca": ("dual_contouring", TOLERANCE_VOXELS)}
MESH_SAMPLES = 4000     # points of each mesh (vertices and triangle centres) whose |distance| is taken
SURFACE_SAMPLES = 2000  # points of the exact surface per mesh, seeded from its vertices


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


def box_minus_sphere():
    g = sdf_nodes.Graph()
    g.add("box", "box", half_size=[1, 1, 1])
    g.add("ball", "sphere", center=[0, 0, 1], radius=0.6)
    g.output = g.add("cut", "subtraction", a="box", b="ball")
    return g.check()


def torus():
    g = sdf_nodes.Graph()
    g.output = g.add("t", "torus", major_radius=1.0, minor_radius=0.35)
    return g.check()


def box():
    g = sdf_nodes.Graph()
    g.output = g.add("b", "box", center=[0.2, 0.1, 0.0], half_size=[1.0, 0.6, 0.3])
    return g.check()


SCENES = {"building": building, "box_minus_sphere": box_minus_sphere, "torus": torus}


def bench_bake(graph, N, renderer=None, normals="smooth", method="marching_cubes", tolerance_voxels=None):
    """Bake graph at resolution N and time it: {seconds, triangles, vertices, ...}, with the
    split into GPU sampling, Python extraction and normals."""
    tolerance = None
    if tolerance_voxels is not None:
        tolerance = tolerance_voxels * mesh_mod.grid_for(graph, N).voxel
    t0 = time.perf_counter()
    m = mesh_mod.bake(graph, N, normals=normals, renderer=renderer, method=method, tolerance=tolerance)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "triangles": m.triangle_count, "vertices": m.vertex_count,
            "cells": m.grid.cells, "active_cells": m.timings.get("cells", 0),
            "sample_s": m.timings.get("sample", 0.0), "extract_s": m.timings.get("extract", 0.0),
            "normals_s": m.timings.get("normals", 0.0), "hermite_s": m.timings.get("hermite", 0.0),
            "simplify_s": m.timings.get("simplify", 0.0),
            "mesh": m}


# --- error against the exact surface -----------------------------------------------------------------

def _closest_on_triangle(p, a, b, c):
    """The point of triangle abc nearest p (Ericson, Real-Time Collision Detection, 5.1.5)."""
    ab = [b[i] - a[i] for i in range(3)]
    ac = [c[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    d1, d2 = sum(ab[i] * ap[i] for i in range(3)), sum(ac[i] * ap[i] for i in range(3))
    if d1 <= 0 and d2 <= 0:
        return a
    bp = [p[i] - b[i] for i in range(3)]
    d3, d4 = sum(ab[i] * bp[i] for i in range(3)), sum(ac[i] * bp[i] for i in range(3))
    if d3 >= 0 and d4 <= d3:
        return b
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        v = d1 / (d1 - d3)
        return [a[i] + v * ab[i] for i in range(3)]
    cp = [p[i] - c[i] for i in range(3)]
    d5, d6 = sum(ab[i] * cp[i] for i in range(3)), sum(ac[i] * cp[i] for i in range(3))
    if d6 >= 0 and d5 <= d6:
        return c
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        w = d2 / (d2 - d6)
        return [a[i] + w * ac[i] for i in range(3)]
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return [b[i] + w * (c[i] - b[i]) for i in range(3)]
    denom = 1.0 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    return [a[i] + ab[i] * v + ac[i] * w for i in range(3)]


class TriangleIndex:
    """Triangles bucketed on a uniform grid of `cell` metres, for nearest-point queries that
    are short (within a few cells), as the distance from a surface point to its mesh is."""

    def __init__(self, mesh, cell):
        self.cell, self.buckets = cell, {}
        v, t = mesh.vertices, mesh.triangles
        self.tris = [tuple(tuple(v[3 * t[n + q]:3 * t[n + q] + 3]) for q in range(3)) for n in range(0, len(t), 3)]
        for n, tri in enumerate(self.tris):
            lo = [math.floor(min(p[a] for p in tri) / cell) for a in range(3)]
            hi = [math.floor(max(p[a] for p in tri) / cell) for a in range(3)]
            for i in range(lo[0], hi[0] + 1):
                for j in range(lo[1], hi[1] + 1):
                    for k in range(lo[2], hi[2] + 1):
                        self.buckets.setdefault((i, j, k), []).append(n)

    def distance(self, p, rings=6):
        """Distance from p to the nearest triangle, searched over `rings` shells of cells
        around p (beyond them: the best found, or inf)."""
        c = [math.floor(p[a] / self.cell) for a in range(3)]
        best, seen = math.inf, set()
        for r in range(0, rings + 1):
            for i in range(c[0] - r, c[0] + r + 1):
                for j in range(c[1] - r, c[1] + r + 1):
                    for k in range(c[2] - r, c[2] + r + 1):
                        if max(abs(i - c[0]), abs(j - c[1]), abs(k - c[2])) != r:
                            continue  # the shell of ring r only
                        for n in self.buckets.get((i, j, k), ()):
                            if n not in seen:
                                seen.add(n)
                                q = _closest_on_triangle(p, *self.tris[n])
                                best = min(best, math.dist(p, q))
            if best <= r * self.cell:  # nothing beyond ring r can be nearer
                return best
        return best


def _project(ev, p, h):
    """p moved onto the zero set of ev by Newton steps along the gradient (central differences
    with step h): a point of the exact surface near p, or None when the steps do not get there
    (a point between two sheets may be pushed back and forth)."""
    p = list(p)
    for _ in range(8):
        d = ev.distance(tuple(p))
        if abs(d) < 1e-6:
            return tuple(p)
        g = [(ev.distance(tuple(p[b] + (h if b == a else 0.0) for b in range(3)))
              - ev.distance(tuple(p[b] - (h if b == a else 0.0) for b in range(3)))) / (2 * h) for a in range(3)]
        gg = sum(x * x for x in g)
        if gg == 0.0:
            break
        p = [p[a] - d * g[a] / gg for a in range(3)]
    return None


def hausdorff(meshes, graph, seed=1):
    """Symmetric Hausdorff distance (metres) from each mesh to the exact surface, sampled:
    mesh to surface, |distance| of MESH_SAMPLES vertices and triangle centres (the SDF is the
    distance to the surface, near it); surface to mesh, the nearest mesh point of surface
    points made by projecting SURFACE_SAMPLES vertices of every mesh onto the surface, the same
    points for every mesh. Returns {name: (symmetric, mesh_to_surface, surface_to_mesh)}."""
    ev = Evaluator(graph)
    rng = random.Random(seed)
    surface = []
    for m in meshes.values():
        h = 1e-3 * m.grid.voxel
        v = m.vertices
        for q in rng.sample(range(m.vertex_count), min(SURFACE_SAMPLES, m.vertex_count)):
            s = _project(ev, v[3 * q:3 * q + 3], h)
            if s is not None and math.dist(s, v[3 * q:3 * q + 3]) < 2 * m.grid.voxel:
                surface.append(s)
    out = {}
    for name, m in meshes.items():
        v, c = m.vertices, m.centroids()
        pts = [tuple(v[3 * q:3 * q + 3]) for q in rng.sample(range(m.vertex_count), min(MESH_SAMPLES // 2, m.vertex_count))]
        pts += [tuple(c[3 * q:3 * q + 3]) for q in rng.sample(range(m.triangle_count), min(MESH_SAMPLES // 2, m.triangle_count))]
        to_surface = max(abs(ev.distance(p)) for p in pts)
        index = TriangleIndex(m, 2 * m.grid.voxel)
        to_mesh = max(index.distance(p) for p in surface)
        out[name] = (max(to_surface, to_mesh), to_surface, to_mesh)
    return out


def crease_angles(mesh, threshold=30.0):
    """Dihedral angles (degrees between the face normals) at the edges where they exceed
    threshold: a box's edges, when they are sharp."""
    v, t = mesh.vertices, mesh.triangles
    normals = []
    for n in range(0, len(t), 3):
        a, b, c = (v[3 * t[n + q]:3 * t[n + q] + 3] for q in range(3))
        u = [b[i] - a[i] for i in range(3)]
        w = [c[i] - a[i] for i in range(3)]
        x = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        length = math.sqrt(sum(q * q for q in x)) or 1.0
        normals.append([q / length for q in x])
    faces_of = {}
    for n in range(0, len(t), 3):
        for a, b in ((t[n], t[n + 1]), (t[n + 1], t[n + 2]), (t[n + 2], t[n])):
            faces_of.setdefault((min(a, b), max(a, b)), []).append(n // 3)
    out = []
    for fs in faces_of.values():
        if len(fs) == 2:
            cos = sum(x * y for x, y in zip(normals[fs[0]], normals[fs[1]]))
            angle = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
            if angle > threshold:
                out.append(angle)
    return out


def peak_memory(graph, N, renderer, method, tolerance_voxels=None):
    """Peak Python memory (MiB) of a bake, traced (tracemalloc slows Python, so not timed)."""
    tolerance = None if tolerance_voxels is None else tolerance_voxels * mesh_mod.grid_for(graph, N).voxel
    tracemalloc.start()
    try:
        mesh_mod.bake(graph, N, normals="flat", renderer=renderer, method=method, tolerance=tolerance)
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def run(renderer, progress=print, sizes=(128, 256), scenes=None, memory=True):
    rows = []
    for name in (scenes or SCENES):
        for n in sizes:
            progress(f"bake {name} at {n}, both methods")
            g = SCENES[name]()
            # Interleaved, the first round untimed (it pays for the shader compiles).
            for method in METHODS:
                mesh_mod.bake(g, 16, normals="flat", renderer=renderer, method=method)
            res = {v: bench_bake(g, n, renderer=renderer, normals="flat", method=m, tolerance_voxels=tol)
                   for v, (m, tol) in VARIANTS.items()}
            err = hausdorff({v: r["mesh"] for v, r in res.items()}, g)
            voxel = res["mc"]["mesh"].grid.voxel
            row = {"scene": name, "resolution": n}
            for v, r in res.items():
                row[f"{v}_triangles"] = r["triangles"]
            for v, r in res.items():
                row[f"{v}_hausdorff_voxels"] = err[v][0] / voxel
            for v in ("dc", "dca"):
                row[f"triangles_{v}_over_mc"] = res[v]["triangles"] / res["mc"]["triangles"]
                row[f"hausdorff_{v}_over_mc"] = err[v][0] / err["mc"][0]
                row[f"seconds_{v}_over_mc"] = res[v]["seconds"] / res["mc"]["seconds"]
            row["mc_seconds"] = res["mc"]["seconds"]
            row["dca_simplify_share"] = res["dca"]["simplify_s"] / res["dca"]["seconds"]
            if memory and name == "building":
                mc_mem = peak_memory(g, n, renderer, "marching_cubes")
                row["mc_peak_mib"] = mc_mem
                # Not dca: traced, the simplification's millions of small objects take minutes.
                row["memory_dc_over_mc"] = peak_memory(g, n, renderer, "dual_contouring") / mc_mem
            rows.append(row)
    progress("box edges")
    box_angles = {}
    for method in METHODS:
        a = crease_angles(mesh_mod.bake(box(), 64, normals="flat", renderer=renderer, method=method))
        box_angles[method] = max(abs(x - 90.0) for x in a) if a else None
    building_rows = [r for r in rows if r["scene"] == "building"]
    met = bool(building_rows) and all(r["hausdorff_dca_over_mc"] <= 1 / 3 and r["triangles_dca_over_mc"] <= 1 / 5
                                      for r in building_rows)
    return {"name": "mesh_bake",
            "aim": "building: adaptive DC error <= 1/3 of MC's at <= 1/5 of its triangles; box edges within 5 deg of 90",
            "tolerance_voxels": TOLERANCE_VOXELS,
            "met": met and box_angles["dual_contouring"] is not None and box_angles["dual_contouring"] < 5.0,
            "box_edge_worst_deg_from_90_dc": box_angles["dual_contouring"],
            "box_edge_worst_deg_from_90_mc": box_angles["marching_cubes"],
            "rows": rows}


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

"""Bake to mesh (issue 11): seconds and triangles for 128^3 and 256^3 on the building scene."""
from glsl import mesh_bench


def run(renderer, progress=print):
    rows = []
    for n in (128, 256):
        progress(f"bake at {n}")
        r = mesh_bench.bench_bake(mesh_bench.building(), n, renderer=renderer)
        rows.append({"resolution": n, "seconds": r["seconds"], "triangles": r["triangles"],
                     "vertices": r["vertices"], "gpu_sample_s": r["sample_s"], "python_extract_s": r["extract_s"]})
    return {"name": "mesh_bake", "rows": rows}

"""Mesh grid sampling (issue: Mesh Object node): time and memory of sampling a mesh into a
distance grid on the GPU (glsl/meshfield/sampler.py) at 64^3, 128^3 and 256^3 for a 10k- and
a 100k-triangle sculpt-like mesh (bench/meshes.py). Memory: the grid itself (float32)
and the brick lists the sampler uploads. Its phases: numpy's binning (prepare), the GPU's
corner pass (winding numbers and distances at the bricks' corners), numpy's correction of the
corners (far) and the GPU's pass over every grid point (voxels)."""
from bench import meshes as shapes
from glsl.meshfield.sampler import MeshSampler

MESHES = {"10k": (72, 70), "100k": (224, 224)}   # segments, rings: 2 s (r - 1) triangles
RESOLUTIONS = (64, 128, 256)


def run(renderer, progress=print, resolutions=RESOLUTIONS, meshes=MESHES):
    sampler = MeshSampler(renderer.current())
    rows = []
    try:
        for name, (seg, rings) in meshes.items():
            V, T = shapes.sculpt(1.0, seg, rings)
            for res in resolutions:
                renderer.current()
                sampler.sample(V, T, resolution=res - 2 * 3 - 1, padding=3)
                tm = sampler.last_timing
                rows.append({"mesh": name, "triangles": tm["triangles"], "grid": "x".join(map(str, tm["size"])),
                             "total_s": tm["total_s"], "prepare_s": tm["prepare_s"], "corners_s": tm["corners_s"],
                             "far_s": tm["far_s"], "voxels_s": tm["voxels_s"],
                             "grid_MiB": tm["grid_bytes"] / 2 ** 20,
                             "lists_MiB": 4 * tm["brick_entries"] / 2 ** 20})
                progress(f"mesh sampling {name} at {res}^3: {tm['total_s']:.2f} s")
    finally:
        renderer.current()
        sampler.release()
    return {"name": "mesh_sampling", "rows": rows,
            "aim": "a 96^3 grid of a 10k-triangle mesh in a few seconds on llvmpipe (2 cores)",
            "met": None}

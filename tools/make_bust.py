"""Write demos/bust.sdfgrid, the mesh demo's grid: a head made in code (bench/meshes.py bust:
sculpt: a sphere pushed in and out by smooth bumps) sampled on the GPU (glsl/meshfield/sampler.py).

    .venv/bin/python tools/make_bust.py [OUT.sdfgrid] [--resolution N]
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from bench import meshes  # noqa: E402
from glsl.meshfield.sampler import MeshSampler  # noqa: E402
from glsl.render.renderer import Renderer  # noqa: E402


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    res = 48
    if "--resolution" in argv:
        res = int(argv[argv.index("--resolution") + 1])
        args = [a for a in args if a != str(res)]
    out = args[0] if args else os.path.join(os.path.dirname(HERE), "demos", "bust.sdfgrid")
    V, T = meshes.bust(128, 64)
    r = Renderer()
    try:
        grid = MeshSampler(r.current()).sample(V, T, resolution=res, padding=3)
    finally:
        r.release()
    grid.meta["source"] = "tools/make_bust.py: bench/meshes.py bust(128, 64)"
    grid.save(out)
    print(f"{out}: {'x'.join(map(str, grid.size))} grid of {len(T)} triangles")


if __name__ == "__main__":
    main(sys.argv[1:])

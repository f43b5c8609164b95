"""The scenes the benchmarks run on: every demo under demos/ (when they exist), else a
fallback scene, so the bench runs on any checkout."""
import glob
import os

from sdf_nodes import Graph, SceneError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fallback():
    g = Graph()
    g.add("ball", "sphere", center=[0, 0, 1], radius=1.0)
    g.add("ground", "plane")
    g.output = g.add("u", "union", a="ball", b="ground")
    g.sections["camera"] = {"location": [0, -8, 3], "look_at": [0, 0, 0.8]}
    return g


def demo_graphs():
    out = [("sphere_on_plane", fallback())]
    for path in sorted(glob.glob(os.path.join(ROOT, "demos", "**", "*.json"), recursive=True)):
        try:
            g = Graph.load(path)
            g.check()
        except SceneError:
            continue
        out.append((os.path.relpath(path, os.path.join(ROOT, "demos")), g))
    return out

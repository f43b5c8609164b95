"""Rendering many times, switching scenes and resizing leaves no GL objects or memory behind:
measured with the renderer's count of the GL objects it holds and the process's resident
memory, not assumed."""
import gc

import pytest

from glsl.render.renderer import FRAMEBUFFER_CACHE, Renderer
from sdf_nodes import Graph

pytestmark = pytest.mark.gpu


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def scene(k):
    """Scene k: k boxes unioned (a different topology, hence shader, for each k)."""
    g = Graph()
    prev = g.add("s", "sphere", radius=0.5)
    for i in range(k):
        g.add(f"b{i}", "box", center=[0.3 * i, 0, 0], half_size=[0.1, 0.1, 0.1])
        prev = g.add(f"u{i}", "union", a=prev, b=f"b{i}")
    g.output = prev
    return g


def test_a_thousand_renders_switching_scenes_and_sizes_hold_steady(monkeypatch):
    import glsl.render.renderer as renderer_mod
    monkeypatch.setattr(renderer_mod, "PROGRAM_CACHE", 4)  # evict often, compile little
    with Renderer() as r:
        scenes = [scene(k) for k in range(6)]

        def burst(n):
            for i in range(n):
                g = scenes[(i // 25) % 6]  # a new file every 25 renders
                g.nodes["s"].params["radius"] = 0.3 + 0.001 * i
                r.render(g, 8 + (i % 5), 8, samples=1, ao=False)
                if i % 7 == 0:
                    r.probe(g, [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])

        burst(200)  # warm: every program compiled once, caches full
        gc.collect()
        objects, rss = r.live_objects(), rss_kib()
        burst(1000)
        gc.collect()
        assert r.live_objects() <= objects
        assert len(r._programs) <= 4 and len(r._framebuffers) <= FRAMEBUFFER_CACHE
        grown = rss_kib() - rss
        # Recompiling evicted programs churns the driver's allocator; a leak of one program
        # per render (1000 programs of llvmpipe code) would be far more than this.
        assert grown < 64 * 1024, f"resident memory grew by {grown} KiB over 1000 renders"
    assert r.live_objects() == 0

"""4. Compilation: graphs of 10, 100 and 1000 nodes to GLSL (aim: 1000 nodes under 50 ms),
and the driver's compile and link time for the same shaders."""
from glsl.scene import codegen
from sdf_nodes import Graph

from .timing import once, side_by_side


def chain(n):
    """n nodes: boxes unioned in, with a translate every other step (a growing scene)."""
    g = Graph()
    prev = g.add("s0", "sphere")
    i = 1
    while len(g.nodes) < n:
        if i % 2:
            g.add(f"b{i}", "box", center=[0.1 * i, 0, 0], half_size=[0.05, 0.05, 0.05])
            prev = g.add(f"u{i}", "union", a=prev, b=f"b{i}")
        else:
            prev = g.add(f"t{i}", "translate", shape=prev, offset=[0.01, 0, 0])
        i += 1
    g.output = prev
    return g


def run(renderer):
    rows = []
    graphs = {n: chain(n) for n in (10, 100, 1000)}
    times = side_by_side({n: (lambda g=g: codegen.generate(g)) for n, g in graphs.items()}, repeats=5)
    for n, g in graphs.items():
        row = {"nodes": len(g.nodes), "generate_ms": 1000 * times[n]}
        if renderer is not None:
            renderer.clear_programs()  # measure a cold compile and link
            seconds, _ = once(lambda g=g: renderer.compile(g))
            row["driver_compile_link_ms"] = 1000 * seconds
        rows.append(row)
    return {"name": "compilation", "rows": rows,
            "aim": "1000 nodes to GLSL under 50 ms",
            "met": rows[-1]["generate_ms"] < 50.0}

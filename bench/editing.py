"""3. Editing: a parameter change to a new frame, with shader compiles counted (aim: zero),
against a full recompile of the same scene, on the city demo, whose shader is large enough
that a compile is felt. The recompile is a real one: bench/__main__.py turns Mesa's shader
cache off, and the program cache is cleared before each."""
from .timing import counting_compiles, side_by_side

# A viewport's reduced size while a slider moves: small enough that the compile, not the
# frame, decides whether an edit feels immediate.
SIZE = (96, 54)


def run(renderer, graph, node, param, values, size=SIZE, repeats=5, label=None):
    w, h = size
    original = graph.nodes[node].params.get(param)
    renderer.render(graph, w, h)
    state = {"i": 0}
    compiles = {"edit": 0, "recompile": 0}

    def counted(name, fn):
        return counting_compiles(renderer, compiles, name, fn)

    def edit():
        state["i"] += 1
        graph.nodes[node].params[param] = values[state["i"] % len(values)]
        renderer.render(graph, w, h, interactive=True)

    def recompile():
        renderer.clear_programs()
        renderer.render(graph, w, h, interactive=True)

    try:
        t = side_by_side({"edit": counted("edit", edit), "recompile": counted("recompile", recompile)},
                         repeats=repeats)
    finally:
        if original is None:
            graph.nodes[node].params.pop(param, None)
        else:
            graph.nodes[node].params[param] = original
    calls = repeats + 1  # the warmup round counts too
    return {"name": "editing", "scene": label or "-", "edit": f"{node}.{param} in {values}",
            "size": f"{w}x{h}",
            "edit_ms": 1000 * t["edit"], "recompile_ms": 1000 * t["recompile"],
            "compile_ms": 1000 * (t["recompile"] - t["edit"]),
            "ratio_edit_over_recompile": t["edit"] / t["recompile"],
            "compiles_per_edit": compiles["edit"] / calls,
            "compiles_per_recompile": compiles["recompile"] / calls,
            "aim": "zero shader compiles per parameter edit",
            "met": compiles["edit"] == 0 and compiles["recompile"] == calls}

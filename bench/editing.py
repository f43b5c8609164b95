"""3. Editing: a parameter change to a new frame, with shader compiles counted (aim: zero),
against a full recompile of the same scene."""
from .timing import side_by_side

SIZE = (320, 180)


def run(renderer, graph, node, param, values):
    w, h = SIZE
    renderer.render(graph, w, h)
    state = {"i": 0}

    def edit():
        state["i"] += 1
        graph.nodes[node].params[param] = values[state["i"] % len(values)]
        renderer.render(graph, w, h)

    def recompile():
        renderer.clear_programs()
        renderer.render(graph, w, h)

    before = renderer.compiles
    t = side_by_side({"edit": edit, "recompile": recompile}, repeats=5)
    compiles_recompile = 6  # warmup + repeats, one each
    edit_compiles = renderer.compiles - before - compiles_recompile
    return {"name": "editing", "size": f"{w}x{h}",
            "edit_ms": 1000 * t["edit"], "recompile_ms": 1000 * t["recompile"],
            "ratio_edit_over_recompile": t["edit"] / t["recompile"],
            "compiles_per_edit": edit_compiles / 6,
            "aim": "zero shader compiles per parameter edit", "met": edit_compiles == 0}

"""17. Shape edits: a change of the tree's shape (a node added to the city) to its first
picture, drawn with the interpreter (glsl/scene/interpreter.py: no compile) against today's
recompile (a real one: bench/__main__.py turns Mesa's shader cache off), the interpreter's
frame cost against the compiled shader's at the same picture, and what the viewport compiles
in the background so that the edit finds the interpreter ready (its variant with the city's
opcodes and the vocabulary's, against the city's own program)."""
import time

from glsl.render import progressive
from glsl.scene import interpreter
from sdf_nodes import demos

from .timing import counting_compiles, side_by_side, side_by_side_frames

EDIT_SIZE = (640, 360)   # the view whose first (coarsest) picture the edit waits for
FRAME_SIZE = (320, 180)


def with_a_new_sphere(graph):
    g = graph.copy()
    g.add("added", "sphere", center=[0.0, 0.0, 6.0], radius=2.0)
    g.output = g.add("added_union", "union", a=graph.output, b="added")
    return g


def _mean_difference(a, b):
    return 255.0 * sum(abs(x - y) for x, y in zip(a.color, b.color)) / len(a.color)


def run(renderer, graph=None, edit_size=EDIT_SIZE, frame_size=FRAME_SIZE, repeats=3, progress=print):
    graph = (graph or demos.load("city")).check()
    edited = with_a_new_sphere(graph).check()
    saved = renderer.interpreter_keys
    try:
        # the background work: the interpreter variant the viewport prepares after the city's compile
        renderer.interpreter_keys = interpreter.encode(graph, bounds=renderer.bounds).keys | interpreter.vocabulary()
        progress("interpreter: compiling the city's variant (the viewport does it in a helper, at rest)")
        t0 = time.perf_counter()
        renderer.render(graph, 8, 8, interactive=True, params="interpreted")
        compile_interpreter = time.perf_counter() - t0
        block_key = renderer.generate(graph, None, "block")[2]
        renderer._programs.drop(block_key)
        t0 = time.perf_counter()
        renderer.render(graph, 8, 8, interactive=True)
        compile_city = time.perf_counter() - t0
        w, h = edit_size
        edited_key = renderer.generate(edited, None, "block")[2]
        compiles = {"recompile": 0, "interpreter": 0}

        def counted(name, fn):
            return counting_compiles(renderer, compiles, name, fn)

        def first_picture(params):
            # the viewport's: a progressive frame's first pass, at its coarsest lattice
            pf = progressive.ProgressiveFrame(renderer, edited, w, h, budget=0.1, lowest=progressive.LOWEST, params=params)
            try:
                for pic in pf.steps():
                    if pic is not None:
                        return pic
            finally:
                pf.release()

        def recompile():
            renderer._programs.drop(edited_key)
            first_picture("block")

        def interpreted():
            first_picture("interpreted")

        progress(f"interpreter: a node added, to the first picture of a {w}x{h} view")
        edit = side_by_side({"recompile": counted("recompile", recompile),
                             "interpreter": counted("interpreter", interpreted)}, repeats=repeats)
        W, H = frame_size
        progress(f"interpreter: frame cost at {W}x{H}")
        frames = side_by_side_frames({
            "compiled": lambda: renderer.render(graph, W, H, interactive=True),
            "interpreted": lambda: renderer.render(graph, W, H, interactive=True, params="interpreted")},
            repeats=repeats)
    finally:
        renderer.interpreter_keys = saved
    calls = repeats + 1
    diff = _mean_difference(frames["compiled"]["image"], frames["interpreted"]["image"])
    return {"name": "interpreter", "scene": "city.json + a sphere", "edit_size": f"{w}x{h}",
            "edit_recompile_ms": 1000 * edit["recompile"], "edit_interpreter_ms": 1000 * edit["interpreter"],
            "ratio_interpreter_over_recompile": edit["interpreter"] / edit["recompile"],
            "compiles_per_interpreted_edit": compiles["interpreter"] / calls,
            "compiles_per_recompile": compiles["recompile"] / calls,
            "frame_size": f"{W}x{H}", "frame_compiled_ms": 1000 * frames["compiled"]["frame"],
            "frame_interpreted_ms": 1000 * frames["interpreted"]["frame"],
            "ratio_interpreted_over_compiled_frame": frames["interpreted"]["frame"] / frames["compiled"]["frame"],
            "same_picture_mean_difference": diff,
            "background_compile_interpreter_s": compile_interpreter, "background_compile_city_s": compile_city,
            "aim": "a shape edit's picture within 0.3 s on llvmpipe, no compile; the same picture",
            "met": edit["interpreter"] < 0.3 and compiles["interpreter"] == 0 and diff < 1.0}

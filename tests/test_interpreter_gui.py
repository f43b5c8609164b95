"""A change of the tree's shape in a real Blender 4.3.2 window (Xvfb, llvmpipe): the city in a
Rendered camera view, converged, the interpreter made ready for it (glsl/service/server.py
RestInterpreter); then a Sphere and a Union are added in the node tree as a user adds them. The
first picture of the edited tree comes from the interpreter, with no compile in the render
process, Blender's main thread keeps its rhythm, and the view converges, now drawn by the
edited tree's own shader, to the renderer's picture of the edited tree."""
import pytest

from gui_harness import read_png, run_blender_session
from test_viewport import HELPERS, compare, crop_region, reference

pytestmark = pytest.mark.gui

SESSION = HELPERS + r'''
os.environ["SDF_RAYMARCH_INTERPRETER"] = "1"   # the suite turns it off for everything else

CENTER, RADIUS = (17.0, 17.0, 24.0), 6.0

def steps():
    import bpy
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, "city")
    space.region_3d.view_perspective = "CAMERA"
    scene.camera.data.show_passepartout = False
    scene.sdf_raymarch.viewport_samples = 1
    probe = Probe()
    space.shading.type = "RENDERED"
    g.record("converged_before", (yield from wait_for(converged, 400, 0.1)))
    g.record("ready", (yield from wait_for(lambda: state().interpreter in ("ready", "off"), 600, 0.25)))
    g.record("interpreter", state().interpreter)
    tree = next(o.sdf_raymarch.tree for o in scene.objects if o.type == "EMPTY" and o.sdf_raymarch.tree)
    out = next(n for n in tree.nodes if n.bl_idname == "SdfOutputNode")
    src = out.inputs[0].links[0].from_node
    old_job = state().job
    t_edit = time.monotonic()
    u = tree.nodes.new("SdfUnionNode")
    ball = tree.nodes.new("SdfSphereNode")
    ball.sdf_center, ball.sdf_radius = CENTER, RADIUS
    tree.links.new(src.outputs[0], u.inputs[0])
    tree.links.new(ball.outputs[0], u.inputs[1])
    tree.links.new(u.outputs[0], out.inputs[0])
    def new_picture():
        s = state()
        return s.job > old_job and s.frame is not None and s.frame.job == s.job
    g.record("new_picture", (yield from wait_for(new_picture, 300, 0.02)))
    s = state()
    g.record("first_picture_s", time.monotonic() - t_edit)
    g.record("first", {k: v for k, v in s.frame.msg.items() if k in ("program", "compiled", "stride", "prepare")})
    g.record("status_while_compiling", module("addon.render.viewport").status_text(s))
    t_first = time.monotonic()
    g.record("converged_after", (yield from wait_for(converged, 600, 0.1)))
    s = state()
    g.record("notes", {k: {f: v for f, v in e.items() if f not in ("channel", "key")} for k, e in s.notes.items()})
    g.record("last_frame", {k: v for k, v in s.frame.msg.items()
                            if k in ("job", "program", "final", "pass", "passes", "elapsed", "stride")})
    g.record("render_error", s.render_error)
    t_done = time.monotonic()
    s = state()
    g.record("upgrade", s.upgrade)
    g.record("final", {k: v for k, v in s.frame.msg.items() if k in ("program", "final", "folded")})
    g.record("longest_gap_edit", probe.longest(t_edit, t_done))
    g.record("baseline_gap", (yield from baseline_redraw_gap(probe, area)))
    g.record("converged_s", t_done - t_first)
    g.record("view", view_state(area))
    g.record("window_size", [window.width, window.height])
    g.screenshot("converged")

g.run(steps)
'''


def test_a_shape_edit_draws_at_once_with_the_interpreter_then_its_own_shader():
    r = run_blender_session(SESSION, timeout=1500, name="interpreter_edit")
    assert r.ok, r.summary()
    d = r.data
    assert d["converged_before"] and d["ready"] and d["interpreter"] == "ready", d
    why = str({k: d.get(k) for k in ("notes", "last_frame", "render_error", "first_picture_s", "upgrade")})
    assert d["new_picture"] and d["converged_after"], why
    print(f"shape edit: first picture {d['first_picture_s']:.2f} s ({d['first']}), converged "
          f"{d['converged_s']:.1f} s later, {d['final']}, upgrade {d['notes'].get('upgrade')}, "
          f"longest main-thread gap {d['longest_gap_edit']:.3f} s "
          f"(redraw alone {d['baseline_gap']:.3f} s); status meanwhile: {d['status_while_compiling']!r}")
    assert d["first"]["program"] == "interpreted" and d["first"]["compiled"] is False, d["first"]
    assert d["upgrade"] == "switched" and d["final"]["program"] in ("block", "constants"), why  # folded at rest, or not yet
    assert d["longest_gap_edit"] < max(0.25, 2.0 * d["baseline_gap"] + 0.1) + 1.0, d
    from sdf_nodes import demos
    graph = demos.load("city")
    graph.add("added", "sphere", center=[17.0, 17.0, 24.0], radius=6.0)
    graph.output = graph.add("added_union", "union", a=graph.output, b="added")
    view, size = d["view"], d["window_size"]
    shot = crop_region(read_png(r.screenshots["converged"]), view, size)
    ref, _ = reference(graph, view, samples=1)
    mean, bad = compare(shot, ref)
    assert mean < 3.0 and bad < 0.05, (mean, bad)

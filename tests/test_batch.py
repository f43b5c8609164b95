"""Batch renders with the real `blender` binary, in the GUI chroots: Debian 13's Blender 4.3.2
and Debian unstable's 5.2 (Python 3.14). The command a render farm runs,
`blender -b FILE.blend -E SDF_RAYMARCH -f N` and `-a`, renders every frame of an animation with
keyframed node parameters and a moving object, and Blender exits with status 0 after the last."""
import pytest

from gui_harness import read_png, run_blender_session

pytestmark = pytest.mark.gui

SESSION = r'''
import os
import subprocess
import gui_session as g


def steps():
    import bpy
    scene = bpy.context.window_manager.windows[0].scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj)
    bpy.ops.sdf.add_demo_scene(demo="seed_subtraction")
    scene.render.resolution_x, scene.render.resolution_y = 64, 36
    scene.render.resolution_percentage = 100
    scene.frame_start, scene.frame_end = 1, 3
    tree = next(o.sdf_raymarch.tree for o in scene.objects if o.type == "EMPTY" and o.sdf_raymarch.tree)  # the demo's SDF object
    ball = next(n for n in tree.nodes if getattr(n, "sdf_type", "") == "sphere")
    ball.sdf_radius = 0.9
    ball.keyframe_insert("sdf_radius", frame=1)
    ball.sdf_radius = 1.5
    ball.keyframe_insert("sdf_radius", frame=3)
    # a shape that follows an empty, which moves over the frames
    out = next(n for n in tree.nodes if n.bl_idname == "SdfOutputNode")
    shape = out.inputs[0].links[0].from_node
    empty = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(empty)
    follow = tree.nodes.new("SdfObjectTransformNode")
    follow.object = empty
    tree.links.new(shape.outputs[0], follow.inputs[0])
    tree.links.new(follow.outputs[0], out.inputs[0])
    empty.location = (0.0, 0.0, 0.0)
    empty.keyframe_insert("location", frame=1)
    empty.location = (0.0, 0.0, 0.6)
    empty.keyframe_insert("location", frame=3)
    blend = os.path.join(g.SESSION_DIR, "batch.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    yield 0.5
    runs = {}
    os.makedirs(g.SHOTS_DIR, exist_ok=True)  # collected back to the test like screenshots
    for name, args in (("anim", ["-a"]), ("one", ["-f", "2"])):
        out_pattern = os.path.join(g.SHOTS_DIR, f"{name}_####")
        env = dict(os.environ, SDF_RAYMARCH_DEBUG="1")
        r = subprocess.run(["blender", "-b", blend, "-E", "SDF_RAYMARCH", "-o", out_pattern, "-F", "PNG"] + args,
                           capture_output=True, text=True, timeout=120, env=env)
        runs[name] = {"rc": r.returncode, "log": r.stdout[-20000:] + r.stderr[-2000:]}
    g.record("runs", runs)
    g.record("version", bpy.app.version_string)
    g.record("files", sorted(f for f in os.listdir(g.SHOTS_DIR) if f.endswith(".png")))

g.run(steps)
'''


# (chroot suite, the Blender it packages)
LINES = [(None, "4.3"), ("sid", "5.")]


@pytest.mark.parametrize("suite, line", LINES, ids=["trixie-4.3", "sid-5.x"])
def test_blender_b_renders_every_frame_of_an_animation(suite, line):
    r = run_blender_session(SESSION, timeout=240, suite=suite)
    assert r.ok, r.summary()
    assert r.data["version"].startswith(line), r.data["version"]
    runs = r.data["runs"]
    for name, run in runs.items():
        assert run["rc"] == 0, (name, run["log"])
        assert "Traceback" not in run["log"] and "Error:" not in run["log"], run["log"]
        assert "Not freed memory blocks" not in run["log"], run["log"]  # Blender's own exit ran
    assert r.data["files"] == ["anim_0001.png", "anim_0002.png", "anim_0003.png", "one_0002.png"]
    frames = [read_png(r.screenshots[f[:-4]]) for f in r.data["files"]]
    pixels = [[f.pixel(x, y) for y in range(0, 36, 3) for x in range(0, 64, 3)] for f in frames]
    assert pixels[0] != pixels[1] != pixels[2]  # the radius and the object move
    assert pixels[1] == pixels[3]  # -f 2 renders what -a rendered for frame 2

"""The Mesh Object node in the real Blender (the GUI chroots, tests/gui_harness.py): a mesh
deformed by a keyframed modifier renders per frame with `blender -b FILE -a` on Debian's 4.3.2
and unstable's 5.x, each frame's silhouette as wide as that frame's deformed mesh."""
import re

import pytest

from gui_harness import read_png, run_blender_session

pytestmark = pytest.mark.gui

W, H = 64, 48
ORTHO = 4.0                       # the camera's view is 4 units wide: 16 pixels a unit
STRENGTHS = (0.0, 0.25, 0.5)      # frames 1, 2, 3: the sphere's radius is 1 + strength

BATCH = r'''
import math
import os
import subprocess
import sys
import time
import gui_session as g

W, H, ORTHO, STRENGTHS = %(W)d, %(H)d, %(ORTHO)r, %(STRENGTHS)r


def steps():
    import bmesh
    import bpy
    pkg = "bl_ext.user_default.sdf_raymarch"
    ids = sys.modules[pkg + ".addon.ids"]
    sdf_objects = sys.modules[pkg + ".addon.sdf_objects"]
    scene = bpy.context.window_manager.windows[0].scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj)
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    scene.frame_start, scene.frame_end = 1, len(STRENGTHS)

    me = bpy.data.meshes.new("Ball")
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=48, v_segments=24, radius=1.0)
    bm.to_mesh(me)
    bm.free()
    ball = bpy.data.objects.new("Ball", me)
    scene.collection.objects.link(ball)
    mod = ball.modifiers.new("Grow", "DISPLACE")
    mod.mid_level = 0.0  # no texture: every vertex moves `strength` along its normal
    for frame, strength in enumerate(STRENGTHS, 1):
        mod.strength = strength
        mod.keyframe_insert("strength", frame=frame)

    tree = bpy.data.node_groups.new("Deforming", ids.TREE)
    node = tree.nodes.new(ids.MESH_OBJECT)
    node.name = "Mesh"
    node.resolution = 24
    node.object = ball
    out = tree.nodes.new(ids.OUTPUT)
    tree.links.new(node.outputs[0], out.inputs[0])
    sdf_objects.new_sdf_object(scene, tree, "Sdf")

    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = ORTHO
    cam.location = (0.0, -10.0, 0.0)
    cam.rotation_euler = (math.pi / 2, 0.0, 0.0)  # looking along +y, z up
    scene.camera = cam
    scene.frame_set(1)
    blend = os.path.join(g.SESSION_DIR, "deform.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    yield 0.5
    os.makedirs(g.SHOTS_DIR, exist_ok=True)  # collected back to the test like screenshots
    t0 = time.monotonic()
    r = subprocess.run(["blender", "-b", blend, "-E", "SDF_RAYMARCH", "-o", os.path.join(g.SHOTS_DIR, "frame_####"),
                        "-F", "PNG", "-a"], capture_output=True, text=True, timeout=240,
                       env=dict(os.environ, SDF_RAYMARCH_DEBUG="1"))
    g.record("seconds", time.monotonic() - t0)
    g.record("rc", r.returncode)
    g.record("log", r.stdout[-20000:] + r.stderr[-2000:])
    g.record("version", bpy.app.version_string)
    g.record("files", sorted(f for f in os.listdir(g.SHOTS_DIR) if f.endswith(".png")))

g.run(steps)
''' % {"W": W, "H": H, "ORTHO": ORTHO, "STRENGTHS": STRENGTHS}


def silhouette_width(img, y):
    """Pixels of row y that differ from the row's left end (the background) by more than a
    little: the sphere's width there."""
    bg = img.pixel(0, y)
    return sum(1 for x in range(img.width)
               if max(abs(a - b) for a, b in zip(img.pixel(x, y)[:3], bg[:3])) > 12)


@pytest.mark.parametrize("suite, line", [(None, "4.3"), ("sid", "5.")], ids=["trixie-4.3", "sid-5.x"])
def test_deforming_mesh_renders_per_frame_with_b_a(suite, line):
    r = run_blender_session(BATCH, timeout=300, suite=suite)
    assert r.ok, r.summary()
    d = r.data
    assert d["version"].startswith(line), d["version"]
    assert d["rc"] == 0, d["log"]
    assert "Traceback" not in d["log"] and "Error:" not in d["log"], d["log"]
    assert d["files"] == [f"frame_{i:04d}.png" for i in range(1, len(STRENGTHS) + 1)], d["log"]
    # SDF_RAYMARCH_DEBUG prints each frame's graph: a grid of its own per frame, sampled
    grids = re.findall(r'"grid": "([^"]+\.sdfgrid)"', d["log"])
    assert len(grids) == len(STRENGTHS) and len(set(grids)) == len(STRENGTHS), grids
    print(f"blender -b -a, {len(STRENGTHS)} frames: {d['seconds']:.1f} s")
    for name, strength in zip(d["files"], STRENGTHS):
        img = read_png(r.screenshots[name[:-4]])
        assert img.size == (W, H)
        # the equator's row: the silhouette spans the deformed radius on each side
        want = 2 * (1.0 + strength) * W / ORTHO
        widths = [silhouette_width(img, y) for y in (H // 2 - 1, H // 2)]
        assert all(abs(w - want) <= 1.0 for w in widths), (name, widths, want)

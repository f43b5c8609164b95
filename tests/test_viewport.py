"""The live viewport in a real Blender 4.3.2 window (Xvfb, llvmpipe): the extension installed
from the built zip as a user installs it, a demo scene, a 3D view switched to Rendered with the
SDF Raymarch engine, and screenshots of the X screen compared with the project's renderer
drawing the same view. Needs root (see tests/gui_harness.py); `make test-gui` runs it."""
import re

import pytest

from gui_harness import read_png, run_blender_session

pytestmark = pytest.mark.gui

SESSION = r'''
import os
import gui_session as g

os.environ["SDF_RAYMARCH_LOG_TIMINGS"] = "1"


def view_state(area):
    region = next(r for r in area.regions if r.type == "WINDOW")
    r3d = area.spaces.active.region_3d
    return {"x": region.x, "y": region.y, "width": region.width, "height": region.height,
            "view": [list(row) for row in r3d.view_matrix],
            "window": [list(row) for row in r3d.window_matrix]}


def steps():
    import bpy
    from mathutils import Euler
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    for obj in list(scene.objects):  # the startup cube, camera and light
        bpy.data.objects.remove(obj)
    bpy.ops.sdf.add_demo_scene(demo="seed_subtraction")
    for obj in scene.objects:  # the demo's camera and sun: only the grid should overlay
        obj.hide_set(True)
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    area = g.area("VIEW_3D")
    space = area.spaces.active
    space.shading.type = "RENDERED"
    space.overlay.show_overlays = False
    space.show_gizmo = False                 # the navigation gizmo and the toolbar would
    space.show_region_toolbar = False        # cover parts of the picture
    space.show_region_tool_header = False
    r3d = space.region_3d
    r3d.view_perspective = "PERSP"
    r3d.view_location = (0.0, 0.0, 1.0)
    r3d.view_rotation = Euler((1.1, 0.0, 0.7)).to_quaternion()
    r3d.view_distance = 9.0
    g.record("window_size", [window.width, window.height])
    yield 4.0           # first frames: reduced while the view "moves", then full resolution
    yield 3.0
    g.screenshot("rendered")
    g.record("view", view_state(area))
    print("SDF-TEST idle start", flush=True)
    yield 3.0           # nothing changes: nothing may render
    print("SDF-TEST idle end", flush=True)
    tree = scene.sdf_raymarch.tree
    ball = next(n for n in tree.nodes if getattr(n, "sdf_type", "") == "sphere")
    g.record("radius_before", ball.sdf_radius)
    ball.sdf_radius = ball.sdf_radius * 0.6
    g.record("radius_after", ball.sdf_radius)
    yield 4.0
    g.screenshot("edited")
    space.overlay.show_overlays = True
    yield 3.0
    g.screenshot("overlays")
    g.record("view_after", view_state(area))
    space.overlay.show_overlays = False
    r3d.view_perspective = "ORTHO"
    yield 4.0
    g.screenshot("ortho")
    g.record("view_ortho", view_state(area))
    r3d.view_perspective = "CAMERA"   # the demo's camera, zoomed and offset in the view
    r3d.view_camera_zoom = 12.0
    r3d.view_camera_offset = (0.04, -0.03)
    yield 4.0
    g.screenshot("camera")
    g.record("view_camera", view_state(area))
    print("SDF-TEST bad value", flush=True)
    ball.sdf_radius = -1.0            # a bad value: a message, and the last good frame stays
    yield 3.0
    g.screenshot("error")

g.run(steps)
'''


def crop_region(img, view, window_size):
    """The 3D view's region of a screenshot: Blender's region origin is bottom-left of the
    window, the screenshot's top-left."""
    w, h = view["width"], view["height"]
    x0 = view["x"]
    top = window_size[1] - (view["y"] + h)
    return [[img.pixel(x0 + x, top + y)[:3] for x in range(w)] for y in range(h)]


def reference(graph, view, radius=None):
    """The project's renderer drawing the same view: sRGB bytes, top row first."""
    from glsl.render import camera as camera_mod
    from glsl.render.renderer import Renderer
    w, h = view["width"], view["height"]
    cam = camera_mod.Camera(tuple(map(tuple, view["view"])), tuple(map(tuple, view["window"])),
                            (0.0, 0.0, 0.0))
    if radius is not None:
        ball = next(n for n in graph.nodes.values() if n.type == "sphere")
        ball.params["radius"] = radius
    with Renderer() as r:
        img = r.render(graph, w, h, camera=cam, samples=1, interactive=True)
    def enc(c):
        c = min(max(c, 0.0), 1.0)
        return round(255 * (12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055))
    rows = []
    for y in range(h - 1, -1, -1):
        rows.append([tuple(enc(v) for v in img.pixel(x, y)[:3]) for x in range(w)])
    hit = [[img.pixel(x, y, "stats")[2] > 0.5 for x in range(w)] for y in range(h - 1, -1, -1)]
    return rows, hit


def compare(shot, ref, step=2, mask=None):
    """(mean, fraction over 12 levels) of the largest channel difference, inside a margin
    that keeps Blender's own widgets at the region's edges out (and inside mask, if given)."""
    diffs = []
    h, w = len(ref), len(ref[0])
    for y in range(h // 10, h - h // 10, step):
        for x in range(w // 10, w - w // 10, step):
            if mask is not None and not mask[y][x]:
                continue
            diffs.append(max(abs(a - b) for a, b in zip(shot[y][x], ref[y][x])))
    return sum(diffs) / len(diffs), sum(d > 12 for d in diffs) / len(diffs)


def test_viewport_draws_the_sdf_live_and_matches_the_renderer():
    r = run_blender_session(SESSION, timeout=150)
    assert r.ok, r.summary()
    assert r.python_errors == [], r.summary()
    from sdf_nodes import demos
    graph = demos.load("seed_subtraction")
    view, size = r.data["view"], r.data["window_size"]
    shot = crop_region(read_png(r.screenshots["rendered"]), view, size)
    ref, hit = reference(graph, view)
    mean, bad = compare(shot, ref)
    # Same renderer, same view: the viewport uploads half floats and Blender's display
    # transform (Standard) encodes them, so a grey level or two, and edge pixels, differ.
    assert mean < 3.0 and bad < 0.03, (mean, bad)
    assert sum(map(sum, hit)) > 0.02 * view["width"] * view["height"]  # the SDF is in view

    # A parameter change gives the new picture.
    edited = crop_region(read_png(r.screenshots["edited"]), view, size)
    ref2, _ = reference(graph, view, radius=r.data["radius_after"])
    mean2, bad2 = compare(edited, ref2)
    assert mean2 < 3.0 and bad2 < 0.03, (mean2, bad2)
    assert compare(edited, ref)[0] > mean2 + 1.0  # and it is not the old one

    # Overlays (the grid) appear around the SDF and not over it: the SDF wrote its depth.
    over = crop_region(read_png(r.screenshots["overlays"]), r.data["view_after"], size)
    changed_on_sdf = changed_off = n_sdf = n_off = 0
    for y in range(0, len(over), 2):
        for x in range(0, len(over[0]), 2):
            d = max(abs(a - b) for a, b in zip(over[y][x], edited[y][x]))
            if hit[y][x]:
                n_sdf += 1
                changed_on_sdf += d > 24
            else:
                n_off += 1
                changed_off += d > 24
    assert changed_off > 0.002 * n_off  # grid lines in the background
    assert changed_on_sdf < 0.01 * n_sdf  # hidden behind the SDF's depth

    # Orthographic and camera views (zoom, offset) draw what the renderer draws for them.
    # (In camera view Blender darkens what lies outside the camera's frame: the SDF's own
    # pixels are compared there.)
    for shot_name, key in (("ortho", "view_ortho"), ("camera", "view_camera")):
        v = r.data[key]
        shot_v = crop_region(read_png(r.screenshots[shot_name]), v, size)
        ref_v, hit_v = reference(graph, v, radius=r.data["radius_after"])
        m, b = compare(shot_v, ref_v, mask=hit_v if shot_name == "camera" else None)
        assert m < 3.0 and b < 0.05, (shot_name, m, b)

    # A bad value: the viewport says so in red and keeps the last good frame.
    v = r.data["view_camera"]
    err = crop_region(read_png(r.screenshots["error"]), v, size)
    cam = crop_region(read_png(r.screenshots["camera"]), v, size)
    top = err[: v["height"] // 6]
    reddish = sum(1 for row in top for p in row if p[0] > 180 and p[1] < 130 and p[2] < 130)
    assert reddish > 50, reddish
    assert compare(err, cam)[0] < 1.0  # below the message, the same picture

    # Nothing renders while nothing changes.
    log = r.log
    idle = log[log.index("SDF-TEST idle start"):log.index("SDF-TEST idle end")]
    assert "SDF viewport frame" not in idle
    frames = re.findall(r"SDF viewport frame (\d+)x(\d+): render ([\d.]+) ms, readback ([\d.]+) ms, upload ([\d.]+) ms", log)
    assert frames
    full = [f for f in frames if int(f[0]) == view["width"]]
    reduced = [f for f in frames if int(f[0]) < view["width"]]
    assert full and reduced  # moving: reduced resolution, at rest: full
    w, h, rt, rb, up = full[-1]
    print(f"viewport frame {w}x{h}: render {rt} ms, readback {rb} ms, upload {up} ms")

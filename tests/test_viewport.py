"""The live viewport in a real Blender 4.3.2 window (Xvfb, llvmpipe): the extension installed
from the built zip as a user installs it, a demo scene, a 3D view switched to Rendered with the
SDF Raymarch engine, and screenshots of the X screen compared with the project's renderer
drawing the same view. Needs root (see tests/gui_harness.py); `make test-gui` runs it.

The viewport renders in a process of its own (glsl/service/), progressively; these tests wait
for its pictures by looking at the viewport's state (viewport.STATES) and measure Blender's
main thread with a 20 Hz timer whose longest gap between calls is the stall."""
import re

import pytest

from gui_harness import read_png, run_blender_session

pytestmark = pytest.mark.gui

# Shared by the sessions: waiting for pictures, the timer probe, the render process.
HELPERS = r'''
import gc
import os
import sys
import time
import gui_session as g

os.environ["SDF_RAYMARCH_LOG_TIMINGS"] = "1"
PKG = "bl_ext.user_default.sdf_raymarch"


def module(name):
    return sys.modules[f"{PKG}.{name}"]


def state():
    """The newest Rendered viewport's state (older engines' states may linger until collected;
    the SDF objects drawn in Solid mode, addon/render/scene_draw.py, have states of their own)."""
    solid = {id(s) for s in module("addon.render.scene_draw")._states.values()}
    st = [s for s in module("addon.render.viewport").STATES if id(s) not in solid]
    return max(st, key=lambda s: int(s.channel.split("-")[1])) if st else None


def converged():
    s = state()
    return s is not None and s.frame is not None and s.frame.msg["final"] and s.frame.job == s.job


def wait_for(cond, timeout, step=0.25):
    """yield from wait_for(...): True once cond() holds, False after timeout seconds."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if cond():
            return True
        yield g.Quiet(step)
    return cond()


class Probe:
    """A 20 Hz bpy.app.timers callback: the gaps between its calls are the main thread's
    stalls (Blender's own drawing included)."""

    def __init__(self):
        self.calls = []
        import bpy
        bpy.app.timers.register(self.tick, first_interval=0.05, persistent=True)  # past reloads

    def tick(self):
        self.calls.append(time.monotonic())
        return 0.05

    def gaps(self, t0, t1=None):
        t1 = t1 or time.monotonic()
        c = [t for t in self.calls if t0 <= t <= t1]
        return [b - a for a, b in zip(c, c[1:])]

    def longest(self, t0, t1=None):
        g_ = self.gaps(t0, t1)
        return max(g_) if g_ else None


def baseline_redraw_gap(probe, area, n=5):
    """Blender's own redraw of the area, as the probe sees it (no SDF work): the floor every
    stall figure stands on, which a loaded machine raises for everyone."""
    t0 = time.monotonic()
    for _ in range(n):
        area.tag_redraw()
        yield g.Quiet(0.6)
    return probe.longest(t0)


def view_state(area):
    region = next(r for r in area.regions if r.type == "WINDOW")
    r3d = area.spaces.active.region_3d
    return {"x": region.x, "y": region.y, "width": region.width, "height": region.height,
            "view": [list(row) for row in r3d.view_matrix],
            "window": [list(row) for row in r3d.window_matrix]}


def service():
    return module("addon.render.service").get()


def wait_prewarmed(timeout=240):
    """Until the render process has compiled the scene's viewport program (engine.prewarm)."""
    svc = service()
    seen = []
    def done():
        seen.extend(e for e in svc.events("prewarm") if e.get("type") == "prepared")
        return bool(seen)
    ok = yield from wait_for(done, timeout)
    return ok


def gl_stats():
    """The render process's GL objects and memory, and the pictures Blender's side holds."""
    svc = service()
    svc.send({"op": "stats", "channel": "stats"})
    found = []
    def done():
        found.extend(e for e in svc.events("stats") if e.get("type") == "stats")
        return bool(found)
    yield from wait_for(done, 30, 0.1)
    gc.collect()
    # GPUTexture objects are not tracked by the collector; the viewport's Frames hold them.
    frame_type = module("addon.render.viewport").Frame
    textures = sum(1 for o in gc.get_objects() if isinstance(o, frame_type))
    s = found[-1]
    return {"gl_objects": s["gl_objects"], "programs": s["programs"], "rss_kib": s["rss_kib"], "segments": s["segments"],
            "segment_kib": s["segment_kib"], "textures": textures, "python_objects": len(gc.get_objects())}


def setup_view(scene, demo):
    import bpy
    for obj in list(scene.objects):  # the startup cube, camera and light
        bpy.data.objects.remove(obj)
    bpy.ops.sdf.add_demo_scene(demo=demo)
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    area = g.area("VIEW_3D")
    space = area.spaces.active
    space.overlay.show_overlays = False
    space.show_gizmo = False                 # the navigation gizmo and the toolbar would
    space.show_region_toolbar = False        # cover parts of the picture
    space.show_region_tool_header = False
    return area, space
'''

SESSION = HELPERS + r'''

def steps():
    import bpy
    from mathutils import Euler
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, "seed_subtraction")
    for obj in scene.objects:  # the demo's camera and sun: only the grid should overlay
        if obj.type == "EMPTY":  # the demo's SDF object stays, its empty drawn as nothing
            obj.empty_display_type, obj.empty_display_size = "PLAIN_AXES", 0.0001
        else:
            obj.hide_set(True)
    space.shading.type = "RENDERED"
    r3d = space.region_3d
    r3d.view_perspective = "PERSP"
    r3d.view_location = (0.0, 0.0, 1.0)
    r3d.view_rotation = Euler((1.1, 0.0, 0.7)).to_quaternion()
    r3d.view_distance = 9.0
    g.record("window_size", [window.width, window.height])
    g.record("samples", scene.sdf_raymarch.viewport_samples)
    yield 0.5
    g.record("converged_1", (yield from wait_for(converged, 90)))
    g.screenshot("rendered")
    g.record("view", view_state(area))
    print("SDF-TEST idle start", flush=True)
    yield 3.0           # nothing changes: nothing may render
    print("SDF-TEST idle end", flush=True)
    tree = next(o.sdf_raymarch.tree for o in scene.objects if o.type == "EMPTY" and o.sdf_raymarch.tree)  # the demo's SDF object
    ball = next(n for n in tree.nodes if getattr(n, "sdf_type", "") == "sphere")
    g.record("radius_before", ball.sdf_radius)
    ball.sdf_radius = r_after = ball.sdf_radius * 0.6
    g.record("radius_after", ball.sdf_radius)
    yield 0.5
    g.record("converged_2", (yield from wait_for(converged, 90)))
    g.screenshot("edited")
    space.overlay.show_overlays = True
    yield 3.0
    g.screenshot("overlays")
    g.record("view_after", view_state(area))
    space.overlay.show_overlays = False
    r3d.view_perspective = "ORTHO"
    yield 0.5
    g.record("converged_3", (yield from wait_for(converged, 90)))
    g.screenshot("ortho")
    g.record("view_ortho", view_state(area))
    r3d.view_perspective = "CAMERA"   # the demo's camera, zoomed and offset in the view
    r3d.view_camera_zoom = 12.0
    r3d.view_camera_offset = (0.04, -0.03)
    yield 0.5
    g.record("converged_4", (yield from wait_for(converged, 90)))
    g.screenshot("camera")
    g.record("view_camera", view_state(area))
    g.record("shown", list(state().shown))
    print("SDF-TEST bad value", flush=True)
    ball.sdf_radius = -1.0            # a bad value: a message, and the last good frame stays
    yield 3.0
    g.screenshot("error")
    # A panoramic camera in camera view: its own projection inside the camera frame.
    ball.sdf_radius = r_after
    cam = scene.camera.data
    cam.type = "PANO"
    cam.panorama_type = "EQUIRECTANGULAR"
    cam.latitude_min, cam.latitude_max = -1.0, 0.6
    cam.longitude_min, cam.longitude_max = -1.6, 1.6
    yield 0.5
    g.record("converged_5", (yield from wait_for(converged, 120)))
    g.screenshot("panorama")
    region = next(r for r in area.regions if r.type == "WINDOW")
    sc = module("addon.render.scene_camera")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    g.record("view_panorama", view_state(area))
    g.record("panorama_frame", sc.camera_frame(scene, scene.camera, region, r3d))
    g.record("panorama_camera", module("addon.render.viewport").camera_mod.to_dict(
        sc.view_camera(depsgraph, region, r3d)))

g.run(steps)
'''


def crop_region(img, view, window_size):
    """The 3D view's region of a screenshot: Blender's region origin is bottom-left of the
    window, the screenshot's top-left."""
    w, h = view["width"], view["height"]
    x0 = view["x"]
    top = window_size[1] - (view["y"] + h)
    return [[img.pixel(x0 + x, top + y)[:3] for x in range(w)] for y in range(h)]


def reference(graph, view, radius=None, samples=1, renderer=None, camera=None):
    """The project's renderer drawing the same view (or `camera`, as camera.to_dict gives it):
    sRGB bytes, top row first."""
    from glsl.render import camera as camera_mod
    from glsl.render.renderer import Renderer
    w, h = view["width"], view["height"]
    window = view["window"]
    ortho = abs(window[3][2]) < 1e-9 and abs(window[3][3] - 1.0) < 1e-9  # an orthographic projection's last row
    cam = camera_mod.Camera(tuple(map(tuple, view["view"])), tuple(map(tuple, window)), (0.0, 0.0, 0.0), ortho)
    if camera is not None:
        cam = camera_mod.from_dict(camera)
    if radius is not None:
        ball = next(n for n in graph.nodes.values() if n.type == "sphere")
        ball.params["radius"] = radius
    if renderer is None:
        with Renderer() as r:
            img = r.render(graph, w, h, camera=cam, samples=samples)
    else:
        img = renderer.render(graph, w, h, camera=cam, samples=samples)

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


PICTURE = re.compile(r"SDF viewport picture t=([\d.]+) (\d+)x(\d+) of (\d+)x(\d+) \(1/(\d+)\) pass (\d+)/(\d+) "
                     r"sample (\d+)/(\d+)( final)?: elapsed (\d+) ms, copy ([\d.]+) ms, hand-over ([\d.]+) ms, "
                     r"upload ([\d.]+) ms")


def pictures(log):
    return [dict(t=float(m[0]), w=int(m[1]), h=int(m[2]), stride=int(m[5]), pass_=int(m[6]),
                 passes=int(m[7]), final=bool(m[10]), copy=float(m[12]), handover=float(m[13]),
                 upload=float(m[14]))
            for m in PICTURE.findall(log)]


def test_viewport_draws_the_sdf_live_and_matches_the_renderer():
    r = run_blender_session(SESSION, timeout=400)
    assert r.ok, r.summary()
    assert r.python_errors == [], r.summary()
    for k in range(1, 5):
        assert r.data[f"converged_{k}"], k
    from sdf_nodes import demos
    from glsl.render.renderer import Renderer
    graph = demos.load("seed_subtraction")
    view, size, samples = r.data["view"], r.data["window_size"], r.data["samples"]
    renderer = Renderer()
    shot = crop_region(read_png(r.screenshots["rendered"]), view, size)
    ref, hit = reference(graph, view, samples=samples, renderer=renderer)
    mean, bad = compare(shot, ref)
    # The converged picture is the renderer's image with the viewport's samples: the
    # viewport uploads half floats and Blender's display transform (Standard) encodes them,
    # so a grey level or two, and edge pixels, differ.
    assert mean < 3.0 and bad < 0.03, (mean, bad)
    assert sum(map(sum, hit)) > 0.02 * view["width"] * view["height"]  # the SDF is in view

    # A parameter change gives the new picture.
    edited = crop_region(read_png(r.screenshots["edited"]), view, size)
    ref2, _ = reference(graph, view, radius=r.data["radius_after"], samples=samples, renderer=renderer)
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
        ref_v, hit_v = reference(graph, v, radius=r.data["radius_after"], samples=samples, renderer=renderer)
        m, b = compare(shot_v, ref_v, mask=hit_v if shot_name == "camera" else None)
        assert m < 3.0 and b < 0.05, (shot_name, m, b)
        # and the SDF is in the picture (an orthographic view once drew nothing, like its reference)
        assert sum(map(sum, hit_v)) > 0.02 * v["width"] * v["height"], shot_name
    renderer.release()

    # A bad value: the viewport says so in red and keeps the last good frame.
    v = r.data["view_camera"]
    err = crop_region(read_png(r.screenshots["error"]), v, size)
    cam = crop_region(read_png(r.screenshots["camera"]), v, size)
    top = err[: v["height"] // 6]
    reddish = sum(1 for row in top for p in row if p[0] > 180 and p[1] < 130 and p[2] < 130)
    assert reddish > 50, reddish
    assert compare(err, cam)[0] < 1.0  # below the message, the same picture

    # A panoramic camera in camera view: the picture inside the camera frame is the
    # renderer's image of that camera fitted to the frame, and the frame is where Blender
    # draws it (Blender darkens what lies outside it: just outside, the screenshot is darker
    # than the renderer's picture; just inside, it is the same).
    assert r.data["converged_5"]
    v = r.data["view_panorama"]
    x0, y0, fw, fh = r.data["panorama_frame"]
    pano = crop_region(read_png(r.screenshots["panorama"]), v, size)
    ref_p, _ = reference(graph, v, radius=r.data["radius_after"], samples=samples,
                         camera=r.data["panorama_camera"])
    top = v["height"] - (y0 + fh)  # the frame's top row, counted from the top
    inside = [(x, y) for y in range(round(top) + 3, round(top + fh) - 3, 3)
              for x in range(round(x0) + 3, round(x0 + fw) - 3, 3)]
    d_in = [max(abs(a - b) for a, b in zip(pano[y][x], ref_p[y][x])) for x, y in inside]
    assert sum(d_in) / len(d_in) < 3.0 and sum(d > 12 for d in d_in) < 0.05 * len(d_in)
    rim = [(round(x0) - 3, y) for y in range(round(top) + 3, round(top + fh) - 3, 3) if round(x0) - 3 >= 0]
    rim += [(round(x0 + fw) + 2, y) for y in range(round(top) + 3, round(top + fh) - 3, 3)
            if round(x0 + fw) + 2 < v["width"]]
    assert rim
    darker = sum(sum(pano[y][x]) < 0.8 * sum(ref_p[y][x]) for x, y in rim)
    assert darker > 0.9 * len(rim), (darker, len(rim))
    # and it is not the perspective picture of the same camera
    assert compare(pano, crop_region(read_png(r.screenshots["camera"]), r.data["view_camera"], size))[0] > 3.0

    # Nothing renders while nothing changes.
    log = r.log
    idle = log[log.index("SDF-TEST idle start"):log.index("SDF-TEST idle end")]
    assert "SDF viewport picture" not in idle and "SDF render process: view job" not in idle
    pics = pictures(log)
    assert pics and any(p["stride"] > 1 for p in pics) and any(p["final"] for p in pics)
    shown = [tuple(s) for s in r.data["shown"]]
    assert shown == sorted(shown)  # never an older picture after a newer one
    full = [p for p in pics if p["w"] == view["width"]]
    print(f"viewport picture {full[-1]['w']}x{full[-1]['h']}: hand-over {full[-1]['handover']} ms, "
          f"upload {full[-1]['upload']} ms")


CITY = HELPERS + r'''
DEMO = %(demo)r

def steps():
    import bpy
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, DEMO)
    space.region_3d.view_perspective = "CAMERA"
    scene.camera.data.show_passepartout = False  # it would darken the picture outside the frame
    scene.sdf_raymarch.viewport_samples = 1
    probe = Probe()
    # The demo's tree changed: the engine has the render process compile its program now.
    g.record("prewarmed", (yield from wait_prewarmed()))
    g.record("baseline_gap", (yield from baseline_redraw_gap(probe, area)))
    t_switch = time.monotonic()
    space.shading.type = "RENDERED"
    ok = yield from wait_for(converged, 400, 0.1)
    t_done = time.monotonic()
    s = state()
    g.record("converged", ok)
    g.record("first_picture_s", s.first_shown - t_switch if s.first_shown else None)
    g.record("converged_s", t_done - t_switch)
    g.record("longest_gap", probe.longest(t_switch, t_done))
    # After the first picture: Blender's first draw of an image through its display
    # transform compiles that shader (on llvmpipe a few hundred ms, once per session, for any
    # engine); what follows is the steady state of rendering and refining.
    g.record("longest_gap_after_first", probe.longest(s.first_shown + 0.1, t_done))
    c = [t for t in probe.calls if t_switch <= t <= t_done]
    g.record("big_gaps", [(round(a - t_switch, 2), round(b - a, 3)) for a, b in zip(c, c[1:]) if b - a > 0.15])
    g.record("slow_draws", [(round(t - t_switch, 2), round(d, 3)) for t, d in s.slow_draws])
    g.record("draw_max", s.draw_max)
    g.record("update_max", s.update_max)
    g.record("final", {k: v for k, v in s.frame.msg.items() if k != "stats"})
    g.record("view", view_state(area))
    g.record("window_size", [window.width, window.height])
    g.screenshot("converged")
    # Blender redrawing the view with the converged picture on it and nothing new to upload:
    # what every redraw of a Rendered view costs here (the display transform and the depth
    # pass over the whole region, on the CPU under llvmpipe).
    g.record("baseline_rendered_gap", (yield from baseline_redraw_gap(probe, area)))
    # The bare full-resolution render of the same view, in the same process, for the ratio.
    job = s.frame.msg
    svc = service()
    region = next(r for r in area.regions if r.type == "WINDOW")
    vp = module("addon.render.viewport")
    t0 = time.monotonic()
    svc.send({"op": "render", "channel": "bare", "job": svc.new_job(), "graph": s.graph_key,
              "settings": dict(s.settings, samples=1), "interactive": True, "tile": 512,
              "camera": vp.camera_mod.to_dict(module("addon.render.scene_camera").view_camera(
                  bpy.context.evaluated_depsgraph_get(), region, space.region_3d)),
              "width": region.width, "height": region.height})
    got = []
    def image():
        got.extend(e for e in svc.events("bare") if e.get("type") in ("image", "error"))
        return bool(got)
    yield from wait_for(image, 400, 0.1)
    g.record("bare_s", time.monotonic() - t0)
    g.record("bare", {k: v for k, v in got[-1].items() if k not in ("planes",)})
    if got[-1].get("seg") is not None:
        svc.release(got[-1]["seg"])

g.run(steps)
'''


@pytest.mark.parametrize("demo", ["city", "cell_city"])
def test_city_the_main_thread_never_stalls_and_the_picture_converges_to_the_renderers(demo):
    """The issue's measurement: the city demo in camera view at the default window size,
    switched to Rendered. Blender's main thread keeps running, a first picture comes long
    before a full frame could, and the converged picture is the renderer's image. The same
    for the city of one building sized per cell (fields, Cell)."""
    r = run_blender_session(CITY % {"demo": demo}, timeout=900, name=f"city_{demo}")
    assert r.ok, r.summary()
    d = r.data
    assert d["prewarmed"] and d["converged"], d
    bare = d["bare_s"]
    # Stall: Blender's own redraw on this machine (in Solid, and of the Rendered view with
    # its picture) plus a generous margin, and never the seconds a frame takes; our code on
    # the main thread in milliseconds. On a quiet machine the bound is the 250 ms.
    baseline = max(d["baseline_gap"], d["baseline_rendered_gap"])
    bound = max(0.25, 2.0 * baseline + 0.1)
    print(f"city: first picture {d['first_picture_s']:.2f} s, converged {d['converged_s']:.1f} s, "
          f"bare render {bare:.1f} s (ratio {d['converged_s'] / bare:.2f}), longest gap "
          f"{d['longest_gap']:.3f} s, after the first picture {d['longest_gap_after_first']:.3f} s (redraw alone: Solid {d['baseline_gap']:.3f} s, Rendered "
          f"{d['baseline_rendered_gap']:.3f} s), "
          f"view_draw max {1000 * d['draw_max']:.1f} ms, view_update max {1000 * d['update_max']:.1f} ms, "
          f"passes {d['final']['passes']}")
    assert d["longest_gap_after_first"] < bound, (d["longest_gap_after_first"], bound)
    assert d["longest_gap"] < bound + 1.0, (d["longest_gap"], bound)
    assert d["draw_max"] < 1.0 and d["update_max"] < 0.25, d
    assert d["first_picture_s"] < 0.25 * bare, (d["first_picture_s"], bare)
    # Converged within a generous factor of one bare render (the aim is 1.3; the machine is
    # shared, and every bounded draw pays its scheduling there).
    assert d["converged_s"] < 3.0 * bare + 5.0, (d["converged_s"], bare)

    from glsl.render.renderer import Renderer
    from sdf_nodes import demos
    graph = demos.load(demo)
    view, size = d["view"], d["window_size"]
    shot = crop_region(read_png(r.screenshots["converged"]), view, size)
    with Renderer() as renderer:
        ref, hit = reference(graph, view, samples=1, renderer=renderer)
    mean, bad = compare(shot, ref)
    assert mean < 3.0 and bad < 0.05, (mean, bad)


ROTATE = HELPERS + r'''

def steps():
    import bpy
    from mathutils import Quaternion
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, "building")
    for obj in scene.objects:
        if obj.type == "EMPTY":  # the demo's SDF object stays, its empty drawn as nothing
            obj.empty_display_type, obj.empty_display_size = "PLAIN_AXES", 0.0001
        else:
            obj.hide_set(True)
    r3d = space.region_3d
    r3d.view_perspective = "PERSP"
    space.shading.type = "RENDERED"
    g.record("window_size", [window.width, window.height])
    g.record("samples", scene.sdf_raymarch.viewport_samples)
    g.record("converged_first", (yield from wait_for(converged, 240)))
    before = yield from gl_stats()
    first_job = state().job
    base = r3d.view_rotation.copy()
    # 200 changes of the view while it refines: a step every 20 ms, a longer rest now and
    # then so some pictures (coarse ones) arrive in between.
    for k in range(200):
        r3d.view_rotation = base @ Quaternion((0.0, 0.0, 1.0), 0.003 * k)
        area.tag_redraw()
        yield g.Quiet(0.25 if k % 25 == 24 else 0.02)
    g.record("jobs", state().job - first_job)
    g.record("converged_last", (yield from wait_for(converged, 240)))
    s = state()
    g.record("final_job_is_newest", s.frame.job == s.job)
    g.record("shown", list(s.shown))
    g.screenshot("final")
    g.record("view", view_state(area))
    after = yield from gl_stats()
    g.record("before", before)
    g.record("after", after)
    # A coarse picture, kept by Pause: drawn upscaled without blur.
    scene.sdf_raymarch.viewport_budget = 10
    old_job = state().job
    r3d.view_rotation = base
    area.tag_redraw()
    def coarse():
        st = state()
        return st.job > old_job and st.frame is not None and st.frame.job == st.job
    yield from wait_for(coarse, 60, 0.02)
    scene.sdf_raymarch.viewport_pause = True
    stride = state().frame.stride
    yield g.Quiet(1.5)
    g.record("coarse_stride", stride)
    g.record("paused_stride", state().frame.stride)
    g.record("paused_status", module("addon.render.viewport").status_text(state()))
    g.screenshot("coarse")
    g.record("view_coarse", view_state(area))

g.run(steps)
'''


def test_moving_the_view_while_it_refines_shows_the_newest_view_and_grows_nothing():
    r = run_blender_session(ROTATE, timeout=900)
    assert r.ok, r.summary()
    d = r.data
    assert d["converged_first"] and d["converged_last"], d
    shown = [tuple(s) for s in d["shown"]]
    assert shown == sorted(shown) and len(set(shown)) == len(shown)  # no stale picture after a newer one
    assert d["final_job_is_newest"]                                 # the newest view won
    assert d["jobs"] >= 100, d["jobs"]                               # the changes reached the process
    # Superseded views were dropped unfinished: converged pictures only for the view before
    # the changes and the last one.
    assert sum(p["final"] for p in pictures(r.log)) == 2, [p for p in pictures(r.log) if p["final"]]
    before, after = d["before"], d["after"]
    print(f"200 view changes: GL objects {before['gl_objects']} -> {after['gl_objects']}, "
          f"render process {before['rss_kib']} -> {after['rss_kib']} KiB, GPU textures "
          f"{before['textures']} -> {after['textures']} pictures, Python objects "
          f"{before['python_objects']} -> {after['python_objects']}")
    assert after["gl_objects"] <= before["gl_objects"]
    assert 1 <= after["textures"] <= before["textures"]  # one picture (its textures) on screen
    # the shared-memory segments the pictures travel in are a pool of at most MAX_SEGMENTS
    # (glsl/service/server.py), kept for the next pictures: what the process holds besides
    # them must not grow (a picture of this view is 15 MB, a segment more took it over 30 MB)
    grown = (after["rss_kib"] - after["segment_kib"]) - (before["rss_kib"] - before["segment_kib"])
    assert grown < 30 * 1024, (before, after)
    assert after["python_objects"] - before["python_objects"] < 5000

    from sdf_nodes import demos
    graph = demos.load("building")
    view, size = d["view"], d["window_size"]
    shot = crop_region(read_png(r.screenshots["final"]), view, size)
    ref, _ = reference(graph, view, samples=d["samples"])
    mean, bad = compare(shot, ref)
    assert mean < 3.0 and bad < 0.03, (mean, bad)

    # Paused on a coarse picture: it stays, and it is drawn in sharp blocks of the picture's
    # stride from the region's lower-left corner (Blender's linear filter may blend the two
    # pixels at a block's edge: the picture arrives enlarged, progressive.upscale).
    s = d["coarse_stride"]
    assert d["paused_stride"] == s and d["paused_status"] == "SDF: paused"
    assert s >= 4, s
    v = d["view_coarse"]
    img = crop_region(read_png(r.screenshots["coarse"]), v, size)
    h = len(img)
    inside = across = inside_diff = across_diff = 0
    for y in range(h // 10, h - h // 10):
        row = img[h - 1 - y]          # rows from the bottom, as the blocks are
        for x in range(v["width"] // 10, v["width"] - v["width"] // 10):
            # (Blender dithers its display output: a grey level or two between neighbours.)
            differs = max(abs(a - b) for a, b in zip(row[x], row[x + 1])) > 3
            edge = min((x + 1) % s, s - (x + 1) % s)
            # inside: both pixels of the pair, and the row, a pixel or more from a block's edge
            if edge >= 2 and min(y % s, s - 1 - y % s) >= 1:
                inside += 1
                inside_diff += differs
            elif edge == 0:
                across += 1
                across_diff += differs
    assert inside_diff < 0.01 * inside, (inside_diff, inside)   # flat inside a block
    # and a picture, not a flat colour: blocks differ from their neighbours (less often the
    # larger they are: at 1/32 of the resolution about 7 % of the building's block edges)
    assert across_diff > 0.03 * across, (s, across_diff, across)


QUIT = HELPERS + r'''

def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def sdf_threads():
    import threading
    return sorted(t.name for t in threading.enumerate() if t.name.startswith("sdf"))


def steps():
    import bpy
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, "city")
    space.shading.type = "RENDERED"
    def shown():
        st = state()
        return st is not None and st.frame is not None
    g.record("first", (yield from wait_for(shown, 240)))
    pid = service().pid
    g.record("pid", pid)
    g.record("threads_during", sdf_threads())
    g.record("refining", not state().frame.msg["final"])
    if UNREGISTER:
        # Unregister during a frame: the process and the client's threads go. (Enabling it
        # again in the same session is left out: Blender 4.3 crashes when this add-on
        # registers again in a window, as it did before the render process.)
        bpy.ops.preferences.addon_disable(module=PKG)
        yield 1.0
        g.record("alive_after_disable", alive(pid))
        g.record("threads_after_disable", sdf_threads())
    # Otherwise the session ends here: Blender quits during this frame.

g.run(steps)
'''


def test_unregistering_or_quitting_during_a_frame_leaves_no_process_or_thread():

    def gone(pid):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().split()[2] == "Z"
        except FileNotFoundError:
            return True

    r = run_blender_session("UNREGISTER = True\n" + QUIT, timeout=600, name="unregister_during_a_frame")
    # Blender 4.3 segfaults when it quits after this add-on was disabled in a window whose
    # view was in Rendered shading; it did so before the render process too (checked with
    # the add-on as of 8a7ec99). What is tested was recorded before the quit.
    assert r.ok or r.returncode == 139, r.summary()
    assert r.python_errors == [], r.summary()
    d = r.data
    assert d["first"] and d["refining"], d
    assert d["threads_during"], d          # the client's reader and writer threads
    assert not d["alive_after_disable"] and d["threads_after_disable"] == [], d

    r = run_blender_session("UNREGISTER = False\n" + QUIT, timeout=600, name="quit_during_a_frame")
    assert r.ok, r.summary()
    d = r.data
    assert d["first"] and d["refining"], d
    # Blender has quit during the frame: its render process is gone too (the chroot shares
    # this machine's process ids).
    assert gone(d["pid"]), d["pid"]



RANDOM = HELPERS + r"""
import random


def float_props(node):
    out = []
    for p in node.bl_rna.properties:
        if p.identifier.startswith("sdf_") and p.type == "FLOAT" and not p.is_readonly:
            out.append(p)
    return out


def steps():
    import bpy
    from mathutils import Quaternion
    rng = random.Random(SEED)
    window = bpy.context.window_manager.windows[0]
    scene = window.scene
    area, space = setup_view(scene, "seed_more_booleans")
    for obj in scene.objects:
        if obj.type == "EMPTY":  # the demo's SDF object stays, its empty drawn as nothing
            obj.empty_display_type, obj.empty_display_size = "PLAIN_AXES", 0.0001
        else:
            obj.hide_set(True)
    path = os.path.join(g.SESSION_DIR, "random.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.revert_mainfile()  # undo starts here: never back to before the demo was added
    probe = Probe()
    area = g.area("VIEW_3D")
    space = area.spaces.active
    space.shading.type = "RENDERED"
    g.record("converged_first", (yield from wait_for(converged, 240)))
    before = yield from gl_stats()
    quiet = []          # (start, end): waits after an action, where only rendering happens
    actions = []
    added = []          # names of the nodes this session inserted: (union, sphere)
    t_end = time.monotonic() + DURATION
    while time.monotonic() < t_end:
        window = bpy.context.window_manager.windows[0]  # a reload gives new ones
        scene = window.scene
        area = g.area("VIEW_3D")
        space = area.spaces.active
        tree = next(o.sdf_raymarch.tree for o in scene.objects if o.type == "EMPTY" and o.sdf_raymarch.tree)  # the demo's SDF object
        kind = rng.choice(["edit"] * 5 + ["view"] * 4 + ["undo", "redo", "shading", "add", "delete", "reload"])
        heavy = False
        if kind == "edit":
            nodes = [n for n in tree.nodes if float_props(n)]
            node = rng.choice(nodes)
            p = rng.choice(float_props(node))
            if p.array_length:
                v = list(getattr(node, p.identifier))
                i = rng.randrange(len(v))
                v[i] = v[i] * rng.uniform(0.9, 1.1)
                setattr(node, p.identifier, v)
            else:
                v = getattr(node, p.identifier) * rng.uniform(0.85, 1.15)
                setattr(node, p.identifier, min(max(v, p.soft_min), p.soft_max))
            bpy.ops.ed.undo_push(message="random edit")
        elif kind == "view":
            r3d = space.region_3d
            r3d.view_rotation = r3d.view_rotation @ Quaternion((0.0, 0.0, 1.0), rng.uniform(-0.2, 0.2))
        elif kind in ("undo", "redo"):
            with bpy.context.temp_override(window=window, area=area):
                try:
                    (bpy.ops.ed.undo if kind == "undo" else bpy.ops.ed.redo)()
                except RuntimeError:
                    pass  # nothing to undo or redo
            heavy = True
        elif kind == "shading":
            space.shading.type = rng.choice(["SOLID", "WIREFRAME", "RENDERED", "RENDERED"])
            heavy = True
        elif kind == "add" and not added:
            out = next(n for n in tree.nodes if n.bl_idname == "SdfOutputNode")
            src = out.inputs[0].links[0].from_node
            u = tree.nodes.new("SdfUnionNode")
            ball = tree.nodes.new("SdfSphereNode")
            ball.sdf_center = (rng.uniform(-3, 3), -4.0, rng.uniform(1, 8))
            ball.sdf_radius = rng.uniform(0.5, 1.5)
            tree.links.new(src.outputs[0], u.inputs[0])
            tree.links.new(ball.outputs[0], u.inputs[1])
            tree.links.new(u.outputs[0], out.inputs[0])
            added[:] = [u.name, ball.name]
            bpy.ops.ed.undo_push(message="random add")
        elif kind == "delete" and added:
            u, ball = (tree.nodes.get(n) for n in added)
            out = next(n for n in tree.nodes if n.bl_idname == "SdfOutputNode")
            if u is not None and u.inputs[0].links:
                tree.links.new(u.inputs[0].links[0].from_node.outputs[0], out.inputs[0])
            for n in (u, ball):
                if n is not None:
                    tree.nodes.remove(n)
            added[:] = []
            bpy.ops.ed.undo_push(message="random delete")
        elif kind == "reload":
            bpy.ops.wm.revert_mainfile()
            added[:] = []
            heavy = True
        else:
            continue
        actions.append(kind)
        area = g.area("VIEW_3D")
        area.tag_redraw()
        t0 = time.monotonic()
        yield g.Quiet(rng.uniform(0.05, 0.6))
        quiet.append((t0 + (1.0 if heavy else 0.0), time.monotonic()))
    # The end: Rendered, converged, the picture and the scene as it is now.
    space = g.area("VIEW_3D").spaces.active
    area = g.area("VIEW_3D")
    space.shading.type = "RENDERED"
    yield 0.5
    g.record("converged_last", (yield from wait_for(converged, 240)))
    after = yield from gl_stats()
    s = state()
    g.record("actions", actions)
    gaps = [probe.longest(a, b) for a, b in quiet if b > a]
    g.record("longest_quiet_gap", max(x for x in gaps if x is not None))
    g.record("baseline_gap", (yield from baseline_redraw_gap(probe, area)))
    g.record("draw_failure", s.draw_failure)
    g.record("error", s.error or s.render_error)
    g.record("before", before)
    g.record("after", after)
    g.record("samples", bpy.context.scene.sdf_raymarch.viewport_samples)
    api = module("addon.api")
    graph, _ = api.render_graph(bpy.context.scene)
    g.record("graph", graph.dumps())
    g.screenshot("final")
    g.record("view", view_state(area))
    g.record("window_size", [window.width, window.height])

g.run(steps)
"""


def test_a_random_session_leaves_no_error_no_stall_no_growth_and_the_right_picture():
    """A minute and a half of parameter edits, undo and redo, view changes, shading switches,
    file reloads and nodes added and deleted, in a seeded random order."""
    import random
    seed = random.randrange(1 << 30)
    r = run_blender_session(f"SEED = {seed}\nDURATION = 90.0\n" + RANDOM, timeout=900)
    assert r.ok, (seed, r.summary())
    assert r.python_errors == [], (seed, r.summary())
    d = r.data
    assert d["converged_first"] and d["converged_last"], (seed, d)
    assert d["draw_failure"] is None and d["error"] is None, (seed, d)
    assert len(d["actions"]) > 50 and {"edit", "view", "reload"} <= set(d["actions"]), (seed, d["actions"])
    bound = max(0.25, 2.0 * d["baseline_gap"] + 0.1)
    print(f"random session (seed {seed}): {len(d['actions'])} actions, longest gap while rendering "
          f"{d['longest_quiet_gap']:.3f} s (bound {bound:.3f} s), GL objects {d['before']['gl_objects']} -> "
          f"{d['after']['gl_objects']} ({d['before']['programs']} -> {d['after']['programs']} programs), "
          f"render process {d['before']['rss_kib']} -> {d['after']['rss_kib']} KiB, Python objects "
          f"{d['before']['python_objects']} -> {d['after']['python_objects']}")
    assert d["longest_quiet_gap"] < bound, (seed, d["longest_quiet_gap"], bound)
    # Programs are cached by the scene's code (added and deleted nodes make a second one, an
    # edit never does); everything else the process holds stays as it was.
    b, a = d["before"], d["after"]
    assert a["gl_objects"] - 2 * a["programs"] <= b["gl_objects"] - 2 * b["programs"], (seed, b, a)
    assert a["programs"] <= b["programs"] + 2, (seed, b, a)
    # Memory: each program the cache holds keeps llvmpipe's compiled code, 74 to 165 MB for
    # the city measured in a plain process (a second and third variant of it); past that,
    # nothing may grow by more than 60 MB (one 1057x692 picture is 11 MB: a leak of pictures
    # or segments over 250 actions would pass it many times over).
    allowance = 60 * 1024 + 170 * 1024 * max(0, a["programs"] - b["programs"])
    assert a["rss_kib"] - b["rss_kib"] < allowance, (seed, b, a)
    assert a["python_objects"] - b["python_objects"] < 20000, (seed, b, a)

    from sdf_nodes import Graph
    graph = Graph.loads(d["graph"])
    view, size = d["view"], d["window_size"]
    shot = crop_region(read_png(r.screenshots["final"]), view, size)
    ref, _ = reference(graph, view, samples=d["samples"])
    mean, bad = compare(shot, ref)
    assert mean < 3.0 and bad < 0.03, (seed, mean, bad)

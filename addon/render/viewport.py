"""The live viewport: the SDF raymarched into Blender's 3D view in Rendered shading.

Nothing here renders. view_draw hands the render process (service.py, glsl/service/) the
view as a job, newest wins, and draws the newest picture it has sent back: the process
renders progressively (glsl/render/progressive.py), a first picture at the resolution that
fits the time budget, then finer passes and anti-aliasing samples until it converges to the
F12 image of the view, then nothing. Everything on Blender's main thread is bounded: reading
a queue, uploading a finished picture as a GPUTexture, drawing it (a coarse one arrives
enlarged, so the linear filter Blender's Python API imposes blurs only the edges of its
blocks) and its depth for the overlays.

The settings (Render Properties > SDF Raymarch > Viewport): the time budget of the first
picture after a change, the viewport samples, the lowest resolution, and a pause that keeps
the last picture.
"""
import collections
import itertools
import os
import threading
import time
import weakref

import bpy
import gpu
from gpu_extras.batch import batch_for_shader

from ...glsl.render import camera as camera_mod
from ...glsl.render import progressive
from ...sdf_nodes import SceneError, fields
from . import scene_camera, service

SHADER_DIR = os.path.dirname(os.path.abspath(__file__))  # depth_vert.glsl, depth_frag.glsl beside this file
_channels = itertools.count(1)
# Every viewport's state while its engine lives: what tests and the console can look at
# (frames shown, the picture, the status) without reaching into Blender's engine instances.
STATES = weakref.WeakSet()


def log_timings():
    """SDF_RAYMARCH_LOG_TIMINGS=1 prints each picture's size, pass and hand-over times."""
    return bool(os.environ.get("SDF_RAYMARCH_LOG_TIMINGS"))


def _load_shader_source(name):
    with open(os.path.join(SHADER_DIR, name), encoding="utf-8") as f:
        return f.read()


def picture_shader(name, samplers, fragment, constants=(), defines=()):
    """A shader drawing a picture from the render process over the view: the full-region
    triangle of depth_vert.glsl, `samplers` (FLOAT_2D, units in order), `fragment` from this
    folder writing the picture's depth (gl_FragDepth) for Blender's depth test; `constants`:
    (type, name) push constants it reads besides projection and uvScale; `defines`: names
    #defined for the fragment (a variant of it)."""
    info = gpu.types.GPUShaderCreateInfo()
    for define in defines:
        info.define(define)
    iface = gpu.types.GPUStageInterfaceInfo(name)
    iface.smooth("VEC2", "uv")
    info.vertex_in(0, "VEC2", "pos")
    info.vertex_out(iface)
    for unit, sampler in enumerate(samplers):
        info.sampler(unit, "FLOAT_2D", sampler)
    info.push_constant("VEC4", "projection")
    info.push_constant("VEC2", "uvScale")
    for kind, constant in constants:
        info.push_constant(kind, constant)
    info.fragment_out(0, "VEC4", "fragColor")
    if hasattr(info, "depth_write"):
        info.depth_write("ANY")
    info.vertex_source(_load_shader_source("depth_vert.glsl"))
    info.fragment_source(_load_shader_source(fragment))
    return gpu.shader.create_from_info(info)


_depth_shader = None


def depth_shader():
    global _depth_shader
    if _depth_shader is None:
        _depth_shader = picture_shader("sdf_depth_iface", ("depthTexture",), "depth_frag.glsl")
    return _depth_shader


class Frame:
    """A picture from the render process as GPU textures on Blender's side: the lattice of
    every stride-th pixel of a full x full_h view, packed (width x height)."""

    def __init__(self, svc, msg, previous=None, depth_msg=None):
        t0 = time.perf_counter()
        w, h = msg["width"], msg["height"]
        self.msg = msg
        self.job, self.seq = msg["job"], msg["seq"]
        self.width, self.height, self.stride = w, h, msg["stride"]
        self.texel = msg.get("texel", self.stride)  # view pixels per texture pixel
        self.full = tuple(msg["full"])
        fmt = os.environ.get("SDF_RAYMARCH_VIEWPORT_FORMAT", "RGBA16F")
        self.color = _texture(svc, msg["seg"], msg["color"], (w, h), fmt, 4 * w * h)
        self.depth_known = True
        if msg["depth"] is not None:
            self.depth = _texture(svc, msg["seg"], msg["depth"], (w, h), "R32F", w * h)
        elif depth_msg is not None and (depth_msg["width"], depth_msg["height"]) == (w, h):
            # the picture that carried this surface's depth was passed over for a newer one
            self.depth = _texture(svc, depth_msg["seg"], depth_msg["depth"], (w, h), "R32F", w * h)
        elif previous is not None and (previous.width, previous.height) == (w, h) and previous.job == self.job:
            self.depth = previous.depth  # samples do not move the surface: the same depth
            self.depth_known = previous.depth_known
        else:
            self.depth = gpu.types.GPUTexture((w, h), format="R32F")
            self.depth_known = False  # zeros: drawing it beside meshes would hide them
        self.upload = time.perf_counter() - t0
        self.received = msg.get("received")
        if log_timings():
            handover = (msg["received"] - msg["sent"]) if msg.get("received") else 0.0
            print(f"SDF viewport picture t={time.monotonic():.3f} {w // (self.stride // self.texel)}x{h // (self.stride // self.texel)} of {self.full[0]}x{self.full[1]} (1/{self.stride}) "
                  f"pass {msg['pass'] + 1}/{msg['passes']} sample {msg['sample']}/{msg['samples']}"
                  f"{' final' if msg['final'] else ''}: elapsed {1000 * msg['elapsed']:.0f} ms, "
                  f"copy {1000 * msg['copy']:.1f} ms, hand-over {1000 * handover:.1f} ms, "
                  f"upload {1000 * self.upload:.1f} ms", flush=True)

    @property
    def uv_scale(self):
        """The part of the packed texture that covers the view (its last column and row may
        reach past the view's edge)."""
        return (self.full[0] / (self.texel * self.width), self.full[1] / (self.texel * self.height))


def _texture(svc, seg, where, size, fmt, floats):
    offset, nbytes = where
    view = svc.view(seg, offset, nbytes)
    try:
        buf = gpu.types.Buffer("FLOAT", floats, view)
        tex = gpu.types.GPUTexture(size, format=fmt, data=buf)
        del buf
    finally:
        view.release()
    return tex


class ViewportState:
    """Per-viewport state kept on the engine instance."""

    def __init__(self):
        self.channel = f"view-{next(_channels)}"
        self.frame = None
        self.error = None            # a problem with the scene (view_update)
        self.render_error = None     # a problem rendering it (the render process)
        self.camera_error = None     # a scene camera the renderer cannot draw (camera view)
        self.graph = None
        self.graph_key = None        # the graph as JSON text: compared, and sent as it is
        self.settings = None
        self.submitted_key = None
        self.job = None              # the newest job sent
        self.job_started = 0.0
        self.status = None           # "Compiling shader…" from the process, for the newest job
        self.rest = None             # the newest job's folding at rest: "compiling", "switched", ...
        self.upgrade = None          # drawn by the interpreter (a shape edit): "compiling", "switched"
        self.interpreter = None      # the interpreter made ready for shape edits: "compiling", "ready", "off"
        self.notes = {}              # the newest "rest", "upgrade" and "interpreter" messages, reasons and times with them
        self.paused = False
        self.draw_failure = None
        self.frames_shown = 0
        self.first_shown = None      # time.monotonic() of the first picture of the newest job
        # For tests and the console: the longest view_draw (seconds of Blender's main thread
        # spent here, uploads included) and the pictures shown, (job, seq) in order.
        self.draw_max = 0.0
        self.update_max = 0.0        # the longest view_update (the tree read into a Graph)
        self.slow_draws = collections.deque(maxlen=100)  # (time.monotonic(), seconds) over 50 ms
        self.shown = collections.deque(maxlen=2000)
        STATES.add(self)

    def close(self):
        """The engine is going: the process drops this viewport's job and its pictures."""
        if service.running():
            try:
                service.get().forget(self.channel)
            except Exception:
                pass
        self.frame = None


def viewport_settings(scene):
    s = getattr(scene, "sdf_raymarch", None)
    if s is None:
        return {"budget": 0.1, "samples": 4, "lowest": progressive.LOWEST, "pause": False}
    return {"budget": max(1, s.viewport_budget) / 1000.0, "samples": s.viewport_samples,
            "lowest": int(s.viewport_lowest), "pause": s.viewport_pause}


def view_key(region, rv3d):
    return (region.width, region.height, tuple(tuple(r) for r in rv3d.perspective_matrix))


def request_frame(state, context, depsgraph, vs, scene_camera_view=True):
    """Send a job when the scene, the view or the viewport settings changed since the last
    one; the process takes it between two draws of the one before. Paused: nothing is sent,
    the job under way is stopped and the last picture stays. In camera view the scene camera
    is drawn as F12 draws it (depsgraph gives it); scene_camera_view False draws the view's
    own matrices instead, as Blender draws meshes (depsgraph unused)."""
    region, rv3d = context.region, context.region_data
    if state.graph is None or region is None or rv3d is None:
        return
    svc = service.get()
    if vs["pause"]:
        if not state.paused:
            state.paused = True
            if state.job is not None:
                svc.send({"op": "cancel", "channel": state.channel})
            state.submitted_key = None  # resumed: the view is sent again
        return
    state.paused = False
    camera = camera_mod.to_dict(scene_camera.view_camera(depsgraph, region, rv3d) if scene_camera_view
                                else scene_camera.view_matrices_camera(rv3d))
    # The camera is in the key as well as the view: in camera view, editing the camera's
    # lens, panorama or focus changes the picture without moving the view.
    graph = state.graph
    # Scene Time's frame is not in the graph's JSON: it is part of the key where it is read
    key = (state.graph_key, fields.time_key(graph), view_key(region, rv3d), repr(camera), vs["samples"], vs["lowest"])
    if key == state.submitted_key:
        return
    state.submitted_key = key
    state.job = svc.new_job()
    state.job_started = time.monotonic()
    state.first_shown = None
    state.status = None
    state.rest = None
    state.upgrade = None
    state.notes.pop("rest", None)
    state.notes.pop("upgrade", None)
    svc.send({"op": "view", "channel": state.channel, "job": state.job, "graph": state.graph_key,
              "base_dir": graph.base_dir, "frame": graph.frame, "fps": graph.fps, "settings": state.settings,
              "camera": camera,
              "width": region.width, "height": region.height, "samples": vs["samples"],
              "budget": vs["budget"], "lowest": vs["lowest"]})


def take_events(state, accept=True):
    """Read what the process sent for this viewport: upload the newest picture (if it is
    newer than the one shown; none while paused), give every other back, note statuses and
    errors."""
    svc = service.get()
    newest = depth_msg = None  # depth_msg: the newest passed-over picture that carried depth
    for e in svc.events(state.channel):
        kind = e.get("type")
        if kind == "frame":
            if newest is not None:
                if newest["depth"] is not None and newest["job"] == e["job"]:
                    if depth_msg is not None:
                        svc.release(depth_msg["seg"])
                    depth_msg = newest
                else:
                    svc.release(newest["seg"])
            newest = e
        elif kind == "status" and e.get("job") == state.job:
            state.status = e.get("text")
        elif kind in ("rest", "upgrade") and e.get("job") == state.job:
            setattr(state, kind, e.get("state"))
            state.notes[kind] = e
        elif kind == "interpreter":
            state.interpreter = e.get("state")
            state.notes[kind] = e
        elif kind == "error" and e.get("job") == state.job:
            state.render_error = f"SDF Raymarch: {e['message']}"
            state.status = None
        elif kind == "exit":
            state.render_error = f"SDF Raymarch: {e['message']}"
            state.submitted_key = None  # the next draw sends the view to a new process
    try:
        _take_newest(state, svc, newest, depth_msg, accept)
    finally:
        if depth_msg is not None:
            svc.release(depth_msg["seg"])


def _take_newest(state, svc, newest, depth_msg, accept):
    if newest is None:
        return
    if not accept:  # paused: the last picture stays, whatever was still on its way
        svc.release(newest["seg"])
        return
    shown = state.frame
    if shown is not None and (newest["job"], newest["seq"]) <= (shown.job, shown.seq):
        svc.release(newest["seg"])  # never an older picture after a newer one
        return
    if depth_msg is not None and depth_msg["job"] != newest["job"]:
        depth_msg = None
    try:
        state.frame = Frame(svc, newest, shown, depth_msg)
        state.frames_shown += 1
        state.shown.append((newest["job"], newest["seq"]))
        if newest["job"] == state.job and state.first_shown is None:
            state.first_shown = time.monotonic()
    finally:
        svc.release(newest["seg"])
    if state.render_error and newest["job"] == state.job:
        state.render_error = None  # the newest job renders: whatever failed before is fixed
    state.status = None


def status_text(state):
    """What the viewport is doing, in Cycles' manner."""
    if state.paused:
        return "SDF: paused"
    if state.status and (state.frame is None or state.frame.job != state.job):
        return f"SDF: {state.status}"
    f = state.frame
    if f is None:
        return "SDF: starting…"
    m = f.msg
    elapsed = m["elapsed"]
    if m["final"]:
        return f"SDF: {m['samples']} sample{'s' if m['samples'] != 1 else ''} · {elapsed:.1f} s"
    res = "full" if f.stride == 1 else f"1/{f.stride}"
    what = f"sample {m['sample']}/{m['samples']}" if m["pass"] >= m["passes"] - m["samples"] + 1 \
        else f"refining {m['pass'] + 1}/{m['passes']}"
    # The frame waits while the render process's helper compiles the resting view's faster
    # shader (glsl/service/server.py RestFold): say why nothing moves.
    faster = " · compiling a faster shader…" if state.rest == "compiling" and f.job == state.job else ""
    # A shape edit drawn by the interpreter: its first picture came at once, the rest waits for
    # the edit's own shader.
    if state.upgrade == "compiling" and f.job == state.job:
        faster = " · compiling the edited tree's shader…"
    return f"SDF: {res} · {what} · {elapsed:.1f} s{faster}"


def draw(state, engine, context, depsgraph):
    scene = depsgraph.scene
    vs = viewport_settings(scene)
    try:
        take_events(state, accept=not vs["pause"])
        request_frame(state, context, depsgraph, vs)
        state.camera_error = None
    except service.ServiceError as e:
        state.render_error = f"SDF Raymarch: {e}"
    except SceneError as e:  # a camera the renderer cannot draw: the last picture stays
        state.camera_error = f"SDF Raymarch: {e}"
    region = context.region
    if state.frame is not None:
        draw_frame(engine, scene, state.frame, region, context.region_data)
    engine.update_stats("", status_text(state))
    # A problem with the scene (view_update) outranks one with rendering it (the process); a
    # picture that arrives later says nothing about either, so neither is cleared by it.
    message = state.error or state.camera_error or state.render_error
    if message:
        draw_message(region, message)
    elif state.frame is None:
        draw_message(region, "SDF Raymarch: rendering…", error=False)


def draw_frame(engine, scene, frame, region, rv3d):
    w, h = region.width, region.height
    su, sv = frame.uv_scale
    gpu.state.blend_set("ALPHA_PREMULT")
    engine.bind_display_space_shader(scene)
    shader = gpu.shader.from_builtin("IMAGE")
    batch = batch_for_shader(shader, "TRI_FAN", {"pos": ((0, 0), (w, 0), (w, h), (0, h)),
                                                 "texCoord": ((0, 0), (su, 0), (su, sv), (0, sv))})
    shader.bind()
    shader.uniform_sampler("image", frame.color)
    batch.draw(shader)
    engine.unbind_display_space_shader()
    gpu.state.blend_set("NONE")

    # Depth for the overlays, from the same view the frame was rendered with.
    win = rv3d.window_matrix
    shader = depth_shader()
    batch = batch_for_shader(shader, "TRIS", {"pos": ((-1, -1), (3, -1), (-1, 3))})
    gpu.state.color_mask_set(False, False, False, False)
    gpu.state.depth_test_set("ALWAYS")
    gpu.state.depth_mask_set(True)
    shader.bind()
    shader.uniform_sampler("depthTexture", frame.depth)
    shader.uniform_float("projection", (win[2][2], win[2][3], win[3][2], win[3][3]))
    shader.uniform_float("uvScale", (su, sv))
    batch.draw(shader)
    gpu.state.depth_mask_set(False)
    gpu.state.depth_test_set("NONE")
    gpu.state.color_mask_set(True, True, True, True)


def draw_message(region, text, error=True):
    import blf
    font = 0
    blf.size(font, 14)
    blf.color(font, *(1.0, 0.35, 0.3, 1.0) if error else (0.9, 0.9, 0.9, 1.0))
    y = region.height - 60
    for line in _wrap(text, 90):
        blf.position(font, 20, y, 0)
        blf.draw(font, line)
        y -= 20


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for w in words:
        if len(line) + len(w) + 1 > width and line:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    return lines + ([line] if line else [])


_redraw_lock = threading.Lock()
_redraw_at = [None]


def _schedule_redraw(_channel=None, delay=0.0):
    """Ask the main thread to redraw viewports soon; callable from any thread."""
    with _redraw_lock:
        when = time.monotonic() + delay
        if _redraw_at[0] is None or when < _redraw_at[0]:
            _redraw_at[0] = when


def _redraw_timer():
    with _redraw_lock:
        due = _redraw_at[0] is not None and time.monotonic() >= _redraw_at[0]
        if due:
            _redraw_at[0] = None
    if due:
        for window in bpy.context.window_manager.windows:
            for area in window.screen.areas:
                if area.type == "VIEW_3D":
                    area.tag_redraw()
    return 0.02


def register():
    if bpy.app.background:
        return  # no viewport to redraw
    service.add_listener(_schedule_redraw)
    if not bpy.app.timers.is_registered(_redraw_timer):
        bpy.app.timers.register(_redraw_timer, first_interval=0.1, persistent=True)


def unregister():
    service.remove_listener(_schedule_redraw)
    if bpy.app.timers.is_registered(_redraw_timer):
        bpy.app.timers.unregister(_redraw_timer)

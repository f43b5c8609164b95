"""The live viewport: the SDF raymarched into Blender's 3D view in Rendered shading.

Rendering happens on a worker thread that owns its own standalone EGL context, never on
Blender's main thread: switching the current GL context under Blender breaks its drawing
(docs/architecture.md, "Why the GL work runs off Blender's main thread"). view_draw hands the
worker the latest view (newest request wins),
draws the last finished frame with the gpu module and writes its depth for the overlays.
While the view moves the worker renders at reduced resolution; once it rests for
REST_SECONDS a full-resolution frame follows. Nothing renders while nothing changes.
"""
import os
import threading
import time
import weakref

import bpy
import gpu
from gpu_extras.batch import batch_for_shader

from ...glsl.render import camera as camera_mod
from ...glsl.render import renderer as renderer_mod
from . import gl_context

REST_SECONDS = 0.25
MOVING_SCALE = 0.5
SHADER_DIR = os.path.dirname(os.path.abspath(__file__))  # depth_vert.glsl, depth_frag.glsl beside this file
def log_timings():
    """SDF_RAYMARCH_LOG_TIMINGS=1 prints each frame's render, readback and upload times."""
    return bool(os.environ.get("SDF_RAYMARCH_LOG_TIMINGS"))


class Job:
    __slots__ = ("graph", "settings", "camera", "width", "height")

    def __init__(self, graph, settings, camera, width, height):
        self.graph, self.settings, self.camera = graph, settings, camera
        self.width, self.height = width, height


_workers = weakref.WeakSet()  # running workers, closed by unregister()


class Worker:
    """One thread, one EGL context; the newest job replaces any job still waiting."""

    def __init__(self, on_done):
        self._cond = threading.Condition()
        self._job = None
        self._result = None
        self._stop = False
        self._on_done = on_done
        self.renders = 0
        self._thread = threading.Thread(target=self._run, name="sdf-viewport", daemon=True)
        self._thread.start()
        _workers.add(self)

    def submit(self, job):
        with self._cond:
            self._job = job
            self._cond.notify()

    def take(self):
        with self._cond:
            r, self._result = self._result, None
            return r

    def close(self):
        with self._cond:
            self._stop = True
            self._cond.notify()
        self._thread.join(timeout=5.0)

    def _run(self):
        try:
            while True:
                with self._cond:
                    while self._job is None and not self._stop:
                        self._cond.wait()
                    if self._stop:
                        return
                    job, self._job = self._job, None
                try:
                    r = gl_context.get_renderer()
                    image = r.render(job.graph, job.width, job.height, camera=job.camera,
                                     settings=job.settings, interactive=True)
                    result = (job, image, None)
                    self.renders += 1
                except Exception as e:  # shown in the viewport; the last good frame stays
                    result = (job, None, str(e) if isinstance(e, renderer_mod.RenderError) else f"{type(e).__name__}: {e}")
                with self._cond:
                    self._result = result
                self._on_done()
        finally:
            gl_context.release_current_thread()


def _load_shader_source(name):
    with open(os.path.join(SHADER_DIR, name), encoding="utf-8") as f:
        return f.read()


_depth_shader = None


def depth_shader():
    global _depth_shader
    if _depth_shader is None:
        info = gpu.types.GPUShaderCreateInfo()
        iface = gpu.types.GPUStageInterfaceInfo("sdf_depth_iface")
        iface.smooth("VEC2", "uv")
        info.vertex_in(0, "VEC2", "pos")
        info.vertex_out(iface)
        info.sampler(0, "FLOAT_2D", "depthTexture")
        info.push_constant("VEC4", "projection")
        info.fragment_out(0, "VEC4", "fragColor")
        if hasattr(info, "depth_write"):
            info.depth_write("ANY")
        info.vertex_source(_load_shader_source("depth_vert.glsl"))
        info.fragment_source(_load_shader_source("depth_frag.glsl"))
        _depth_shader = gpu.shader.create_from_info(info)
    return _depth_shader


class Frame:
    """A finished frame as GPU textures on Blender's side."""

    def __init__(self, job, image):
        t0 = time.perf_counter()
        w, h = image.width, image.height
        self.color = gpu.types.GPUTexture((w, h), format="RGBA16F",
                                          data=gpu.types.Buffer("FLOAT", w * h * 4, image.color))
        depth = image.normal_depth[3::4]
        self.depth = gpu.types.GPUTexture((w, h), format="R32F",
                                          data=gpu.types.Buffer("FLOAT", w * h, depth))
        self.upload = time.perf_counter() - t0
        self.job = job
        self.timings = dict(image.timings, upload=self.upload)
        if log_timings():
            t = self.timings
            print(f"SDF viewport frame {w}x{h}: render {1000 * t['render']:.1f} ms, "
                  f"readback {1000 * t['readback']:.1f} ms, upload {1000 * t['upload']:.1f} ms", flush=True)


class ViewportState:
    """Per-viewport state kept on the engine instance."""

    def __init__(self):
        self.worker = None
        self.frame = None
        self.error = None
        self.graph = None
        self.graph_key = None
        self.settings = None
        self.submitted_key = None
        self.last_view_change = 0.0
        self.last_view_key = None
        self.draw_failure = None
        self.render_error = None


def view_key(region, rv3d):
    return (region.width, region.height, tuple(tuple(r) for r in rv3d.perspective_matrix))


def viewport_camera(rv3d):
    view = rv3d.view_matrix
    inv = view.inverted()
    return camera_mod.Camera(tuple(tuple(float(v) for v in row) for row in view),
                             tuple(tuple(float(v) for v in row) for row in rv3d.window_matrix),
                             tuple(inv.translation), not rv3d.is_perspective)


def request_frame(state, engine, context):
    """Submit a render when the scene or view changed since the last one; reduced
    resolution while the view moves, full resolution once it rests."""
    region, rv3d = context.region, context.region_data
    if state.graph is None or region is None or rv3d is None:
        return
    now = time.monotonic()
    vk = view_key(region, rv3d)
    if vk != state.last_view_key:
        state.last_view_key = vk
        state.last_view_change = now
    moving = now - state.last_view_change < REST_SECONDS
    scale = MOVING_SCALE if moving else 1.0
    width, height = max(1, int(region.width * scale)), max(1, int(region.height * scale))
    key = (state.graph_key, vk, scale)
    if key == state.submitted_key:
        return
    if state.worker is None:
        state.worker = Worker(_schedule_redraw)
    state.submitted_key = key
    state.worker.submit(Job(state.graph, state.settings, viewport_camera(rv3d), width, height))
    if moving:
        _schedule_redraw(REST_SECONDS + 0.02)


def draw(state, engine, context, depsgraph):
    scene = depsgraph.scene
    if state.worker is not None:
        result = state.worker.take()
        if result is not None:
            job, image, error = result
            if image is not None:
                state.frame = Frame(job, image)
                state.render_error = None
            else:
                state.render_error = error
    request_frame(state, engine, context)
    region = context.region
    if state.frame is not None:
        draw_frame(engine, scene, state.frame, region, context.region_data)
    # A problem with the scene (view_update) outranks one with rendering it (the worker); a
    # frame that finishes later says nothing about either, so neither is cleared by it.
    message = state.error or state.render_error
    if message:
        draw_message(region, message)
    elif state.frame is None:
        draw_message(region, "SDF Raymarch: rendering…", error=False)


def draw_frame(engine, scene, frame, region, rv3d):
    w, h = region.width, region.height
    gpu.state.blend_set("ALPHA_PREMULT")
    engine.bind_display_space_shader(scene)
    shader = gpu.shader.from_builtin("IMAGE")
    batch = batch_for_shader(shader, "TRI_FAN", {"pos": ((0, 0), (w, 0), (w, h), (0, h)),
                                                 "texCoord": ((0, 0), (1, 0), (1, 1), (0, 1))})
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


def _schedule_redraw(delay=0.0):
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
    if not bpy.app.timers.is_registered(_redraw_timer):
        bpy.app.timers.register(_redraw_timer, first_interval=0.1, persistent=True)


def unregister():
    if bpy.app.timers.is_registered(_redraw_timer):
        bpy.app.timers.unregister(_redraw_timer)
    # Each worker releases its own GL context as its thread ends: before gl_context.release_all,
    # and before Blender exits (add-ons are unregistered then) with the threads still rendering.
    for worker in list(_workers):
        worker.close()

"""The add-on's in-process moderngl renderers: one standalone EGL context per thread that renders.

Used only where the render process (service.py) cannot start: then F12 renders in Blender's
process, on the render thread Blender gives it (or the main thread under `blender -b`). An
OpenGL context is current on one thread at a time, and making our context current on
Blender's main thread would break Blender's own drawing, so each thread that renders gets its
own Renderer, kept for the next frame so compiled programs are reused across an animation.
"""
import threading

from ...glsl.render import renderer as renderer_mod

_local = threading.local()
_all = []
_lock = threading.Lock()


def get_renderer():
    """This thread's Renderer, created on first use. Raises renderer.GLUnavailable."""
    r = getattr(_local, "renderer", None)
    if r is None or r.ctx is None:
        r = renderer_mod.Renderer()
        _local.renderer = r
        with _lock:
            _all.append(r)
    return r


def release_current_thread():
    r = getattr(_local, "renderer", None)
    if r is not None:
        r.release()
        _local.renderer = None
        with _lock:
            if r in _all:
                _all.remove(r)


def release_all():
    """On unregister: release every context that is not current elsewhere."""
    with _lock:
        items = list(_all)
        _all.clear()
    for r in items:
        try:
            r.release()
        except Exception as e:  # a context owned by a dead thread: nothing more to do
            print(f"SDF Raymarch: could not release a GL context: {e}")

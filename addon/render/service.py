"""This Blender's one render process (glsl/service/): started on first use, stopped on
unregister and when Blender exits (atexit), so neither leaves a process or a thread behind.

Every GPU job of the add-on goes through it: the viewport, F12 and `blender -b`, the bake,
the exports. No GPU work runs in Blender's own process, so none can hold Blender's
interpreter lock (docs/architecture.md, "Why the GL work runs in a process of its own").
"""
import atexit
import threading

from ...glsl.service import client as client_mod

ServiceError = client_mod.ServiceError
_lock = threading.Lock()
_service = None
_listeners = []
_atexit_registered = False


def get():
    """The render process's client (the process itself starts with the first message)."""
    global _service
    with _lock:
        if _service is None:
            _service = client_mod.RenderService(on_event=_notify)
        return _service


def running():
    return _service is not None and _service.alive


def add_listener(fn):
    """fn(channel) is called from the client's reader thread when something arrives."""
    if fn not in _listeners:
        _listeners.append(fn)


def remove_listener(fn):
    if fn in _listeners:
        _listeners.remove(fn)


def _notify(channel):
    for fn in list(_listeners):
        fn(channel)


def shutdown(timeout=2.0):
    """Stop the process and the client's threads (quit, then terminate, then kill)."""
    global _service
    with _lock:
        svc, _service = _service, None
    if svc is not None:
        svc.close(timeout=timeout)


def register():
    global _atexit_registered
    if not _atexit_registered:
        atexit.register(shutdown)
        _atexit_registered = True


def unregister():
    shutdown()

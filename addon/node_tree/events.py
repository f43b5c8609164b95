"""What happens when an SDF tree changes, in one place.

Blender tells us about changes in several ways: NodeTree.update() (links, nodes, the group
interface), property update callbacks (a slider moved), and app handlers (a file loaded, the frame
changed, an object moved). All of them end in `tree_changed`, which runs the refresh steps on the tree and on every tree
that uses it as a group (node_tree/__init__.py installs them: the Group sockets brought in line
with their trees, then the problem display), then tells the listeners (the render engine
subscribes here to redraw). The steps are installed rather than imported so that this module,
which every node class calls, depends on nothing above it.

Nothing raised here may reach Blender's UI code: a failure is printed to the console once and
the UI goes on.
"""
import contextlib

import bpy

from .. import ids
from ..console import log_once
from .dependencies import users_of

_listeners = []
refresh_steps = []   # fn(tree) run in order on every changed tree, before the listeners
# False while classes are being registered or unregistered: Blender calls update() on trees
# in the file as soon as the tree type registers, before the node types they hold exist, and
# touching such half-defined nodes can crash it. register() refreshes every tree at the end.
enabled = False
_suspended = 0
_pending = {}        # tree pointer -> tree name, changed while suspended
_busy = set()        # tree pointers being refreshed (our own writes call update() again)


def subscribe(fn):
    """Call fn(tree) after `tree` (an original SdfSceneTree) or a group it uses changed: a change
    inside a group calls fn for the group tree and for every tree using it."""
    if fn not in _listeners:
        _listeners.append(fn)


def unsubscribe(fn):
    if fn in _listeners:
        _listeners.remove(fn)


def clear():
    global enabled
    enabled = False
    _listeners.clear()
    _pending.clear()
    _busy.clear()


@contextlib.contextmanager
def batch():
    """Build or edit many nodes without refreshing after each one (an import); refresh once at the end."""
    global _suspended
    _suspended += 1
    try:
        yield
    finally:
        _suspended -= 1
        if not _suspended:
            pending = list(_pending.values())
            _pending.clear()
            for name in pending:
                tree = bpy.data.node_groups.get(name)
                if tree is not None:
                    tree_changed(tree)


def tree_changed(tree):
    if not enabled:
        return
    try:
        tree = getattr(tree, "original", tree)
        if tree is None or tree.bl_idname != ids.TREE:
            return
        key = tree.as_pointer()
        if _suspended:
            _pending[key] = tree.name
            return
        if key in _busy:
            return
        _busy.add(key)
        try:
            changed = [tree] + users_of(tree)
            for t in changed:
                for step in refresh_steps:
                    step(t)
            for t in changed:
                for fn in list(_listeners):
                    try:
                        fn(t)
                    except Exception:
                        log_once(f"listener {getattr(fn, '__name__', fn)}")
        finally:
            _busy.discard(key)
    except Exception:
        log_once("tree update")


def node_changed(node, context=None):
    """The update callback of every SDF node property (parameters, object and tree pointers)."""
    tree_changed(getattr(node, "id_data", None))

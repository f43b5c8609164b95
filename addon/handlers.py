"""App handlers: changes that reach no update callback.

- load_post: a file opened; a scene-level tree of add-on 0.1.0 becomes an SDF object
  (sdf_objects.version_file), then every SDF tree is refreshed (sockets, dependency lists,
  problems).
- frame_change_post: animated or driven parameters and animated objects have new values.
- depsgraph_update_post: an object moved (gizmo, Python); trees with Object Transform nodes
  following it are refreshed.
All persistent (they outlive file loads) and removed by unregister.
"""
import bpy
from bpy.app.handlers import persistent

from . import compat, ids, sdf_objects
from .console import log_once
from .node_tree import events


def sdf_trees():
    return [t for t in bpy.data.node_groups if t.bl_idname == ids.TREE]


def _followed_objects(tree):
    return {n.object.name for n in tree.nodes if n.bl_idname == ids.OBJECT_TRANSFORM and n.object is not None}


def _is_animated(tree):
    ad = tree.animation_data
    return ad is not None and (ad.action is not None or len(ad.drivers) > 0)


def refresh_trees():
    """Every SDF tree of the file brought up to date (register() runs this for the open file)."""
    try:
        for tree in sdf_trees():
            events.tree_changed(tree)
    except Exception:
        log_once("refreshing the SDF trees")


@persistent
def on_load_post(*_args):
    try:
        compat.note_loaded_file()
        sdf_objects.version_file()
    except Exception:
        log_once("load_post handler")
    refresh_trees()


def _rendering():
    # While a render job steps through frames it reads the data from another thread; the
    # problem display waits (writing node properties then is what Blender warns against).
    try:
        return bpy.app.is_job_running("RENDER")
    except (AttributeError, TypeError, ValueError):
        return False


@persistent
def on_frame_change_post(scene, *_args):
    try:
        if _rendering():
            return
        for tree in sdf_trees():
            if _is_animated(tree) or _followed_objects(tree):
                events.tree_changed(tree)
    except Exception:
        log_once("frame_change_post handler")


@persistent
def on_depsgraph_update_post(scene, depsgraph=None):
    try:
        if depsgraph is None or _rendering():
            return
        moved = {u.id.original.name for u in depsgraph.updates
                 if isinstance(u.id, bpy.types.Object) and u.is_updated_transform}
        if not moved:
            return
        for tree in sdf_trees():
            if _followed_objects(tree) & moved:
                events.tree_changed(tree)
    except Exception:
        log_once("depsgraph_update_post handler")


HANDLERS = (
    ("load_post", on_load_post),
    ("frame_change_post", on_frame_change_post),
    ("depsgraph_update_post", on_depsgraph_update_post),
)


def register():
    for name, fn in HANDLERS:
        lst = getattr(bpy.app.handlers, name)
        if fn not in lst:
            lst.append(fn)


def unregister():
    for name, fn in HANDLERS:
        lst = getattr(bpy.app.handlers, name)
        # Remove by identity and by name too: a reloaded module leaves its old functions behind.
        for h in [h for h in lst if h is fn or getattr(h, "__qualname__", None) == fn.__qualname__
                  and getattr(h, "__module__", None) == fn.__module__]:
            lst.remove(h)

"""What differs between the Blender lines the add-on supports, in one place.

1. Files from a newer Blender whose SDF trees this Blender cannot read in full.

Blender 5.0 keeps the properties that Python add-ons define (bpy.props) apart from custom
properties. On a scene it still writes them where 4.x looks too, on nodes it does not: Blender
4.5 opens a file saved by 5.x with every SDF node at its default values and Group nodes without
their group (measured with 4.5.17 and files of 5.0.1 and 5.3.1). Blender 4.2 cannot open such
files at all (its own error: "not a blend file"). A render farm on 4.5 would render that tree as
the wrong picture without a word, so the trees of such a file refuse to convert, with a message
that says why and what to do (the SDF Scene JSON export of 5.x imports in every version).

note_loaded_file() runs on load_post and remembers the trees the file brought; trees made after
the load are this Blender's own and are not affected.

2. Unregistering on Blender before 4.5. Its view layers' depsgraphs keep their evaluated copies of
the SDF trees when the tree and node types are unregistered, still pointing at the freed types,
and the next time such a depsgraph is freed (a file load, Blender's exit, which disables the
add-ons first) Blender calls through them and crashes: bpy 4.2.23 in 10 of 10 runs that loaded a
file after unregistering with an evaluated tree, 4.5.17 in none of 6. release_evaluated_trees() takes the trees
out of the depsgraphs before the types go, restore_scene_trees() puts the scenes' pointers back.
"""
import bpy

from ..sdf_nodes import Problem
from . import ids

EVALUATED_COPIES_KEEP_TYPES = tuple(bpy.app.version) < (4, 5, 0)
NODE_PROPERTIES_MOVED = (5, 0, 0)  # the first Blender whose node properties 4.x cannot read
_unreadable = set()                 # as_pointer() of the trees a newer file brought
_message = None


def _short(version):
    return f"{version[0]}.{version[1]}"


def note_loaded_file():
    """After a file loads: remember its SDF trees if their node settings were lost on the way."""
    global _message
    _unreadable.clear()
    _message = None
    saved_by, running = tuple(bpy.data.version), tuple(bpy.app.version)
    if running >= NODE_PROPERTIES_MOVED or saved_by < NODE_PROPERTIES_MOVED:
        return
    _unreadable.update(t.as_pointer() for t in bpy.data.node_groups if t.bl_idname == ids.TREE)
    if _unreadable:
        _message = (f"this file was saved by Blender {_short(saved_by)}, and Blender {_short(running)} "
                    f"cannot read the node settings that Blender 5 saves: every SDF node here has its "
                    f"default values and Group nodes lost their group. Open the file in Blender "
                    f"{_short(saved_by)}, use File > Export > SDF Scene (.json) and import that here")
        print(f"SDF Raymarch: {_message}", flush=True)


def problem(tree):
    """The Problem of a tree whose settings this Blender could not read, or None."""
    if not _unreadable:
        return None
    original = getattr(tree, "original", None) or tree
    if original.as_pointer() in _unreadable:
        return Problem(None, _message)
    return None




def _holders():
    """Every scene and object that may point at an SDF tree (scene-level tree, SDF objects)."""
    return list(bpy.data.scenes) + [o for o in getattr(bpy.data, "objects", ()) if o.type == "EMPTY"]


def release_evaluated_trees():
    """Before unregister takes the node types away: no depsgraph keeps a copy of an SDF tree.
    The scenes and SDF objects stop pointing at their trees (what puts the trees in the
    depsgraphs), adding and removing a datablock makes the depsgraphs rebuild, each view layer
    is evaluated. Returns [(scene or object, tree)] for restore_scene_trees."""
    if not EVALUATED_COPIES_KEEP_TYPES or not hasattr(bpy.data, "scenes"):
        return []  # newer Blender, or Blender starting up (bpy.data is not there yet)
    saved = []
    for holder in _holders():
        settings = getattr(holder, "sdf_raymarch", None)
        tree = getattr(settings, "tree", None)
        if tree is not None:
            saved.append((holder, tree))
            settings.tree = None
    if saved:
        bpy.data.node_groups.remove(bpy.data.node_groups.new(".sdf-relations", "ShaderNodeTree"))
        for scene in bpy.data.scenes:
            for view_layer in scene.view_layers:
                view_layer.update()
    return saved


def restore_scene_trees(saved):
    """After unregister: each scene and SDF object points at its tree again, as stored data
    (the property is gone with the add-on, and comes back with it)."""
    for holder, tree in saved:
        try:
            if "sdf_raymarch" in holder.keys():
                holder["sdf_raymarch"]["tree"] = tree
            else:
                holder["sdf_raymarch"] = {"tree": tree}
        except (KeyError, TypeError, ReferenceError) as e:
            print(f"SDF Raymarch: could not give '{holder.name}' its tree back: {e}", flush=True)

"""What differs between the Blender lines the add-on supports, in one place.

Unregistering on Blender before 4.5. Its view layers' depsgraphs keep their evaluated copies of
the SDF trees when the tree and node types are unregistered, still pointing at the freed types,
and the next time such a depsgraph is freed (a file load, Blender's exit, which disables the
add-ons first) Blender calls through them and crashes: bpy 4.2.23 ten times out of ten after
unregistering with an evaluated tree, 4.5.17 never. release_evaluated_trees() takes the trees
out of the depsgraphs before the types go, restore_scene_trees() puts the scenes' pointers back.
"""
import bpy

EVALUATED_COPIES_KEEP_TYPES = tuple(bpy.app.version) < (4, 5, 0)


def release_evaluated_trees():
    """Before unregister takes the node types away: no depsgraph keeps a copy of an SDF tree.
    The scenes stop pointing at their trees (what puts the trees in the depsgraphs), adding and
    removing a datablock makes the depsgraphs rebuild, each view layer is evaluated. Returns
    [(scene, tree)] for restore_scene_trees."""
    if not EVALUATED_COPIES_KEEP_TYPES or not hasattr(bpy.data, "scenes"):
        return []  # newer Blender, or Blender starting up (bpy.data is not there yet)
    saved = []
    for scene in bpy.data.scenes:
        settings = getattr(scene, "sdf_raymarch", None)
        tree = getattr(settings, "tree", None)
        if tree is not None:
            saved.append((scene, tree))
            settings.tree = None
    if saved:
        bpy.data.node_groups.remove(bpy.data.node_groups.new(".sdf-relations", "ShaderNodeTree"))
        for scene in bpy.data.scenes:
            for view_layer in scene.view_layers:
                view_layer.update()
    return saved


def restore_scene_trees(saved):
    """After unregister: each scene points at its tree again, as stored data (the property is
    gone with the add-on, and comes back with it)."""
    for scene, tree in saved:
        try:
            if "sdf_raymarch" in scene.keys():
                scene["sdf_raymarch"]["tree"] = tree
            else:
                scene["sdf_raymarch"] = {"tree": tree}
        except (KeyError, TypeError, ReferenceError) as e:
            print(f"SDF Raymarch: could not give scene '{scene.name}' its tree back: {e}", flush=True)

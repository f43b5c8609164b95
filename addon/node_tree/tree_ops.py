"""Operators of the node editor: which tree the scene renders, entering groups (Tab, as in
Blender's own groups), adding a group input."""
import bpy

from .. import ids


def editor_tree(context):
    """The SDF tree open in the context's node editor, or None."""
    space = context.space_data
    if space is not None and getattr(space, "tree_type", None) == ids.TREE and space.edit_tree is not None:
        return space.edit_tree
    return None


class SDF_OT_use_tree(bpy.types.Operator):
    """Make the tree in this editor the one the scene renders"""
    bl_idname = "sdf.use_tree"
    bl_label = "Render This Tree"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return editor_tree(context) is not None

    def execute(self, context):
        context.scene.sdf_raymarch.tree = editor_tree(context)
        return {"FINISHED"}


class SDF_OT_edit_group(bpy.types.Operator):
    """Edit the tree of the Group node (or go back up out of a group)"""
    bl_idname = "sdf.edit_group"
    bl_label = "Edit Group"

    node_name: bpy.props.StringProperty(options={"HIDDEN", "SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        return editor_tree(context) is not None

    def execute(self, context):
        space = context.space_data
        tree = space.edit_tree
        node = tree.nodes.get(self.node_name) if self.node_name else tree.nodes.active
        if node is not None and node.bl_idname == ids.GROUP and node.node_tree is not None:
            space.path.append(node.node_tree, node=node)
            return {"FINISHED"}
        if len(space.path) > 1:
            space.path.pop()
            return {"FINISHED"}
        return {"PASS_THROUGH"}


class SDF_OT_group_input_add(bpy.types.Operator):
    """Add an SDF input to this tree's group interface (a socket on every Group node using it)"""
    bl_idname = "sdf.group_input_add"
    bl_label = "Add Group Input"
    bl_options = {"REGISTER", "UNDO"}

    name: bpy.props.StringProperty(name="Name", default="Shape")

    @classmethod
    def poll(cls, context):
        return editor_tree(context) is not None

    def execute(self, context):
        tree = editor_tree(context)
        taken = {item.name for item in tree.interface.items_tree}
        name, n = self.name or "Shape", 2
        while name in taken:
            name, n = f"{self.name or 'Shape'} {n}", n + 1
        tree.interface.new_socket(name, in_out="INPUT", socket_type=ids.SOCKET)
        return {"FINISHED"}


CLASSES = (SDF_OT_use_tree, SDF_OT_edit_group, SDF_OT_group_input_add)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)
_keymap_items = []


def register():
    _register_classes()
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is not None:  # None when Blender runs without a window manager's key configs
        km = kc.keymaps.new(name="Node Editor", space_type="NODE_EDITOR")
        # Tab enters an SDF Group as it enters Blender's own groups; elsewhere the operator
        # passes the key through to Blender's.
        kmi = km.keymap_items.new(SDF_OT_edit_group.bl_idname, "TAB", "PRESS")
        _keymap_items.append((km, kmi))


def unregister():
    for km, kmi in _keymap_items:
        try:
            km.keymap_items.remove(kmi)
        except (ReferenceError, RuntimeError):
            pass
    _keymap_items.clear()
    _unregister_classes()

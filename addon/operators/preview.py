"""Preview This Node: the viewport shows the selected node's shape instead of the tree's
output, as artists know it from the node editor's viewer (Ctrl+Shift+Click a node)."""
import bpy

from .. import ids


def _tree(context):
    space = context.space_data
    if space is None or getattr(space, "tree_type", None) != ids.TREE:
        return None
    return space.edit_tree


class SDF_OT_preview_node(bpy.types.Operator):
    """Show this node's shape in the viewport instead of the tree's output (again: back to the output)"""
    bl_idname = "sdf.preview_node"
    bl_label = "Preview This Node"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        tree = _tree(context)
        return tree is not None and tree.nodes.active is not None

    def invoke(self, context, event):
        # Ctrl+Shift+Click: select the node under the mouse first, as the viewer key does.
        bpy.ops.node.select("INVOKE_DEFAULT", deselect_all=True)
        return self.execute(context)

    def execute(self, context):
        tree = _tree(context)
        node = tree.nodes.active
        if node.bl_idname in (ids.OUTPUT,) or not node.outputs:
            tree.sdf_preview_node = ""
        else:
            tree.sdf_preview_node = "" if tree.sdf_preview_node == node.name else node.name
        tree.update_tag()
        for window in context.window_manager.windows:
            for area in window.screen.areas:
                if area.type in ("VIEW_3D", "NODE_EDITOR"):
                    area.tag_redraw()
        return {"FINISHED"}


class SDF_OT_preview_clear(bpy.types.Operator):
    """Show the tree's output in the viewport again"""
    bl_idname = "sdf.preview_clear"
    bl_label = "Stop Previewing"

    @classmethod
    def poll(cls, context):
        tree = _tree(context)
        return tree is not None and bool(tree.sdf_preview_node)

    def execute(self, context):
        tree = _tree(context)
        tree.sdf_preview_node = ""
        tree.update_tag()
        return {"FINISHED"}


def draw_context_menu(self, context):
    if _tree(context) is not None:
        self.layout.separator()
        self.layout.operator(SDF_OT_preview_node.bl_idname, icon="HIDE_OFF")
        self.layout.operator(SDF_OT_preview_clear.bl_idname)


CLASSES = (SDF_OT_preview_node, SDF_OT_preview_clear)
_keymaps = []


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.NODE_MT_context_menu.append(draw_context_menu)
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is not None:
        km = kc.keymaps.new(name="Node Editor", space_type="NODE_EDITOR")
        kmi = km.keymap_items.new(SDF_OT_preview_node.bl_idname, "LEFTMOUSE", "PRESS", ctrl=True, shift=True)
        _keymaps.append((km, kmi))


def unregister():
    for km, kmi in _keymaps:
        km.keymap_items.remove(kmi)
    _keymaps.clear()
    bpy.types.NODE_MT_context_menu.remove(draw_context_menu)
    _unregister_classes()

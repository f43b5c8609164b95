"""Preview This Node: the viewport shows the selected node's shape instead of the tree's
output, as artists know it from the node editor's viewer (Ctrl+Shift+Click a node)."""
import bpy

from .. import ids
from ..node_tree.tree_ops import editor_tree
from ..registration import registration


class SDF_OT_preview_node(bpy.types.Operator):
    """Show this node's shape in the viewport instead of the tree's output (again: back to the output)"""
    bl_idname = "sdf.preview_node"
    bl_label = "Preview This Node"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        tree = editor_tree(context)
        return tree is not None and tree.nodes.active is not None

    def invoke(self, context, event):
        # Ctrl+Shift+Click: select the node under the mouse first, as the viewer key does.
        bpy.ops.node.select("INVOKE_DEFAULT", deselect_all=True)
        return self.execute(context)

    def execute(self, context):
        tree = editor_tree(context)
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
        tree = editor_tree(context)
        return tree is not None and bool(tree.sdf_preview_node)

    def execute(self, context):
        tree = editor_tree(context)
        tree.sdf_preview_node = ""
        tree.update_tag()
        return {"FINISHED"}


def draw_context_menu(self, context):
    if editor_tree(context) is not None:
        self.layout.separator()
        self.layout.operator(SDF_OT_preview_node.bl_idname, icon="HIDE_OFF")
        self.layout.operator(SDF_OT_preview_clear.bl_idname)


CLASSES = (SDF_OT_preview_node, SDF_OT_preview_clear)
# Ctrl+Shift+Click previews a node, as it does in Blender's shader editor with Node Wrangler.
register, unregister = registration(
    CLASSES, menus=[("NODE_MT_context_menu", draw_context_menu)],
    node_editor_keys=[(SDF_OT_preview_node.bl_idname, "LEFTMOUSE", "PRESS", {"ctrl": True, "shift": True})])

"""Reuse: the Group node instances another SDF tree; SDF Group Input hands in its shapes.

A group tree declares its inputs in its group interface (sidebar > Group, SDF sockets only). A
Group node shows one SDF input per interface input and returns what the group tree's SDF Output
shows; inside the group, an SDF Group Input node gives those shapes as its outputs (Blender's own
Group Input node works too). Conversion inlines the group (addon/node_tree/convert.py).

Sockets match the interface by identifier, so renaming an interface input keeps the links.
"""
import bpy

from .. import ids
from . import events
from .base import SdfNode
from .dependencies import group_trees, uses_tree

OUTPUT_IDENTIFIER = "sdf"


def interface_inputs(tree):
    """[(identifier, name)] of the SDF inputs in `tree`'s group interface, in order."""
    if tree is None:
        return []
    return [(item.identifier, item.name) for item in tree.interface.items_tree
            if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type == ids.SOCKET]


def _sync_sockets(sockets, wanted):
    """Make the SDF sockets `sockets` (a node's inputs or outputs) be `wanted` [(identifier, name)]
    in order, keeping existing sockets (and their links) by identifier. Writes only on a difference:
    every write makes Blender call the tree's update again."""
    if [(s.identifier, s.name) for s in sockets] == list(wanted):
        return False
    keep = {ident for ident, _ in wanted}
    for s in [s for s in sockets if s.identifier not in keep]:
        sockets.remove(s)
    for index, (ident, name) in enumerate(wanted):
        current = next((i for i, s in enumerate(sockets) if s.identifier == ident), None)
        if current is None:
            sockets.new(ids.SOCKET, name, identifier=ident)
            current = len(sockets) - 1
        if sockets[current].name != name:
            sockets[current].name = name
        if current != index:
            sockets.move(current, index)
    return True


def sync_group_node(node):
    return _sync_sockets(node.inputs, interface_inputs(node.node_tree))


def sync_tree(tree):
    """Bring `tree`'s Group and Group Input sockets in line with the interfaces they mirror and
    its dependency list (SdfSceneTree.sdf_uses) in line with its Group nodes."""
    own = interface_inputs(tree)
    for n in tree.nodes:
        if n.bl_idname == ids.GROUP_INPUT:
            _sync_sockets(n.outputs, own)
        elif n.bl_idname == ids.GROUP:
            sync_group_node(n)
    uses = group_trees(tree)
    if [r.tree for r in tree.sdf_uses] != uses:
        tree.sdf_uses.clear()
        for t in uses:
            tree.sdf_uses.add().tree = t


def _group_tree_poll(self, tree):
    # Only SDF trees, and none that would make the group contain itself.
    return tree.bl_idname == ids.TREE and not uses_tree(tree, self.id_data)


class SdfGroupNode(SdfNode, bpy.types.Node):
    """Instance of another SDF tree; its inputs are the group's SDF Group Input shapes"""
    bl_idname = ids.GROUP
    bl_label = "Group"
    bl_icon = "NODETREE"
    bl_width_default = 180
    sdf_category = ids.GROUP_CATEGORY

    node_tree: bpy.props.PointerProperty(
        name="Node Tree", type=bpy.types.NodeTree, poll=_group_tree_poll, update=events.node_changed,
        description="The SDF tree this node instances (it returns what that tree's SDF Output shows)")

    def init(self, context):
        self.outputs.new(ids.SOCKET, "SDF", identifier=OUTPUT_IDENTIFIER)
        self.apply_tint()

    def draw_label(self):
        return self.node_tree.name if self.node_tree else "Group"

    def draw_buttons(self, context, layout):
        self.draw_problems(layout)
        row = layout.row(align=True)
        row.prop(self, "node_tree", text="")
        if self.node_tree is not None:
            row.operator("sdf.edit_group", text="", icon="NODETREE").node_name = self.name

    def draw_buttons_ext(self, context, layout):
        self.draw_all_problems(layout)
        layout.prop(self, "node_tree")
        if self.node_tree is not None and not interface_inputs(self.node_tree):
            layout.label(text="The group has no inputs: add them in its interface", icon="INFO")


class SdfGroupInputNode(SdfNode, bpy.types.Node):
    """The shapes given to this tree's Group nodes (declared in the group interface)"""
    bl_idname = ids.GROUP_INPUT
    bl_label = "SDF Group Input"
    bl_icon = "GROUP"
    sdf_category = ids.INPUT_CATEGORY

    def init(self, context):
        _sync_sockets(self.outputs, interface_inputs(self.id_data))
        self.apply_tint()

    def draw_buttons(self, context, layout):
        self.draw_problems(layout)
        layout.operator("sdf.group_input_add", text="Add Input", icon="ADD")

    def draw_buttons_ext(self, context, layout):
        self.draw_all_problems(layout)
        layout.label(text="Shapes come from the Group node using this tree.", icon="INFO")
        layout.label(text="Shown on its own, each is a stand-in sphere.")
        layout.operator("sdf.group_input_add", text="Add Input", icon="ADD")


CLASSES = (SdfGroupNode, SdfGroupInputNode)
register_classes, unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    register_classes()
    events.refresh_steps.append(sync_tree)  # first: the problems read the synced sockets


def unregister():
    if sync_tree in events.refresh_steps:
        events.refresh_steps.remove(sync_tree)
    unregister_classes()

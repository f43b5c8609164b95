"""The Add menu of SDF trees: one submenu per category, appended to Blender's NODE_MT_add.

Categories come from the catalogue (in sdf_nodes.catalog.CATEGORIES order, only those that have
node types, so Building or Heightfield appear once such node types exist), then the add-on's
own: Input, Group, Output, Layout. Menu entries run Blender's node.add_node, so the new node
follows the mouse as with any built-in node. Appending to NODE_MT_add, with a poll on the tree
type, works from Blender 4.2 to 5.0 (nodeitems_utils is the legacy path and not used).
"""
import bpy

from ...sdf_nodes import CATALOG, CATEGORIES
from .. import ids
from .dependencies import uses_tree

# Add-on node types by their category, after the catalogue's.
ADDON_ENTRIES = (
    (ids.INPUT_CATEGORY, ((ids.OBJECT_TRANSFORM, "Object Transform"), (ids.MESH_OBJECT, "Mesh Object"), (ids.GROUP_INPUT, "SDF Group Input"))),
    (ids.GROUP_CATEGORY, ((ids.GROUP, "Group"),)),
    (ids.OUTPUT_CATEGORY, ((ids.OUTPUT, "SDF Output"),)),
    (ids.LAYOUT_CATEGORY, ((ids.FRAME, "Frame"), (ids.REROUTE, "Reroute"))),
)


def catalogue_categories():
    """Categories that have node types, in CATEGORIES order (unknown ones after, by name)."""
    used = {t.category for t in CATALOG.values()}
    order = [c for c in CATEGORIES if c in used]
    return order + sorted(used - set(order))


def menu_entries():
    """[(category, [(node idname, label)])] in menu order."""
    out = []
    for cat in catalogue_categories():
        out.append((cat, [(ids.node_idname(t.name), t.label) for t in CATALOG.values() if t.category == cat]))
    out.extend((cat, list(entries)) for cat, entries in ADDON_ENTRIES)
    return out


def menu_idname(category):
    return "NODE_MT_sdf_add_" + "".join(c if c.isalnum() else "_" for c in category.lower())


def _in_sdf_tree(context):
    space = context.space_data
    return space is not None and getattr(space, "tree_type", None) == ids.TREE


def _add(layout, idname, label):
    op = layout.operator("node.add_node", text=label)
    op.type = idname
    op.use_transform = True
    return op


def _draw_group_trees(layout, context):
    """One entry per SDF tree that can be instanced here, adding a Group node set to it."""
    edit = context.space_data.edit_tree
    trees = [t for t in bpy.data.node_groups if t.bl_idname == ids.TREE and edit is not None and not uses_tree(t, edit)]
    if trees:
        layout.separator()
    for t in trees:
        op = _add(layout, ids.GROUP, t.name)
        item = op.settings.add()
        item.name = "node_tree"
        item.value = f"bpy.data.node_groups[{t.name!r}]"


def make_menu_class(category, entries):
    def draw(self, context):
        layout = self.layout
        for idname, label in entries:
            _add(layout, idname, label)
        if category == ids.GROUP_CATEGORY:
            _draw_group_trees(layout, context)

    return type(menu_idname(category), (bpy.types.Menu,), {
        "bl_idname": menu_idname(category),
        "bl_label": category,
        "poll": classmethod(lambda cls, context: _in_sdf_tree(context)),
        "draw": draw,
        "__module__": __name__,
    })


_menus = []


def draw_add_menu(self, context):
    """Appended to NODE_MT_add: the SDF categories, only in SDF trees."""
    if not _in_sdf_tree(context):
        return
    layout = self.layout
    for cls in _menus:
        layout.menu(cls.bl_idname)


def make_classes():
    _menus[:] = [make_menu_class(cat, entries) for cat, entries in menu_entries()]
    return tuple(_menus)


def register():
    for cls in make_classes():
        bpy.utils.register_class(cls)
    bpy.types.NODE_MT_add.append(draw_add_menu)


def unregister():
    bpy.types.NODE_MT_add.remove(draw_add_menu)
    for cls in reversed(_menus):
        bpy.utils.unregister_class(cls)
    _menus.clear()

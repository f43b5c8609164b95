"""register() / unregister(): twice in a row, and nothing left behind."""

import pytest

bpy = pytest.importorskip("bpy")

import blender_env  # noqa: E402
from blender_env import pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender

MENUS = ("NODE_MT_add", "TOPBAR_MT_file_import", "TOPBAR_MT_file_export")


def ours(fn):
    return getattr(fn, "__module__", "").startswith(blender_env.PACKAGE)


def state():
    """Everything the add-on may register, as a dict of what is there now."""
    from sdf_raymarch.addon import ids, panels
    from sdf_raymarch.addon.node_tree import add_menu as menus, diagnostics, tree_ops
    from sdf_raymarch.addon.operators import scene_files
    from sdf_raymarch.sdf_nodes import CATALOG
    node_idnames = [ids.node_idname(n) for n in CATALOG] + [ids.OUTPUT, ids.GROUP, ids.GROUP_INPUT, ids.OBJECT_TRANSFORM]
    kc = bpy.context.window_manager.keyconfigs.addon
    km = kc.keymaps.get("Node Editor") if kc else None
    view3d = kc.keymaps.get("3D View") if kc else None
    return {
        "tree": bpy.types.NodeTree.bl_rna_get_subclass_py(ids.TREE),
        "tree_attr": getattr(bpy.types, ids.TREE, None),
        "socket": bpy.types.NodeSocket.bl_rna_get_subclass_py(ids.SOCKET),
        "nodes": [n for n in node_idnames if bpy.types.Node.bl_rna_get_subclass_py(n) is not None],
        "menus": [m for m in (menus.menu_idname(c) for c, _ in menus.menu_entries())
                  if bpy.types.Menu.bl_rna_get_subclass_py(m) is not None],
        "panels": [p.bl_idname for p in panels.CLASSES if bpy.types.Panel.bl_rna_get_subclass_py(p.bl_idname)],
        "operators": [o.__name__ for o in scene_files.CLASSES + tree_ops.CLASSES if bpy.types.Operator.bl_rna_get_subclass_py(o.__name__)],
        "scene_prop": hasattr(bpy.types.Scene, "sdf_raymarch"),
        "object_prop": hasattr(bpy.types.Object, "sdf_raymarch"),
        "view3d_keys": [k.idname for k in view3d.keymap_items if k.idname.startswith("sdf.")] if view3d else [],
        "menu_draw": [m for m in MENUS if any(ours(f) for f in getattr(bpy.types, m)._dyn_ui_initialize())],
        "handlers": [name for name in ("load_post", "frame_change_post", "depsgraph_update_post")
                     if any(ours(f) for f in getattr(bpy.app.handlers, name))],
        "keys": [k.idname for k in km.keymap_items if k.idname.startswith("sdf.")] if km else [],
        "timers": list(diagnostics._link_timers),
    }


def assert_registered(s):
    from sdf_raymarch.sdf_nodes import CATALOG
    assert s["tree"] is not None and s["socket"] is not None
    assert len(s["nodes"]) == len(CATALOG) + 4
    assert s["menus"] and s["panels"] and len(s["operators"]) >= 2
    assert s["scene_prop"] and s["object_prop"]
    assert s["menu_draw"] == list(MENUS)
    assert s["handlers"] == ["load_post", "frame_change_post", "depsgraph_update_post"]


def assert_clean(s):
    assert s == {"tree": None, "tree_attr": None, "socket": None, "nodes": [], "menus": [], "panels": [],
                 "operators": [], "scene_prop": False, "object_prop": False, "view3d_keys": [],
                 "menu_draw": [], "handlers": [], "keys": [],
                 "timers": []}


def test_register_unregister_twice_leaves_nothing(pkg, scene):
    tree = blender_env.new_tree("Kept")
    blender_env.output(tree, blender_env.add(tree, "sphere", "Ball", radius=0.75))
    assert_registered(state())
    for _ in range(2):
        pkg.unregister()
        assert_clean(state())
        pkg.register()
        assert_registered(state())
    # The data made before survives the round trips and is an SDF tree again.
    from sdf_raymarch.addon.node_tree import convert
    tree = bpy.data.node_groups["Kept"]
    graph, _ = convert.tree_to_graph(tree)
    assert graph.to_dict()["nodes"] == {"Ball": {"type": "sphere", "params": {"radius": 0.75}}}


def test_unregister_keeps_the_scenes_evaluated_tree(pkg, scene):
    """Blender 4.2 needs the tree out of the depsgraph before its types go (addon/compat.py):
    the scene still renders that tree once the add-on is back."""
    tree = blender_env.new_tree("Evaluated")
    blender_env.output(tree, blender_env.add(tree, "box", "Crate", half_size=(0.5, 0.25, 1.0)))
    scene.sdf_raymarch.tree = tree
    bpy.context.view_layer.update()
    pkg.unregister()
    assert "Evaluated" in bpy.data.node_groups
    pkg.register()
    assert scene.sdf_raymarch.tree is not None and scene.sdf_raymarch.tree.name == "Evaluated"
    from sdf_raymarch.addon import api
    graph, _ = api.scene_graph(scene)
    assert graph.to_dict()["nodes"] == {"Crate": {"type": "box", "params": {"half_size": [0.5, 0.25, 1.0]}}}


def test_register_twice_without_unregister(pkg):
    pkg.register()
    pkg.register()
    s = state()
    assert_registered(s)
    # each key once at most, never twice (none where there is no add-on key configuration)
    assert len(s["keys"]) == len(set(s["keys"])) and set(s["keys"]) <= {"sdf.edit_group", "sdf.preview_node"}


def test_unregister_removes_pending_timers(pkg, scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import diagnostics
    tree = blender_env.new_tree()
    blender_env.add(tree, "sphere", "Ball")
    gi = tree.nodes.new(ids.BUILTIN_GROUP_INPUT)  # its extension socket is not an SDF shape
    tree.links.new(gi.outputs[-1], blender_env.add(tree, "union", "U").inputs[0])
    diagnostics.refresh(tree)
    assert diagnostics._link_timers  # waiting to re-mark the bad link after Blender's update
    pkg.unregister()
    assert_clean(state())
    pkg.register()
    # (Python references to nodes do not survive re-registration: look the node up again.)
    assert bpy.data.node_groups["Scene"].nodes["Ball"].bl_idname == ids.node_idname("sphere")
    # Registering refreshed the tree: the bad link is still there, so one new timer waits.
    assert list(diagnostics._link_timers) == ["Scene"]
    assert all(bpy.app.timers.is_registered(fn) for fn in diagnostics._link_timers.values())


def test_menus_follow_the_catalogue_categories(pkg):
    from sdf_raymarch.addon.node_tree import add_menu as menus
    from sdf_raymarch.sdf_nodes import CATALOG, CATEGORIES
    cats = [c for c, _ in menus.menu_entries()]
    used = [c for c in CATEGORIES if any(t.category == c for t in CATALOG.values())]
    assert cats[:len(used)] == used
    assert cats[len(used):] == ["Input", "Group", "Output", "Layout"]
    listed = {idname for _, entries in menus.menu_entries() for idname, _ in entries}
    from sdf_raymarch.addon import ids
    assert {ids.node_idname(n) for n in CATALOG} <= listed
    # Every entry names a node type that exists.
    for idname in listed:
        assert bpy.types.Node.bl_rna_get_subclass_py(idname) or idname in (ids.FRAME, ids.REROUTE)


def test_new_category_gets_a_menu(pkg, monkeypatch):
    """A catalogue entry in a category brings its menu entry, derived from the catalogue."""
    from sdf_raymarch.addon.node_tree import add_menu as menus
    from sdf_raymarch.sdf_nodes import CATALOG, catalog
    import dataclasses
    fake = dataclasses.replace(CATALOG["box"], name="wall_test", label="Wall", category="Heightfield")
    monkeypatch.setitem(CATALOG, "wall_test", fake)
    cats = [c for c, _ in menus.menu_entries()]
    assert "Heightfield" in cats and cats.index("Heightfield") < cats.index("Input")
    assert ("SdfWallTestNode", "Wall") in dict(menus.menu_entries())["Heightfield"]
    assert catalog.CATEGORIES.index("Building") > catalog.CATEGORIES.index("Domain")

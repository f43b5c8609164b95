"""Load the checkout as the package `sdf_raymarch`, as Blender loads the extension.

Inside Blender the checkout is `bl_ext.<repo>.sdf_raymarch` and addon/ imports its siblings
relatively (`from ..sdf_nodes import ...`); loading it here under one package name runs those
imports exactly as Blender does. Tests that use bpy must use `sdf_raymarch.sdf_nodes`, not the
top-level `sdf_nodes` the pure tests import: they are two copies of the same modules, and their
classes are not the same classes.
"""
import importlib.util
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = "sdf_raymarch"


def load_package():
    """The checkout as package `sdf_raymarch` (imported once per process)."""
    if PACKAGE in sys.modules:
        return sys.modules[PACKAGE]
    spec = importlib.util.spec_from_file_location(
        PACKAGE, os.path.join(ROOT, "__init__.py"), submodule_search_locations=[ROOT])
    module = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = module
    spec.loader.exec_module(module)
    return module


def fresh_file():
    """An empty file: no trees, one scene, no objects (registration stays)."""
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def registered():
    """The package, registered (once per process; tests that unregister register it again)."""
    pkg = load_package()
    addon = sys.modules.get(PACKAGE + ".addon")
    if addon is None or not addon._registered:
        pkg.register()
    return pkg


def add(tree, type_name, name=None, **params):
    """A catalogue node of `type_name` in `tree`, with params set by catalogue name."""
    from sdf_raymarch.addon import ids
    node = tree.nodes.new(ids.node_idname(type_name))
    if name:
        node.name = name
    for k, v in params.items():
        setattr(node, "sdf_" + k, v)
    return node


def link(tree, src, dst, socket=0):
    """Link src's SDF output to dst's input `socket` (an identifier or an index)."""
    target = dst.inputs[socket] if isinstance(socket, int) else next(s for s in dst.inputs if s.identifier == socket)
    return tree.links.new(src.outputs[0], target)


def new_tree(name="Scene"):
    import bpy
    from sdf_raymarch.addon import ids
    return bpy.data.node_groups.new(name, ids.TREE)


def output(tree, src=None):
    from sdf_raymarch.addon import ids
    out = tree.nodes.new(ids.OUTPUT)
    if src is not None:
        link(tree, src, out)
    return out


def build_reference_scene(scene):
    """A tree using every kind of node the add-on has: primitives, a boolean, a domain op, a
    Group instance (group "Hollow": its one input with a ball cut out of its centre), an Object
    Transform following the empty "Handle" at (3, 0, 0), a reroute and a frame. Returns the tree;
    REFERENCE_GRAPH is what it converts to."""
    import bpy
    from sdf_raymarch.addon import ids
    hollow = new_tree("Hollow")
    hollow.interface.new_socket("Shape", in_out="INPUT", socket_type=ids.SOCKET)
    gi = hollow.nodes.new(ids.GROUP_INPUT)
    core = add(hollow, "sphere", "Core", radius=0.3)
    cut = add(hollow, "subtraction", "Cut")
    hollow.links.new(gi.outputs[0], cut.inputs["a"])
    link(hollow, core, cut, "b")
    output(hollow, cut)

    handle = bpy.data.objects.new("Handle", None)
    scene.collection.objects.link(handle)
    handle.location = (3.0, 0.0, 0.0)

    tree = new_tree("Scene")
    crate = add(tree, "box", "Crate", half_size=(0.6, 0.6, 0.6), color=(0.8, 0.5, 0.2))
    crate.label = "Wooden crate"
    group = tree.nodes.new(ids.GROUP)
    group.name = "Hole"
    group.node_tree = hollow
    link(tree, crate, group, 0)
    follow = tree.nodes.new(ids.OBJECT_TRANSFORM)
    follow.name = "Follow"
    follow.object = handle
    link(tree, group, follow, "shape")
    ball = add(tree, "sphere", "Ball")
    lift = add(tree, "translate", "Lift", offset=(0.0, 0.0, 2.0))
    reroute = tree.nodes.new(ids.REROUTE)
    link(tree, ball, reroute)
    tree.links.new(reroute.outputs[0], lift.inputs["shape"])
    union = add(tree, "union", "U")
    link(tree, follow, union, "a")
    link(tree, lift, union, "b")
    frame = tree.nodes.new(ids.FRAME)
    ball.parent = frame
    output(tree, union)
    scene.sdf_raymarch.tree = tree
    bpy.context.view_layer.update()  # matrix_world of the empty
    return tree


REFERENCE_GRAPH = {
    "format": "sdf-scene",
    "version": 1,
    "nodes": {
        "Crate": {"type": "box", "label": "Wooden crate",
                  "params": {"half_size": [0.6, 0.6, 0.6], "color": [0.8, 0.5, 0.2]}},
        "Follow": {"type": "transform",
                   "params": {"location": [3.0, 0.0, 0.0]},  # rotation and scale: the defaults
                   "inputs": {"shape": "Hole/Cut"}},
        "Ball": {"type": "sphere"},
        "Lift": {"type": "translate", "params": {"offset": [0.0, 0.0, 2.0]}, "inputs": {"shape": "Ball"}},
        "U": {"type": "union", "inputs": {"a": "Follow", "b": "Lift"}},
        "Hole/Core": {"type": "sphere", "params": {"radius": 0.3}},
        "Hole/Cut": {"type": "subtraction", "inputs": {"a": "Crate", "b": "Hole/Core"}},
    },
    "output": "U",
}


# pytest fixtures, imported by the test_addon_* modules (`from blender_env import pkg, scene`)

@pytest.fixture(scope="module")
def pkg():
    return registered()


@pytest.fixture
def scene(pkg):
    return fresh_file()

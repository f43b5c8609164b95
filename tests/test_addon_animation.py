"""Animated and driven parameters, and shapes that follow objects."""
import pytest

bpy = pytest.importorskip("bpy")

import blender_env  # noqa: E402
from blender_env import add, link, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender


def keyframe_linear(node, attr, values):
    for frame, value in values:
        setattr(node, attr, value)
        node.keyframe_insert(attr, frame=frame)
    ad = node.id_data.animation_data
    for fc in _fcurves(ad.action, ad):
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"


def _fcurves(action, ad):
    if hasattr(action, "fcurves"):  # Blender 4.x
        return list(action.fcurves)
    from bpy_extras import anim_utils  # layered actions (4.4+)
    return list(anim_utils.action_get_channelbag_for_slot(action, ad.action_slot).fcurves)


def test_keyframed_parameter_interpolates_into_the_graph(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = new_tree()
    ball = add(tree, "sphere", "Ball")
    output(tree, ball)
    scene.sdf_raymarch.tree = tree
    keyframe_linear(ball, "sdf_radius", [(1, 1.0), (10, 2.0)])
    assert tree.animation_data.action is not None
    scene.frame_set(5)
    graph, _ = convert.tree_to_graph(tree)
    assert graph.nodes["Ball"].params["radius"] == pytest.approx(1.0 + 4.0 / 9.0, abs=1e-6)
    scene.frame_set(10)
    assert convert.tree_to_graph(tree)[0].nodes["Ball"].params["radius"] == 2.0
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    assert Evaluator(convert.tree_to_graph(tree)[0]).distance((3.0, 0.0, 0.0)) == pytest.approx(1.0)


def test_vector_keyframes_and_drivers(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = new_tree()
    box = add(tree, "box", "Box")
    move = add(tree, "translate", "Move")
    link(tree, box, move)
    output(tree, move)
    scene.sdf_raymarch.tree = tree
    keyframe_linear(move, "sdf_offset", [(0, (0.0, 0.0, 0.0)), (20, (2.0, 4.0, -2.0))])
    driver = box.driver_add("sdf_half_size", 2).driver
    driver.type = "SCRIPTED"
    driver.use_self = False
    driver.expression = "frame / 10"
    scene.frame_set(5)
    graph = convert.tree_to_graph(tree)[0]
    assert graph.nodes["Move"].params["offset"] == pytest.approx([0.5, 1.0, -0.5], abs=1e-6)
    assert graph.resolved("Box").half_size == pytest.approx((0.5, 0.5, 0.5), abs=1e-6)
    scene.frame_set(15)
    graph = convert.tree_to_graph(tree)[0]
    assert graph.nodes["Box"].params["half_size"] == pytest.approx([0.5, 0.5, 1.5], abs=1e-6)


def test_keyframes_inside_a_group_follow_the_frame(scene):
    """A group tree is reached through a node property, which Blender's dependency graph does not
    follow; the tree's list of the groups it uses (sdf_uses) is what makes its keyframes play."""
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    grp = new_tree("Pulse")
    ball = add(grp, "sphere", "Ball")
    output(grp, ball)
    keyframe_linear(ball, "sdf_radius", [(1, 0.5), (11, 1.5)])
    tree = new_tree("Main")
    g = tree.nodes.new(ids.GROUP)
    g.name = "P"
    g.node_tree = grp
    output(tree, g)
    scene.sdf_raymarch.tree = tree
    assert [r.tree for r in tree.sdf_uses] == [grp]
    scene.frame_set(6)
    assert convert.tree_to_graph(tree)[0].nodes["P/Ball"].params["radius"] == pytest.approx(1.0, abs=1e-6)
    scene.frame_set(11)
    assert convert.tree_to_graph(tree)[0].nodes["P/Ball"].params["radius"] == pytest.approx(1.5)


def test_shape_follows_an_animated_and_a_moved_object(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    empty = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(empty)
    tree = new_tree()
    ball = add(tree, "sphere", "Ball", radius=0.5)
    follow = tree.nodes.new(ids.OBJECT_TRANSFORM)
    follow.name = "Follow"
    follow.object = empty
    link(tree, ball, follow)
    output(tree, follow)
    scene.sdf_raymarch.tree = tree
    empty.location = (0.0, 0.0, 0.0)
    empty.keyframe_insert("location", frame=1)
    empty.location = (4.0, 0.0, 0.0)
    empty.keyframe_insert("location", frame=9)
    scene.frame_set(9)
    ev = Evaluator(convert.tree_to_graph(tree)[0])
    assert ev.distance((4.0, 0.0, 0.0)) == pytest.approx(-0.5)
    scene.frame_set(1)
    ev = Evaluator(convert.tree_to_graph(tree)[0])
    assert ev.distance((4.0, 0.0, 0.0)) == pytest.approx(3.5)
    # Moved by hand (a gizmo drag is the same): parent it too, to check world space.
    empty.animation_data_clear()
    parent = bpy.data.objects.new("Parent", None)
    scene.collection.objects.link(parent)
    parent.location = (0.0, 10.0, 0.0)
    empty.parent = parent
    empty.location = (1.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    graph = convert.tree_to_graph(tree)[0]
    assert graph.nodes["Follow"].params["location"] == [1.0, 10.0, 0.0]
    assert Evaluator(graph).distance((1.0, 10.0, 0.0)) == pytest.approx(-0.5)


def test_object_problems_refresh_when_the_object_changes(scene):
    from sdf_raymarch.addon import ids
    empty = bpy.data.objects.new("Flat", None)
    scene.collection.objects.link(empty)
    tree = new_tree()
    follow = tree.nodes.new(ids.OBJECT_TRANSFORM)
    assert follow.diag_message.startswith("choose the object")
    link(tree, add(tree, "sphere", "Ball"), follow)
    output(tree, follow)
    follow.object = empty
    assert follow.diag_message == ""
    empty.scale = (1.0, 0.0, 1.0)
    bpy.context.view_layer.update()  # depsgraph_update_post: the tree following it refreshes
    assert "is mirrored or flattened" in follow.diag_message
    empty.scale = (1.0, 1.0, 1.0)
    bpy.context.view_layer.update()
    assert follow.diag_message == ""


def test_evaluated_scene_gives_the_frames_values(scene):
    """What a render engine does: read the evaluated scene of a depsgraph; its tree pointer leads
    to the evaluated tree, and its Group nodes to evaluated group trees."""
    from sdf_raymarch.addon import api
    tree = blender_env.build_reference_scene(scene)
    keyframe_linear(bpy.data.node_groups["Hollow"].nodes["Core"], "sdf_radius", [(1, 0.1), (5, 0.5)])
    scene.frame_set(3)
    ev_scene = scene.evaluated_get(bpy.context.evaluated_depsgraph_get())
    assert ev_scene.sdf_raymarch.tree.is_evaluated
    graph, node_map = api.scene_graph(ev_scene)
    assert graph.validate() == []
    assert graph.nodes["Hole/Core"].params["radius"] == pytest.approx(0.3, abs=1e-6)
    assert graph.nodes["Crate"].params == blender_env.REFERENCE_GRAPH["nodes"]["Crate"]["params"]
    assert node_map["Crate"].name == tree.nodes["Crate"].name

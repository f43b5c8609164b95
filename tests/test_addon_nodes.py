"""Node classes generated from the catalogue, and trees built through bpy converted to Graphs."""
import math

import pytest

bpy = pytest.importorskip("bpy")

import blender_env  # noqa: E402
from blender_env import add, link, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender

RNA_TYPES = {"float": "FLOAT", "int": "INT", "bool": "BOOLEAN", "vec3": "FLOAT", "color": "FLOAT",
             "int3": "INT", "bool3": "BOOLEAN", "enum": "ENUM", "path": "STRING",
             "polylines": "STRING"}


def test_every_catalogue_type_is_a_node_with_its_params_and_sockets(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert, properties
    from sdf_raymarch.sdf_nodes import CATALOG
    from sdf_raymarch.sdf_nodes.catalog import LINKABLE
    tree = new_tree()
    for t in CATALOG.values():
        node = tree.nodes.new(ids.node_idname(t.name))
        assert node.bl_label == t.label
        # shape inputs, then a socket per float, int, vector and colour parameter (fields.py)
        linkable = [p for p in t.params if p.linkable]
        assert [s.identifier for s in node.inputs] == list(t.inputs) + [p.name for p in linkable]
        assert all(s.bl_idname == ids.SOCKET for s in node.inputs[:len(t.inputs)])
        assert [s.bl_idname for s in node.inputs[len(t.inputs):]] == [
            ids.VALUE_SOCKETS[LINKABLE[p.kind]] for p in linkable]
        if t.role == "value":
            assert [(s.identifier, s.bl_idname) for s in node.outputs] == [
                (name, ids.VALUE_SOCKETS[kind]) for name, kind in t.outputs]
        else:
            assert [(s.identifier, s.bl_idname) for s in node.outputs] == [("sdf", ids.SOCKET)]
        for p in t.params:
            rna = node.bl_rna.properties[properties.attr_name(p)]
            assert rna.type == RNA_TYPES[p.kind], (t.name, p.name)
            assert rna.is_animatable or p.kind in ("path", "polylines"), (t.name, p.name)  # Blender animates no strings
            if p.kind in properties.VECTOR_KINDS:
                assert rna.array_length == 3
                assert properties.plain(p, rna.default_array) == properties.plain(p, p.default)
            elif p.kind != "enum":
                assert properties.plain(p, rna.default) == properties.plain(p, p.default)
            if p.doc:
                assert rna.description == p.doc
            if p.kind == "color":
                assert rna.subtype == "COLOR"
            elif p.subtype != "NONE" and p.kind in ("float", "vec3"):
                assert rna.subtype == properties.FLOAT_SUBTYPES.get(p.subtype) or \
                    rna.subtype == properties.VECTOR_SUBTYPES.get(p.subtype), (t.name, p.name, rna.subtype)
            if p.min is not None and p.kind in ("float", "vec3", "color"):
                assert rna.soft_min == pytest.approx(p.min, rel=1e-6)
                assert rna.hard_min < p.min  # soft only: the validator names values below it
    graph, _ = convert.tree_to_graph(tree)
    # Fresh nodes hold their defaults, which a scene file leaves out.
    assert all(n.params == {} for n in graph.nodes.values())
    assert {n.type for n in graph.nodes.values()} == set(CATALOG)


def test_subtypes_and_units_reach_blender(scene):
    from sdf_raymarch.addon import ids
    tree = new_tree()
    rot = tree.nodes.new(ids.node_idname("rotate")).bl_rna.properties["sdf_rotation"]
    assert rot.subtype == "EULER" and rot.unit == "ROTATION"
    radius = tree.nodes.new(ids.node_idname("sphere")).bl_rna.properties["sdf_radius"]
    assert radius.subtype == "DISTANCE" and radius.unit == "LENGTH"
    center = tree.nodes.new(ids.node_idname("sphere")).bl_rna.properties["sdf_center"]
    assert center.subtype == "TRANSLATION"
    axes = tree.nodes.new(ids.node_idname("mirror")).bl_rna.properties["sdf_axes"]
    assert axes.type == "BOOLEAN" and axes.array_length == 3


def test_reference_tree_converts_to_the_expected_graph(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = blender_env.build_reference_scene(scene)
    graph, node_map = convert.tree_to_graph(tree)
    assert graph.validate() == []
    d = graph.to_dict()
    assert d == blender_env.REFERENCE_GRAPH
    # Ids map back to the nodes that made them; inlined ones to the node inside the group,
    # with the Group node as the one that answers for them in this tree.
    assert node_map["Crate"] == tree.nodes["Crate"]
    assert node_map["Hole/Core"] == bpy.data.node_groups["Hollow"].nodes["Core"]
    assert node_map.top["Hole/Core"] == tree.nodes["Hole"]
    assert node_map["Hole"] == tree.nodes["Hole"]


def test_reference_tree_distances(scene):
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    ev = Evaluator(convert.tree_to_graph(blender_env.build_reference_scene(scene))[0])
    expect = {
        (3.0, 0.0, 0.0): 0.3,     # centre of the crate: inside the ball cut out of it
        (3.0, 0.0, 0.45): -0.15,  # in the wall between the cut (r 0.3) and the crate's top (0.6)
        (0.0, 0.0, 2.0): -0.5,    # centre of the lifted ball
        (0.0, 0.0, 0.0): 1.5,     # below the ball
        (3.0, 0.0, 2.0): 1.4,     # above the crate
    }
    for p, d in expect.items():
        assert ev.distance(p) == pytest.approx(d, abs=1e-6), p


def test_object_transform_takes_rotation_and_scale(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    empty = bpy.data.objects.new("E", None)
    scene.collection.objects.link(empty)
    empty.location = (1.0, 2.0, 3.0)
    empty.rotation_euler = (0.0, 0.0, math.pi / 2)
    empty.scale = (2.0, 2.0, 2.0)
    bpy.context.view_layer.update()
    tree = new_tree()
    box = add(tree, "box", "Bar", half_size=(1.0, 0.1, 0.1))
    ot = tree.nodes.new(ids.OBJECT_TRANSFORM)
    ot.object = empty
    link(tree, box, ot)
    output(tree, ot)
    graph, _ = convert.tree_to_graph(tree)
    p = graph.nodes[ot.name].params
    assert set(p) == {"location", "rotation", "scale"}
    assert p["location"] == [1.0, 2.0, 3.0]
    assert p["rotation"] == pytest.approx([0.0, 0.0, math.pi / 2], abs=1e-6)
    assert p["scale"] == pytest.approx([2.0, 2.0, 2.0])
    ev = Evaluator(graph)
    # The bar, along X in its own space, lies along Y after the quarter turn, twice as long.
    assert ev.distance((1.0, 2.0 + 1.9, 3.0)) == pytest.approx(-0.1, abs=1e-5)
    assert ev.distance((1.0 + 1.9, 2.0, 3.0)) == pytest.approx(1.7, abs=1e-5)


def test_reroutes_muted_nodes_and_muted_links(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = new_tree()
    ball = add(tree, "sphere", "Ball")
    r1 = tree.nodes.new("NodeReroute")
    r2 = tree.nodes.new("NodeReroute")
    link(tree, ball, r1)
    tree.links.new(r1.outputs[0], r2.inputs[0])
    grow = add(tree, "round", "Grow", radius=0.1)
    tree.links.new(r2.outputs[0], grow.inputs[0])
    shift = add(tree, "translate", "Shift", offset=(1.0, 0.0, 0.0))
    link(tree, grow, shift)
    out = output(tree, shift)
    graph, _ = convert.tree_to_graph(tree)
    assert graph.nodes["Grow"].inputs == {"shape": "Ball"}
    assert graph.output == "Shift"
    # A muted node passes its first input on and is no node of the graph.
    shift.mute = True
    graph, _ = convert.tree_to_graph(tree)
    assert "Shift" not in graph.nodes and graph.output == "Grow"
    assert graph.validate() == []
    # A muted primitive has nothing to pass on.
    shift.mute = False
    ball.mute = True
    graph, node_map = convert.tree_to_graph(tree)
    msgs = [str(p) for p in graph.validate()]
    assert "node 'Grow': input shape is not connected" in msgs
    assert any("muted node 'Ball'" in m and m.startswith("node 'Grow'") for m in msgs)
    ball.mute = False
    # A muted link counts as absent.
    out.inputs[0].links[0].is_muted = True
    graph, _ = convert.tree_to_graph(tree)
    assert graph.output is None
    assert any("connect the shape" in str(p) for p in graph.validate())


def test_active_output_among_several(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = new_tree()
    a = add(tree, "sphere", "A")
    b = add(tree, "box", "B")
    out_a = output(tree, a)
    out_b = output(tree, b)  # the newest output is the active one
    assert not out_a.is_active_output and out_b.is_active_output
    assert convert.tree_to_graph(tree)[0].output == "B"
    out_a.is_active_output = True
    assert not out_b.is_active_output
    assert convert.tree_to_graph(tree)[0].output == "A"
    out_a.is_active_output = False  # none marked active: a clear problem
    tree.nodes.active = None
    graph, _ = convert.tree_to_graph(tree)
    assert graph.output is None
    assert any("2 SDF Output nodes and none is marked active" in p.message for p in graph.validate())
    out_b.mute = True  # a muted output does not count
    assert convert.tree_to_graph(tree)[0].output == "A"


def test_no_output_node(scene):
    from sdf_raymarch.addon.node_tree import convert
    tree = new_tree("Lonely")
    add(tree, "sphere", "Ball")
    graph, _ = convert.tree_to_graph(tree)
    assert graph.output is None
    assert "tree 'Lonely' has no SDF Output node (Add > Output > SDF Output)" in [p.message for p in graph.validate()]
    with pytest.raises(Exception):
        graph.check()


def test_ids_are_names_and_stay_unique(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    grp = new_tree("G")
    output(grp, add(grp, "sphere", "Ball"))
    tree = new_tree()
    clash = add(tree, "box", "Tower/Ball")  # the id the group below would give its ball
    g = tree.nodes.new(ids.GROUP)
    g.name = "Tower"
    g.node_tree = grp
    u = add(tree, "union", "U")
    link(tree, clash, u, "a")
    link(tree, g, u, "b")
    output(tree, u)
    graph, node_map = convert.tree_to_graph(tree)
    assert graph.nodes["Tower/Ball"].type == "box" and node_map["Tower/Ball"] == clash
    assert graph.nodes["Tower/Ball~2"].type == "sphere" and node_map.top["Tower/Ball~2"] == g
    assert graph.nodes["U"].inputs == {"a": "Tower/Ball", "b": "Tower/Ball~2"}


def test_group_in_group_prefixes_ids_and_follows_inputs(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    inner = new_tree("Inner")
    inner.interface.new_socket("Shape", in_out="INPUT", socket_type=ids.SOCKET)
    gi = inner.nodes.new(ids.GROUP_INPUT)
    move = add(inner, "translate", "Move", offset=(0.0, 0.0, 1.0))
    inner.links.new(gi.outputs[0], move.inputs[0])
    output(inner, move)
    outer = new_tree("Outer")
    outer.interface.new_socket("Thing", in_out="INPUT", socket_type=ids.SOCKET)
    gi2 = outer.nodes.new(ids.BUILTIN_GROUP_INPUT)  # Blender's own Group Input works as well
    g_in = outer.nodes.new(ids.GROUP)
    g_in.name = "Twice"
    g_in.node_tree = inner
    outer.links.new(gi2.outputs[0], g_in.inputs[0])
    g_in2 = outer.nodes.new(ids.GROUP)
    g_in2.name = "Again"
    g_in2.node_tree = inner
    link(outer, g_in, g_in2, 0)
    output(outer, g_in2)
    top = new_tree("Top")
    ball = add(top, "sphere", "Ball", radius=0.25)
    g = top.nodes.new(ids.GROUP)
    g.name = "Stack"
    g.node_tree = outer
    assert [s.name for s in g.inputs] == ["Thing"]
    link(top, ball, g, 0)
    output(top, g)
    graph, node_map = convert.tree_to_graph(top)
    assert graph.validate() == []
    assert sorted(graph.nodes) == ["Ball", "Stack/Again/Move", "Stack/Twice/Move"]
    assert graph.nodes["Stack/Twice/Move"].inputs == {"shape": "Ball"}
    assert graph.nodes["Stack/Again/Move"].inputs == {"shape": "Stack/Twice/Move"}
    assert graph.output == "Stack/Again/Move"
    assert node_map.top["Stack/Again/Move"] == g
    assert Evaluator(graph).distance((0.0, 0.0, 2.0)) == pytest.approx(-0.25)
    # The outer group on its own: its input is a stand-in sphere, so it still previews.
    graph, node_map = convert.tree_to_graph(outer)
    assert graph.validate() == []
    stand_in = graph.nodes["Twice/Move"].inputs["shape"]
    assert graph.nodes[stand_in].type == "sphere" and node_map[stand_in] == gi2


def test_group_sockets_follow_the_interface(scene):
    from sdf_raymarch.addon import ids
    grp = new_tree("G")
    grp.interface.new_socket("A", in_out="INPUT", socket_type=ids.SOCKET)
    gi = grp.nodes.new(ids.GROUP_INPUT)
    tree = new_tree()
    g = tree.nodes.new(ids.GROUP)
    g.node_tree = grp
    ball = add(tree, "sphere", "Ball")
    link(tree, ball, g, 0)
    item_b = grp.interface.new_socket("B", in_out="INPUT", socket_type=ids.SOCKET)
    assert [s.name for s in g.inputs] == ["A", "B"] and [s.name for s in gi.outputs] == ["A", "B"]
    grp.interface.items_tree["A"].name = "Renamed"
    assert [s.name for s in g.inputs] == ["Renamed", "B"]
    assert g.inputs[0].is_linked  # kept by identifier across the rename
    grp.interface.remove(item_b)
    assert [s.name for s in g.inputs] == ["Renamed"] and [s.name for s in gi.outputs] == ["Renamed"]
    assert [r.tree for r in tree.sdf_uses] == [grp]


def test_group_poll_refuses_self_and_cycles(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import groups
    a, b = new_tree("A"), new_tree("B")
    ga = a.nodes.new(ids.GROUP)
    ga.node_tree = b
    gb = b.nodes.new(ids.GROUP)
    poll = groups._group_tree_poll
    assert not poll(gb, b)      # itself
    assert not poll(gb, a)      # A contains B: B may not contain A
    assert poll(ga, b)
    c = new_tree("C")
    assert poll(gb, c) and poll(ga, c)


def test_recursive_group_is_reported_not_followed(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    a, b = new_tree("A"), new_tree("B")
    ga = a.nodes.new(ids.GROUP)
    ga.name = "ToB"
    ga.node_tree = b
    output(a, ga)
    gb = b.nodes.new(ids.GROUP)
    gb.name = "ToA"
    gb.node_tree = a  # a script can bypass the poll
    output(b, gb)
    graph, _ = convert.tree_to_graph(a)
    msgs = [str(p) for p in graph.validate()]
    assert "node 'ToB/ToA': recursive group: 'A' contains itself (A > B > A)" in msgs
    with pytest.raises(Exception):
        graph.check()

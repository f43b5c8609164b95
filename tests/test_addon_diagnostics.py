"""Problems show on the node that causes them, and go away (colour restored) once fixed."""
import pytest

bpy = pytest.importorskip("bpy")

from blender_env import add, link, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender

USER_COLOR = (0.1, 0.6, 0.3)


def color(node):
    return tuple(round(c, 4) for c in node.color)


def error_color():
    from sdf_raymarch.addon.node_tree.base import ERROR_COLOR
    return tuple(round(c, 4) for c in ERROR_COLOR)


def test_negative_radius_marks_the_node_and_fixing_it_restores_the_users_colour(scene):
    tree = new_tree()
    ball = add(tree, "sphere", "Ball")
    output(tree, ball)
    ball.use_custom_color = True
    ball.color = USER_COLOR
    assert ball.diag_message == ""
    ball.sdf_radius = -1.0  # the property update refreshes the problems at once
    assert ball.diag_message == "radius must be at least 0, found -1"
    assert ball.use_custom_color and color(ball) == error_color()
    ball.sdf_radius = 0.5
    assert ball.diag_message == ""
    assert ball.use_custom_color and color(ball) == pytest.approx(USER_COLOR, abs=1e-4)


def test_disconnected_input_marks_the_node_and_reconnecting_clears_it(scene):
    tree = new_tree()
    a = add(tree, "sphere", "A")
    b = add(tree, "box", "B")
    u = add(tree, "union", "U")
    u.use_custom_color = False  # no colour of the user's own: none to give back
    link(tree, a, u, "a")
    lk = link(tree, b, u, "b")
    output(tree, u)
    assert u.diag_message == ""
    tree.links.remove(lk)
    assert u.diag_message == "input b is not connected"
    assert u.use_custom_color and color(u) == error_color()
    link(tree, b, u, "b")
    assert u.diag_message == ""
    assert not u.use_custom_color
    # The other nodes never were marked.
    assert a.diag_message == "" and not a.diag_marked


def test_tree_level_problems_go_to_the_tree_and_the_output(scene):
    tree = new_tree("T")
    out = output(tree)
    assert out.diag_message == "connect the shape this tree shows"
    ball = add(tree, "sphere", "Ball")
    link(tree, ball, out)
    assert out.diag_message == "" and tree.diag_message == ""
    tree.nodes.remove(out)
    assert tree.diag_message == "tree 'T' has no SDF Output node (Add > Output > SDF Output)"
    # The generic "no output" line of the graph is not repeated beside the clearer one.
    assert "\n" not in tree.diag_message


def test_problems_inside_a_group_show_on_the_group_node(scene):
    from sdf_raymarch.addon import ids
    grp = new_tree("Parts")
    ring = add(grp, "torus", "Ring")
    output(grp, ring)
    tree = new_tree("Main")
    g = tree.nodes.new(ids.GROUP)
    g.name = "Use"
    g.node_tree = grp
    output(tree, g)
    assert g.diag_message == ""
    ring.sdf_minor_radius = -0.2  # edited inside the group: the tree using it is refreshed too
    assert ring.diag_message == "minor_radius must be at least 0, found -0.2"
    assert g.diag_message == "Parts › Ring: minor_radius must be at least 0, found -0.2"
    assert color(g) == error_color()
    ring.sdf_minor_radius = 0.1
    assert g.diag_message == "" and ring.diag_message == ""


def test_unconnected_group_input_shows_on_the_group_node(scene):
    from sdf_raymarch.addon import ids
    grp = new_tree("Wrap")
    grp.interface.new_socket("Shape", in_out="INPUT", socket_type=ids.SOCKET)
    gi = grp.nodes.new(ids.GROUP_INPUT)
    r = add(grp, "round", "R")
    grp.links.new(gi.outputs[0], r.inputs[0])
    output(grp, r)
    assert r.diag_message == "" and gi.diag_message == ""  # on its own: a stand-in, no problem
    tree = new_tree("Main")
    g = tree.nodes.new(ids.GROUP)
    g.node_tree = grp
    output(tree, g)
    assert g.diag_message == "input 'Shape' is not connected"
    link(tree, add(tree, "box", "B"), g, 0)
    assert g.diag_message == ""


def test_wrong_type_links_are_marked_invalid(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import diagnostics
    tree = new_tree()
    gi = tree.nodes.new(ids.BUILTIN_GROUP_INPUT)
    u = add(tree, "union", "U")
    bad = tree.links.new(gi.outputs[-1], u.inputs["a"])  # the extension socket: no SDF shape
    good = link(tree, add(tree, "sphere", "S"), u, "b")
    output(tree, u)
    # Blender resets link validity after each update; the timer marks it again afterwards.
    for fn in list(diagnostics._link_timers.values()):
        fn()
    assert not bad.is_valid and good.is_valid
    assert "input a: it is linked from 'Group Input', which gives no SDF shape" in u.diag_message


def test_failures_inside_show_on_the_node_and_never_escape(scene, monkeypatch, capsys):
    from sdf_raymarch.addon.node_tree import convert, properties
    tree = new_tree()
    ball = add(tree, "sphere", "Ball")
    output(tree, ball)
    real = properties.read

    def broken(owner, param, attr=None):
        if param.name == "radius":
            raise RuntimeError("boom")
        return real(owner, param, attr)

    monkeypatch.setattr(properties, "read", broken)
    ball.sdf_radius = 0.7  # must not raise
    assert ball.diag_message == "could not read this node (RuntimeError: boom)"
    ball.sdf_radius = 0.8
    err = capsys.readouterr().err
    assert err.count("RuntimeError: boom") == 1  # printed once, not at every refresh
    monkeypatch.setattr(properties, "read", real)
    ball.sdf_radius = 0.9
    assert ball.diag_message == ""

    def explode(tree):
        raise ValueError("conversion exploded")

    monkeypatch.setattr(convert, "tree_to_graph", explode)
    ball.sdf_radius = 1.0  # must not raise
    assert "internal error while checking this tree (ValueError: conversion exploded)" in tree.diag_message


def test_refresh_returns_the_problems_with_node_ids(scene):
    from sdf_raymarch.addon.node_tree import diagnostics
    tree = new_tree()
    box = add(tree, "box", "Crate", half_size=(0.5, -1.0, 0.5))
    output(tree, box)
    problems = diagnostics.refresh(tree)
    assert [(p.node, p.message) for p in problems] == [("Crate", "half_size must be at least 0, found -1")]


def test_frame_change_refreshes_animated_problems(scene):
    tree = new_tree()
    ball = add(tree, "sphere", "Ball")
    output(tree, ball)
    scene.sdf_raymarch.tree = tree
    ball.sdf_radius = 0.5
    ball.keyframe_insert("sdf_radius", frame=1)
    ball.sdf_radius = -0.5
    ball.keyframe_insert("sdf_radius", frame=10)
    scene.frame_set(1)
    assert ball.diag_message == ""
    scene.frame_set(10)
    assert ball.diag_message == "radius must be at least 0, found -0.5"


def test_a_profile_linked_where_a_shape_is_needed_marks_node_and_link(scene):
    from sdf_raymarch.addon.node_tree import diagnostics
    tree = new_tree()
    circle = add(tree, "circle", "Circle")
    moved = add(tree, "translate", "Moved")
    clash = link(tree, circle, moved, "shape")
    out = output(tree, moved)
    for fn in list(diagnostics._link_timers.values()):
        fn()
    assert not clash.is_valid
    assert moved.diag_message.startswith("input shape is a 2D profile: Translate needs a 3D shape")
    # Extruded, the profile is a shape: node and links are fine again.
    tree.links.remove(clash)
    solid = add(tree, "extrude", "Solid")
    first, second = link(tree, circle, solid, "shape"), link(tree, solid, moved, "shape")
    for fn in list(diagnostics._link_timers.values()):
        fn()
    assert first.is_valid and second.is_valid
    assert moved.diag_message == "" and circle.diag_message == ""
    # A profile straight into the Output is named on the Output's link and the profile.
    link(tree, circle, out)
    assert "the output is a 2D profile" in circle.diag_message
    assert [lk for lk in diagnostics.bad_links(tree)] == [out.inputs[0].links[0]]

"""Files: .blend save and reopen, and SDF scene files (.json) in and out."""
import json
import random

import pytest

bpy = pytest.importorskip("bpy")

import blender_env  # noqa: E402
from blender_env import add, link, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)
from scenes import random_graph  # noqa: E402  (plain dicts cross to the sdf_raymarch copy)

pytestmark = pytest.mark.blender


def without_defaults(d):
    """A scene dict as the add-on writes it: params equal to their default left out."""
    from sdf_raymarch.addon.node_tree import properties
    from sdf_raymarch.sdf_nodes import CATALOG
    d = json.loads(json.dumps(d))
    for n in d["nodes"].values():
        t = CATALOG[n["type"]]
        params = {k: v for k, v in n.get("params", {}).items() if not properties.is_default(t.param(k), v)}
        if params:
            n["params"] = params
        else:
            n.pop("params", None)
    return d


def test_blend_file_keeps_trees_links_params_and_settings(scene, tmp_path):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    tree = blender_env.build_reference_scene(scene)
    s = scene.sdf_raymarch
    s.max_steps = 123
    s.shadows = "hard"
    s.view = "normal"
    s.epsilon = 0.002
    s.ao = False
    s.background = (0.2, 0.3, 0.4)
    s.use_scene_lighting = False
    ball = tree.nodes["Ball"]
    ball.use_custom_color = True
    ball.color = (0.9, 0.1, 0.5)
    links_before = sorted((lk.from_node.name, lk.to_node.name, lk.to_socket.identifier) for lk in tree.links)
    path = str(tmp_path / "kept.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert "Scene" not in bpy.data.node_groups
    bpy.ops.wm.open_mainfile(filepath=path)

    tree = bpy.data.node_groups["Scene"]
    assert tree.bl_idname == ids.TREE
    assert bpy.data.node_groups["Hollow"].bl_idname == ids.TREE
    assert sorted((lk.from_node.name, lk.to_node.name, lk.to_socket.identifier) for lk in tree.links) == links_before
    assert tree.nodes["Hole"].node_tree == bpy.data.node_groups["Hollow"]
    assert tree.nodes["Follow"].object == bpy.data.objects["Handle"]
    assert tuple(tree.nodes["Crate"].sdf_half_size) == pytest.approx((0.6, 0.6, 0.6))
    assert tree.nodes["Crate"].label == "Wooden crate"
    assert tuple(tree.nodes["Ball"].color) == pytest.approx((0.9, 0.1, 0.5))
    sc = bpy.context.scene
    s = sc.sdf_raymarch
    # the scene-level tree came back as an SDF object carrying it (addon/sdf_objects.py)
    from sdf_raymarch.addon import sdf_objects
    assert s.tree is None and [o.sdf_raymarch.tree for o in sdf_objects.sdf_objects(sc)] == [tree]
    assert (s.max_steps, s.shadows, s.view, s.ao, s.use_scene_lighting) == (123, "hard", "normal", False, False)
    assert s.epsilon == pytest.approx(0.002)
    assert tuple(s.background) == pytest.approx((0.2, 0.3, 0.4))
    graph, _ = convert.tree_to_graph(tree)
    assert graph.to_dict() == blender_env.REFERENCE_GRAPH
    assert all(n.diag_message == "" for n in tree.nodes if hasattr(n, "diag_message"))


def test_json_export_import_round_trip(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes import Graph
    blender_env.build_reference_scene(scene)
    scene.sdf_raymarch.max_steps = 77
    cam_data = bpy.data.cameras.new("Cam")
    cam = bpy.data.objects.new("Cam", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.location = (5.0, -5.0, 3.0)
    bpy.context.view_layer.update()
    first = tmp_path / "first.json"
    assert bpy.ops.sdf.export_scene(filepath=str(first), tree_name="Scene") == {"FINISHED"}
    data = json.loads(first.read_text())
    assert {k: data[k] for k in ("format", "version", "nodes", "output")} == blender_env.REFERENCE_GRAPH
    assert data["render"]["max_steps"] == 77
    assert data["camera"]["location"] == [5.0, -5.0, 3.0]
    assert Graph.load(str(first)).validate() == []

    scene.sdf_raymarch.max_steps = 5
    assert bpy.ops.sdf.import_scene(filepath=str(first)) == {"FINISHED"}
    imported = bpy.data.node_groups["first"]
    from sdf_raymarch.addon import sdf_objects
    assert [o.sdf_raymarch.tree for o in sdf_objects.sdf_objects(scene)] == [imported]  # an SDF object carries it
    assert scene.sdf_raymarch.max_steps == 77  # the file's render section taken in
    assert convert.tree_to_graph(imported)[0].to_dict() == blender_env.REFERENCE_GRAPH
    second = tmp_path / "second.json"
    assert bpy.ops.sdf.export_scene(filepath=str(second), tree_name="first") == {"FINISHED"}
    assert second.read_text() == first.read_text()


def test_import_errors_are_one_line_reports(scene, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    # In background mode Blender turns an ERROR report into a RuntimeError for the caller.
    with pytest.raises(RuntimeError, match=r"not valid JSON") as info:
        bpy.ops.sdf.import_scene(filepath=str(bad))
    assert "\n" not in str(info.value).strip()
    newer = tmp_path / "newer.json"
    newer.write_text(json.dumps({"format": "sdf-scene", "version": 99, "nodes": {}}))
    with pytest.raises(RuntimeError, match=r"version 99 is not supported"):
        bpy.ops.sdf.import_scene(filepath=str(newer))
    with pytest.raises(RuntimeError, match=r"cannot read"):
        bpy.ops.sdf.import_scene(filepath=str(tmp_path / "missing.json"))
    assert not [t for t in bpy.data.node_groups]


def test_import_keeps_what_it_can_and_warns(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import convert
    path = tmp_path / "odd.json"
    path.write_text(json.dumps({"format": "sdf-scene", "version": 1, "nodes": {
        "a": {"type": "sphere", "params": {"radius": -2, "wobble": 3}},
        "b": {"type": "teapot"},
        "u": {"type": "union", "inputs": {"a": "a", "b": "b"}}}, "output": "u"}))
    assert bpy.ops.sdf.import_scene(filepath=str(path)) == {"FINISHED"}
    tree = bpy.data.node_groups["odd"]
    graph, _ = convert.tree_to_graph(tree)
    # The out-of-range radius is kept (and shown as a problem), not clamped away.
    assert graph.nodes["a"].params == {"radius": -2.0}
    assert tree.nodes["a"].diag_message == "radius must be at least 0, found -2"
    assert tree.nodes["u"].diag_message == "input b is not connected"
    assert sorted(graph.nodes) == ["a", "u"]


def test_export_without_a_tree_reports(scene, tmp_path):
    with pytest.raises(RuntimeError, match="No SDF tree to export"):
        bpy.ops.sdf.export_scene(filepath=str(tmp_path / "x.json"))


@pytest.mark.parametrize("seed", range(6))
def test_graph_to_tree_to_graph_round_trips_random_graphs(scene, seed):
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes import Graph
    source = random_graph(random.Random(seed), size=14).to_dict()
    for i, n in enumerate(source["nodes"].values()):
        if i % 3 == 0:
            n["label"] = f"label {i}"
    graph = Graph.from_dict(source)
    tree, messages = convert.graph_to_tree(graph, name=f"R{seed}")
    assert messages == []
    again, _ = convert.tree_to_graph(tree)
    assert again.to_dict() == without_defaults(source)
    assert again.validate() == []


def test_every_node_type_and_param_round_trips(scene):
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes import CATALOG, Graph
    from scenes import random_params
    rng = random.Random(7)
    g = {"format": "sdf-scene", "version": 1, "nodes": {}, "output": None}
    for t in CATALOG.values():
        params = random_params(rng, t)
        node = {"type": t.name}
        if params:
            node["params"] = params
        g["nodes"][t.name] = node
    graph = Graph.from_dict(g)
    tree, messages = convert.graph_to_tree(graph, name="All")
    again, _ = convert.tree_to_graph(tree)
    assert again.to_dict()["nodes"] == without_defaults(g)["nodes"]


def test_import_lays_nodes_out_left_to_right_by_depth(scene):
    from sdf_raymarch.addon import ids
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes import Graph
    g = Graph()
    g.add("ball", "sphere")
    g.add("box", "box")
    g.add("moved", "translate", shape="ball")
    g.output = g.add("u", "union", a="moved", b="box")
    tree, _ = convert.graph_to_tree(g, name="Laid")
    x = {n.name: n.location.x for n in tree.nodes}
    out = next(n for n in tree.nodes if n.bl_idname == ids.OUTPUT)
    assert x["ball"] < x["moved"] < x["u"] < out.location.x
    assert x["box"] == x["moved"]  # both feed the union directly
    ys = [n.location.y for n in tree.nodes if n.location.x == x["box"]]
    assert len(set(ys)) == len(ys)  # stacked, not on top of each other

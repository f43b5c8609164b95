"""Nothing lost, nothing injected: files from earlier versions open, the preview and export
operators behave, and the project never evaluates what it reads."""
import os
import re

import pytest

from conftest import ROOT

FIXTURES = os.path.join(ROOT, "tests", "fixtures")


def test_no_eval_exec_or_pickle_in_the_project():
    pattern = re.compile(r"\b(eval|exec)\s*\(|\bpickle\b|\bmarshal\b|__import__\s*\(")
    offenders = []
    for folder in ("sdf_nodes", "glsl", "addon"):
        for dirpath, _, files in os.walk(os.path.join(ROOT, folder)):
            for f in files:
                if f.endswith(".py"):
                    path = os.path.join(dirpath, f)
                    with open(path, encoding="utf-8") as fh:
                        for n, line in enumerate(fh, 1):
                            code = line.split("#")[0]
                            if pattern.search(code):
                                offenders.append(f"{os.path.relpath(path, ROOT)}:{n}: {line.strip()}")
    assert offenders == []


def test_manifest_says_what_the_extension_touches():
    import tomllib
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    perms = manifest["permissions"]
    assert set(perms) == {"files"}  # no network, no clipboard beyond Blender's own API
    assert "scene" in perms["files"].lower() and len(perms["files"]) <= 64


def test_scene_file_of_format_version_one_keeps_loading():
    from sdf_nodes import Graph
    from sdf_nodes.evaluate import Evaluator
    g = Graph.load(os.path.join(FIXTURES, "scene-v1.json"))
    assert g.validate() == []
    assert Evaluator(g).distance((0.0, 0.0, 100.0)) > 50


bpy = pytest.importorskip("bpy")

from blender_env import pkg, scene  # noqa: E402,F401


@pytest.mark.blender
def test_blend_file_from_add_on_0_1_0_opens_with_its_tree(pkg):
    bpy.ops.wm.open_mainfile(filepath=os.path.join(FIXTURES, "addon-0.1.0.blend"))
    # Saved by the oldest supported Blender (tools/make_fixtures.py), so every version reads it.
    assert tuple(bpy.data.version[:2]) == (4, 2)
    from sdf_raymarch.addon import api, sdf_objects
    from sdf_raymarch.sdf_nodes import Graph
    scene = bpy.context.scene
    # its scene-level tree is carried by an SDF object now (tests/test_addon_sdf_objects.py)
    trees = [o.sdf_raymarch.tree for o in sdf_objects.sdf_objects(scene)]
    assert scene.sdf_raymarch.tree is None and len(trees) == 1
    tree = trees[0]
    assert tree is not None and tree.name == "Fixture v0.1.0"
    assert scene.sdf_raymarch.max_steps == 321
    graph, _ = api.scene_graph(scene)
    assert graph.validate() == []
    ref = Graph.load(os.path.join(FIXTURES, "scene-v1.json"))
    assert {n: v.type for n, v in graph.nodes.items()} == {n: v.type for n, v in ref.nodes.items()}


@pytest.mark.blender
def test_preview_this_node_shows_that_node(scene):
    from sdf_raymarch.addon.operators import demo_scene
    from sdf_raymarch.addon.render import engine
    tree, _ = demo_scene.add_demo(scene, "seed_subtraction")
    whole = engine.frame_graph(scene, preview=True)
    ball = next(n for n in tree.nodes if getattr(n, "sdf_type", "") == "sphere")
    tree.sdf_preview_node = ball.name
    part = engine.frame_graph(scene, preview=True)
    assert part.output != whole.output and part.nodes[part.output].type == "sphere"
    assert engine.frame_graph(scene).output == whole.output  # F12 renders the whole tree
    tree.sdf_preview_node = "a node that was deleted"
    assert engine.frame_graph(scene, preview=True).output == whole.output


@pytest.mark.blender
@pytest.mark.parametrize("fmt, marker", [("shadertoy", "void mainImage"), ("snippet", "float map(vec3"),
                                         ("webgl", "#version 300 es"), ("html", "<canvas")])
def test_export_glsl_operator_writes_each_format(scene, tmp_path, fmt, marker):
    from sdf_raymarch.addon.operators import demo_scene
    demo_scene.add_demo(scene, "seed_union")
    path = tmp_path / f"out.{fmt}"
    assert bpy.ops.sdf.export_glsl(filepath=str(path), format=fmt) == {"FINISHED"}
    written = [p for p in tmp_path.iterdir() if p.name.startswith("out.")]
    assert len(written) == 1 and marker in written[0].read_text()


@pytest.mark.blender
def test_copy_glsl_puts_the_shader_on_the_clipboard(scene):
    from sdf_raymarch.addon.operators import demo_scene
    demo_scene.add_demo(scene, "seed_union")
    assert bpy.ops.sdf.copy_glsl(format="shadertoy") == {"FINISHED"}
    # the background build's clipboard may be a no-op: the operator must not fail either way
    text = bpy.context.window_manager.clipboard
    assert text == "" or "mainImage" in text


@pytest.mark.blender
def test_export_without_a_tree_reports_one_line(scene, tmp_path):
    with pytest.raises(RuntimeError) as e:
        bpy.ops.sdf.export_glsl(filepath=str(tmp_path / "x.glsl"), format="snippet")
    assert "no SDF tree" in str(e.value)


@pytest.mark.blender
def test_every_demo_can_be_added(scene):
    from sdf_raymarch.addon import api
    from sdf_raymarch.sdf_nodes import demos
    for d in demos.DEMOS:
        assert bpy.ops.sdf.add_demo_scene(demo=d.name) == {"FINISHED"}
        graph, _ = api.scene_graph(bpy.context.scene)
        assert graph.validate() == [], d.name
        assert bpy.context.scene.camera is not None

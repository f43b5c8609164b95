"""Rebuild tests/fixtures/addon-0.1.0.blend: a file of add-on 0.1.0, saved by the oldest Blender
the manifest supports so that every supported version opens it (Blender reads older files, not
newer ones: 4.2 cannot open a file saved by 5.x at all, 4.5 loses its node settings).

    tools/versions.sh ensure 4.2
    .venv-versions/bpy-4.2/bin/python tools/make_fixtures.py

Its content: the tree of tests/fixtures/scene-v1.json named "Fixture v0.1.0" as the scene's tree,
its camera, the default sun, max steps 321 (what tests/test_addon_reliability.py checks).
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
FIXTURES = os.path.join(ROOT, "tests", "fixtures")
OLDEST = (4, 2)  # blender_version_min in blender_manifest.toml


def main():
    import bpy
    if tuple(bpy.app.version[:2]) != OLDEST:
        print(f"error: run this with bpy {OLDEST[0]}.{OLDEST[1]} (tools/versions.sh ensure "
              f"{OLDEST[0]}.{OLDEST[1]}), not {bpy.app.version_string}", file=sys.stderr)
        return 1
    import blender_env
    blender_env.registered()
    scene = blender_env.fresh_file()
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.addon.operators import demo_scene
    from sdf_raymarch.addon.render import engine
    from sdf_raymarch.sdf_nodes import Graph
    graph = Graph.load(os.path.join(FIXTURES, "scene-v1.json"))
    tree, messages = convert.graph_to_tree(graph, name="Fixture v0.1.0")
    assert not messages, messages
    scene.sdf_raymarch.tree = tree
    scene.render.engine = engine.ENGINE_ID
    scene.sdf_raymarch.max_steps = 321
    demo_scene.set_camera(scene, graph.sections["camera"], 1920, 1080, graph.focus_bounds())
    scene.world = bpy.data.worlds.new("World")
    scene.world.use_nodes = True  # the sky as a Background node, as Blender's default world has it
    demo_scene.set_light(scene, {})
    path = os.path.join(FIXTURES, "addon-0.1.0.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, check_existing=False, compress=True)
    print(f"wrote {os.path.relpath(path)} with Blender {bpy.app.version_string}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

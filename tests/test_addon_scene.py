"""Scene settings (scene.sdf_raymarch) and the render / camera sections read from a scene."""
import math
from types import SimpleNamespace

import pytest

bpy = pytest.importorskip("bpy")

from blender_env import add, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender


def sun(scene, name, rotation=(0.0, 0.0, 0.0), color=(1.0, 1.0, 1.0), energy=3.0):
    data = bpy.data.lights.new(name, "SUN")
    data.color = color
    data.energy = energy
    obj = bpy.data.objects.new(name, data)
    obj.rotation_euler = rotation
    scene.collection.objects.link(obj)
    return obj


def test_settings_are_generated_from_render_params(scene):
    from sdf_raymarch.addon import scene_settings
    from sdf_raymarch.addon.node_tree import properties
    from sdf_raymarch.sdf_nodes.settings import RENDER_PARAMS
    s = scene.sdf_raymarch
    rna = s.bl_rna.properties
    for p in RENDER_PARAMS:
        if p.name in scene_settings.FROM_BLENDER:
            assert p.name not in rna
            continue
        assert properties.read(s, p, attr=p.name) == properties.plain(p, p.default), p.name
        if p.kind == "enum":
            assert [e.identifier for e in rna[p.name].enum_items] == list(p.choices)
    assert rna["tree"].fixed_type.identifier == "NodeTree"


def test_render_section_defaults_and_resolution(scene):
    from sdf_raymarch.addon import scene_settings
    from sdf_raymarch.sdf_nodes import settings
    from sdf_raymarch.sdf_nodes.settings import RENDER_PARAMS
    scene.world = None
    scene.render.resolution_x, scene.render.resolution_y = 800, 600
    scene.render.resolution_percentage = 50
    section = scene_settings.render_section(scene)
    assert list(section) == [p.name for p in RENDER_PARAMS]
    expected = {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.resolve("render", {}).items()}
    expected["resolution"] = [400, 300, 0]
    from sdf_raymarch.addon.node_tree.properties import plain
    expected = {p.name: plain(p, expected[p.name]) for p in RENDER_PARAMS}
    assert section == expected
    assert settings.messages("render", section) == []


def test_sun_lamp_gives_direction_colour_and_strength(scene):
    from sdf_raymarch.addon import scene_settings
    scene.world = None
    sun(scene, "B_Sun", rotation=(math.pi / 4, 0.0, 0.0), color=(1.0, 0.5, 0.25), energy=4.0)
    sun(scene, "C_Sun", rotation=(0.0, 0.0, 0.0), energy=9.0)
    hidden = sun(scene, "A_Hidden", energy=7.0)
    hidden.hide_render = True
    point = bpy.data.objects.new("A_Point", bpy.data.lights.new("A_Point", "POINT"))
    scene.collection.objects.link(point)
    bpy.context.view_layer.update()
    section = scene_settings.render_section(scene)
    # A sun shines along its -Z: tilted 45° about X, the sun lies toward +Z turned likewise.
    assert section["sun_direction"] == pytest.approx([0.0, -math.sqrt(0.5), math.sqrt(0.5)], abs=1e-6)
    assert section["sun_color"] == [1.0, 0.5, 0.25]
    assert section["sun_strength"] == 4.0
    scene.sdf_raymarch.use_scene_lighting = False
    scene.sdf_raymarch.sun_strength = 1.5
    section = scene_settings.render_section(scene)
    assert section["sun_strength"] == 1.5 and section["sun_direction"] == [0.4, -0.3, 0.85]


def test_world_gives_the_sky_light(scene):
    from sdf_raymarch.addon import scene_settings
    world = bpy.data.worlds.new("Sky")
    scene.world = world
    world.color = (0.1, 0.2, 0.3)
    nt = world.node_tree
    if nt is None:  # Blender 4.x: worlds start without nodes
        world.use_nodes = True
        nt = world.node_tree
    bg = next(n for n in nt.nodes if n.type == "BACKGROUND")
    bg.inputs["Color"].default_value = (0.4, 0.5, 0.6, 1.0)
    bg.inputs["Strength"].default_value = 2.0
    section = scene_settings.render_section(scene)
    assert section["sky_color"] == [0.4, 0.5, 0.6] and section["sky_strength"] == 2.0
    # Without a Background node (or without nodes at all, in Blender 4.x), the world colour.
    world2 = bpy.data.worlds.new("Plain")
    if world2.node_tree is not None:
        world2.node_tree.nodes.clear()
    world2.color = (0.7, 0.6, 0.5)
    scene.world = world2
    section = scene_settings.render_section(scene)
    assert section["sky_color"] == [0.7, 0.6, 0.5] and section["sky_strength"] == 1.0


def test_camera_section(scene):
    from sdf_raymarch.addon import scene_settings
    from sdf_raymarch.sdf_nodes import settings
    from sdf_raymarch.sdf_nodes.settings import CAMERA_PARAMS
    assert scene_settings.camera_section(scene) == {}
    data = bpy.data.cameras.new("Cam")
    data.lens = 35.0
    data.sensor_width = 32.0
    data.sensor_fit = "HORIZONTAL"
    data.shift_x = 0.1
    data.clip_end = 500.0
    cam = bpy.data.objects.new("Cam", data)
    cam.location = (6.0, -6.0, 4.0)
    cam.rotation_euler = (1.1, 0.0, 0.785)
    scene.collection.objects.link(cam)
    scene.camera = cam
    bpy.context.view_layer.update()
    section = scene_settings.camera_section(scene)
    assert list(section) == [p.name for p in CAMERA_PARAMS if p.name != "look_at"]
    assert section["type"] == "perspective"
    assert section["location"] == [6.0, -6.0, 4.0]
    assert section["rotation"] == pytest.approx([1.1, 0.0, 0.785], abs=1e-6)
    assert (section["lens"], section["sensor_width"], section["sensor_fit"]) == (35.0, 32.0, "HORIZONTAL")
    assert (section["shift_x"], section["clip_end"]) == (0.1, 500.0)
    assert settings.messages("camera", section) == []
    data.type = "ORTHO"
    data.ortho_scale = 12.0
    section = scene_settings.camera_section(scene, cam)
    assert section["type"] == "orthographic" and section["ortho_scale"] == 12.0


def test_scene_graph_carries_the_sections(scene):
    from sdf_raymarch.addon import api
    graph, _ = api.scene_graph(scene)
    assert graph.validate()[0].message == api.NO_TREE
    tree = new_tree()
    output(tree, add(tree, "sphere", "Ball"))
    scene.sdf_raymarch.tree = tree
    graph, node_map = api.scene_graph(scene)
    assert graph.validate() == []
    assert graph.sections["render"]["max_steps"] == 256 and "camera" not in graph.sections
    assert node_map["Ball"] == tree.nodes["Ball"]


def test_render_panel_poll(scene):
    from sdf_raymarch.addon import ids, panels
    poll = panels.SDF_PT_render_settings.poll
    assert not poll(SimpleNamespace(engine="CYCLES", scene=scene))
    assert poll(SimpleNamespace(engine=ids.ENGINE, scene=scene))
    scene.sdf_raymarch.tree = new_tree()
    assert poll(SimpleNamespace(engine="CYCLES", scene=scene))


def test_apply_render_section(scene):
    from sdf_raymarch.addon import scene_settings
    msgs = scene_settings.apply_render_section(scene, {"max_steps": 64, "shadows": "off", "resolution": [320, 200, 0],
                                                       "bogus": 1, "view": "sideways"})
    s = scene.sdf_raymarch
    assert (s.max_steps, s.shadows) == (64, "off")
    assert (scene.render.resolution_x, scene.render.resolution_y) == (320, 200)
    assert msgs == ["render: unknown setting 'bogus', left out",
                    "render: view must be one of beauty, steps, depth, normal, ao; found 'sideways'"]

"""Add Demo Scene: a demo (sdf_nodes/demos.py) as a Blender scene — its node tree carried by a
new SDF object at the origin (addon/sdf_objects.py), its camera as the scene camera, its sun and sky as a sun lamp and the world colour,
its render settings in the SDF Raymarch panel. `make demo` builds the city this way."""
import bpy
from mathutils import Matrix, Vector

from ...glsl.render import camera as camera_mod
from ...sdf_nodes import SceneError, demos, settings
from .. import ids, scene_settings, sdf_objects
from ..registration import registration
from ..node_tree import convert, tree_ops

SUN_NAME = "SDF Sun"
DEMO_COLLAPSE_ROWS = 16  # a box (14 rows) stays open, a building (over 30) collapses
CAMERA_NAME = "SDF Camera"


def _demo_items(self, context):
    return [(d.name, d.title, d.path) for d in demos.DEMOS]


def _object(name, data, collection):
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != ("CAMERA" if isinstance(data, bpy.types.Camera) else "LIGHT"):
        obj = bpy.data.objects.new(name, data)
        collection.objects.link(obj)
    else:
        obj.data = data
    return obj


def set_camera(scene, section, width, height, bounds):
    """The scene camera from a scene file's `camera` section (or one framing `bounds`)."""
    data = bpy.data.cameras.new(CAMERA_NAME)
    obj = _object(CAMERA_NAME, data, scene.collection)
    if section is None:
        cam = camera_mod.framing(bounds, width, height)
        obj.matrix_world = Matrix(camera_mod.invert(cam.view))
        data.lens = camera_mod.settings.resolve("camera", {})["lens"]
        data.clip_start, data.clip_end = 0.01, 1000.0
    else:
        c = settings.resolve("camera", section)
        if "rotation" in section:
            euler = c["rotation"]
            obj.rotation_mode = "XYZ"
            obj.rotation_euler = euler
            obj.location = c["location"]
        else:
            r = camera_mod.look_at_rotation(c["location"], c["look_at"])
            m = camera_mod.world_matrix(c["location"], r)
            obj.matrix_world = Matrix(m)
        data.type = {"orthographic": "ORTHO", "panoramic": "PANO"}.get(c["type"], "PERSP")
        data.panorama_type = c["panorama_type"]
        data.fisheye_fov, data.fisheye_lens = c["fisheye_fov"], c["fisheye_lens"]
        data.latitude_min, data.latitude_max = c["latitude_min"], c["latitude_max"]
        data.longitude_min, data.longitude_max = c["longitude_min"], c["longitude_max"]
        d = data.dof
        d.use_dof, d.focus_distance, d.aperture_fstop = c["use_dof"], c["focus_distance"], c["aperture_fstop"]
        d.aperture_blades, d.aperture_rotation, d.aperture_ratio = (c["aperture_blades"], c["aperture_rotation"],
                                                                    c["aperture_ratio"])
        data.lens = c["lens"]
        data.sensor_width, data.sensor_height = c["sensor_width"], c["sensor_height"]
        data.sensor_fit = c["sensor_fit"]
        data.shift_x, data.shift_y = c["shift_x"], c["shift_y"]
        data.clip_start, data.clip_end = c["clip_start"], c["clip_end"]
        data.ortho_scale = c["ortho_scale"]
    scene.camera = obj
    return obj


def set_light(scene, render):
    """A sun lamp and the world colour carrying the render section's sun and sky."""
    r = settings.resolve("render", render)
    data = bpy.data.lights.new(SUN_NAME, "SUN")
    data.energy = r["sun_strength"]
    data.color = r["sun_color"]
    obj = _object(SUN_NAME, data, scene.collection)
    direction = Vector(r["sun_direction"])
    if direction.length > 0:
        # A sun shines along its local -Z: its +Z points toward the sun.
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = Vector((0.0, 0.0, 1.0)).rotation_difference(direction.normalized())
    obj.location = (0.0, 0.0, 10.0)
    world = scene.world or bpy.data.worlds.new("SDF World")
    scene.world = world
    world.color = [c * r["sky_strength"] for c in r["sky_color"]]
    if world.node_tree is not None:
        bg = next((n for n in world.node_tree.nodes if n.type == "BACKGROUND"), None)
        if bg is not None:
            bg.inputs["Color"].default_value = (*r["sky_color"], 1.0)
            bg.inputs["Strength"].default_value = r["sky_strength"]
    return obj


def add_demo(scene, name):
    """Build demo `name` into `scene`; returns (tree, messages)."""
    graph = demos.load(name).with_absolute_paths()  # the demo's images, wherever Blender runs
    graph.check()
    # Demos collapse their biggest nodes so the whole tree
    # reads at a glance when it opens; the values are in the sidebar's Node tab.
    tree, messages = convert.graph_to_tree(graph, name=demos.by_name(name).title, collapse_rows=DEMO_COLLAPSE_ROWS)
    render = graph.sections.get("render") or {}
    messages += scene_settings.apply_render_section(scene, render)
    obj = sdf_objects.new_sdf_object(scene, tree, name=tree.name)
    _make_active(scene, obj)
    scene.render.engine = ids.ENGINE
    res = settings.resolve("render", render)["resolution"]
    set_camera(scene, graph.sections.get("camera"), int(res[0]), int(res[1]), graph.focus_bounds())
    set_light(scene, render)
    return tree, messages


def _make_active(scene, obj):
    """The new object selected and active in the window's view layer (when it is this scene's)."""
    view_layer = getattr(bpy.context, "view_layer", None)
    if view_layer is None or view_layer not in scene.view_layers[:]:
        return
    for o in view_layer.objects.selected:
        o.select_set(False, view_layer=view_layer)
    obj.select_set(True, view_layer=view_layer)
    view_layer.objects.active = obj


class SDF_OT_add_demo_scene(bpy.types.Operator):
    """Build one of the demo scenes: its node tree, camera, sun and render settings"""
    bl_idname = "sdf.add_demo_scene"
    bl_label = "Add Demo Scene"
    bl_options = {"REGISTER", "UNDO"}

    demo: bpy.props.EnumProperty(name="Demo", items=_demo_items)

    def execute(self, context):
        try:
            tree, messages = add_demo(context.scene, self.demo)
        except SceneError as e:
            self.report({"ERROR"}, f"SDF Raymarch: {e}")
            return {"CANCELLED"}
        for m in messages:
            self.report({"WARNING"}, m)
        space = context.space_data
        if space is not None and getattr(space, "type", None) == "NODE_EDITOR":
            space.node_tree = tree
        tree_ops.show_tree(context, tree)
        self.report({"INFO"}, f"SDF Raymarch: added {tree.name}")
        return {"FINISHED"}


class SDF_MT_demo_scenes(bpy.types.Menu):
    bl_idname = "SDF_MT_demo_scenes"
    bl_label = "SDF Demo Scenes"

    def draw(self, context):
        for d in demos.DEMOS:
            self.layout.operator(SDF_OT_add_demo_scene.bl_idname, text=d.title).demo = d.name


def draw_menu(self, context):
    space = context.space_data
    if getattr(space, "type", None) == "NODE_EDITOR" and getattr(space, "tree_type", None) != ids.TREE:
        return  # only SDF trees' Add menus offer SDF demos
    self.layout.menu(SDF_MT_demo_scenes.bl_idname, icon="MESH_UVSPHERE")


CLASSES = (SDF_OT_add_demo_scene, SDF_MT_demo_scenes)
register, unregister = registration(CLASSES, menus=[("VIEW3D_MT_add", draw_menu), ("NODE_MT_add", draw_menu)])

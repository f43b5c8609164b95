"""Scene properties (`scene.sdf_raymarch`) and the scene file's `render` and `camera` sections.

The settings class is generated from sdf_nodes.settings.RENDER_PARAMS, like the node classes from
the catalogue, so a new render setting appears in the panel and in render_section by itself.
render_section and camera_section read a Blender scene into the dicts a Graph carries in
graph.sections["render"] / ["camera"] (same keys as RENDER_PARAMS / CAMERA_PARAMS).
"""
import warnings

import bpy
from mathutils import Vector

from ..glsl.render import progressive
from ..sdf_nodes.settings import CAMERA_PARAMS, RENDER_PARAMS
from . import ids
from .node_tree import properties
from .node_tree.properties import f32

# RENDER_PARAMS that Blender already holds: they are read from there, not duplicated as settings.
FROM_BLENDER = {"resolution": "Output Properties > Format",
                "transparent": "Render Properties > Film > Transparent (scene.render.film_transparent)"}
# RENDER_PARAMS that come from the scene's sun lamp and world while use_scene_lighting is on.
SUN_PARAMS = ("sun_direction", "sun_color", "sun_strength")
SKY_PARAMS = ("sky_color", "sky_strength")
SETTINGS_CLASS_NAME = "SdfRaymarchSettings"


def _tree_poll(self, tree):
    return tree.bl_idname == ids.TREE


def make_settings_class():
    ann = {
        "tree": bpy.props.PointerProperty(
            name="SDF Tree", type=bpy.types.NodeTree, poll=_tree_poll,
            description="The SDF Scene node tree this scene renders"),
        "use_scene_lighting": bpy.props.BoolProperty(
            name="Light from Scene", default=True,
            description="Take the sun from the first visible sun lamp and the sky light from the "
                        "world; the values below are used where the scene has none"),
    }
    for p in RENDER_PARAMS:
        if p.name in FROM_BLENDER:
            continue
        assert p.name not in ann and p.name not in ("name", "rna_type"), p.name
        ann[p.name] = properties.make_property(p)
    ann.update(viewport_properties())
    return type(SETTINGS_CLASS_NAME, (bpy.types.PropertyGroup,),
                {"__annotations__": ann, "__module__": __name__,
                 "__doc__": "SDF Raymarch settings of a scene"})


VIEWPORT_SETTINGS = ("viewport_budget", "viewport_samples", "viewport_lowest", "viewport_pause")


def viewport_properties():
    """How the live viewport renders (addon/render/viewport.py). Not part of the scene file's
    render section: they say how fast to show the picture, not what the picture is."""
    return {
        "viewport_budget": bpy.props.IntProperty(
            name="Time Budget (ms)", default=100, min=10, max=5000, soft_max=1000,
            description="Milliseconds the first picture after a change may take: the viewport "
                        "starts at the resolution that fits, then refines"),
        "viewport_samples": bpy.props.IntProperty(
            name="Viewport Samples", default=4, min=1, max=64,
            description="Anti-aliasing samples the viewport refines to at rest (F12 uses Samples)"),
        # Items in STRIDES' order, finest first: a file stores the item's index, so a coarser
        # one is only ever added at the end.
        "viewport_lowest": bpy.props.EnumProperty(
            name="Lowest Resolution", default=str(progressive.LOWEST),
            items=[(str(n), f"1/{n}", "Always full resolution" if n == 1 else f"Down to 1/{n} of the resolution")
                   for n in progressive.STRIDES],
            description="The coarsest picture the viewport shows first when a scene is slow"),
        "viewport_pause": bpy.props.BoolProperty(
            name="Pause", default=False,
            description="Stop rendering in the viewport and keep the last picture"),
    }


def settings_params():
    return [p for p in RENDER_PARAMS if p.name not in FROM_BLENDER]


# --- render section -----------------------------------------------------------------------------

def _visible(obj, view_layer):
    try:
        return obj.visible_get(view_layer=view_layer) if view_layer is not None else obj.visible_get()
    except (RuntimeError, TypeError, ReferenceError):
        return True  # an evaluated scene in a render: hide_render already decided


def find_sun(scene, view_layer=None):
    """The first (by name) visible sun lamp of the scene, or None."""
    suns = [o for o in scene.objects
            if o.type == "LIGHT" and o.data.type == "SUN" and not o.hide_render and _visible(o, view_layer)]
    return min(suns, key=lambda o: o.name) if suns else None


def sun_direction(obj):
    """Unit vector toward the sun. A sun lamp shines along its local -Z, so the sun itself lies
    along +Z of its world matrix; None when that axis is degenerate."""
    v = obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
    if v.length < 1e-12:
        return None
    return [f32(x) for x in v.normalized()]


def _uses_nodes(world):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # World.use_nodes goes in Blender 6
        return getattr(world, "use_nodes", True)


def world_light(world):
    """(colour, strength) of the world as sky light, or None without a world. With nodes, the
    Background node feeding the active World Output (its unlinked Color and Strength values);
    without, world.color at strength 1."""
    if world is None:
        return None
    nt = world.node_tree
    if nt is not None and _uses_nodes(world):
        bg = None
        outs = [n for n in nt.nodes if n.type == "OUTPUT_WORLD"]
        out = next((n for n in outs if n.is_active_output), outs[0] if outs else None)
        if out is not None:
            links = out.inputs["Surface"].links
            if links and links[0].from_node.type == "BACKGROUND":
                bg = links[0].from_node
        if bg is None:
            bg = next((n for n in nt.nodes if n.type == "BACKGROUND"), None)
        if bg is not None:
            color = bg.inputs["Color"].default_value
            return [f32(c) for c in color[:3]], f32(bg.inputs["Strength"].default_value)
    return [f32(c) for c in world.color[:3]], 1.0


def render_section(scene, view_layer=None):
    """The `render` section dict for `scene` (keys and order of RENDER_PARAMS)."""
    s = scene.sdf_raymarch
    out = {}
    for p in RENDER_PARAMS:
        if p.name == "resolution":
            r = scene.render
            pct = r.resolution_percentage / 100.0
            out[p.name] = [max(1, int(r.resolution_x * pct)), max(1, int(r.resolution_y * pct)), 0]
        elif p.name == "transparent":
            out[p.name] = bool(scene.render.film_transparent)
        else:
            out[p.name] = properties.read(s, p, attr=p.name)
    if s.use_scene_lighting:
        sun = find_sun(scene, view_layer)
        direction = sun_direction(sun) if sun is not None else None
        if direction is not None:
            out["sun_direction"] = direction
            out["sun_color"] = [f32(c) for c in sun.data.color]
            out["sun_strength"] = f32(sun.data.energy)
        sky = world_light(scene.world)
        if sky is not None:
            out["sky_color"], out["sky_strength"] = sky
    return out


def apply_render_section(scene, section):
    """Set the scene settings from a file's `render` section; returns messages about what was
    not taken (an unknown key, a value the setting cannot hold, a setting Blender holds)."""
    s = scene.sdf_raymarch
    known = {p.name: p for p in RENDER_PARAMS}
    messages = []
    for k, v in (section or {}).items():
        p = known.get(k)
        if p is None:
            messages.append(f"render: unknown setting {k!r}, left out")
        elif k == "resolution":
            try:
                scene.render.resolution_x, scene.render.resolution_y = int(v[0]), int(v[1])
                scene.render.resolution_percentage = 100
            except (TypeError, ValueError, IndexError):
                messages.append(f"render: resolution {v!r} left out")
        elif k == "transparent":
            if isinstance(v, bool):
                scene.render.film_transparent = v
            else:
                messages.append(f"render: transparent {v!r} left out (true or false)")
        else:
            try:
                properties.write(s, p, v, attr=k)
            except ValueError as e:
                messages.append(f"render: {k} {e}")
    return messages


# --- camera section -----------------------------------------------------------------------------

def focus_distance(camera_obj):
    """The Depth of Field panel's distance, or its focus object's (a bone's, with a subtarget)
    distance along the camera's view axis, as Cycles' blender_camera_focal_distance measures it."""
    dof = camera_obj.data.dof
    target = dof.focus_object
    if target is None:
        return dof.focus_distance
    m = target.matrix_world
    if target.pose is not None and dof.focus_subtarget:
        bone = target.pose.bones.get(dof.focus_subtarget)
        if bone is not None:
            m = m @ bone.matrix
    world = camera_obj.matrix_world.normalized()
    return abs(world.col[2].xyz.dot(world.translation - m.translation))


CAMERA_TYPES = {"PERSP": "perspective", "ORTHO": "orthographic", "PANO": "panoramic"}


def camera_section(scene, camera_obj=None):
    """The `camera` section dict for `camera_obj` (default: the scene camera), keys of
    CAMERA_PARAMS except look_at (the rotation is given). {} when there is no camera. A camera
    the renderer cannot draw (a custom camera, a panorama type it lacks) keeps Blender's name
    for it, which validating the file reports."""
    cam = camera_obj if camera_obj is not None else scene.camera
    if cam is None or cam.type != "CAMERA":
        return {}
    data = cam.data
    loc, rot, _ = cam.matrix_world.decompose()
    dof = data.dof
    values = {
        "type": CAMERA_TYPES.get(data.type, data.type),
        "location": [f32(x) for x in loc],
        "rotation": [f32(x) for x in rot.to_euler("XYZ")],
        "lens": f32(data.lens),
        "sensor_width": f32(data.sensor_width),
        "sensor_height": f32(data.sensor_height),
        "sensor_fit": data.sensor_fit,
        "shift_x": f32(data.shift_x),
        "shift_y": f32(data.shift_y),
        "clip_start": f32(data.clip_start),
        "clip_end": f32(data.clip_end),
        "ortho_scale": f32(data.ortho_scale),
        "panorama_type": data.panorama_type,
        "fisheye_fov": f32(data.fisheye_fov),
        "fisheye_lens": f32(data.fisheye_lens),
        "latitude_min": f32(data.latitude_min),
        "latitude_max": f32(data.latitude_max),
        "longitude_min": f32(data.longitude_min),
        "longitude_max": f32(data.longitude_max),
        "use_dof": bool(dof.use_dof),
        "focus_distance": f32(focus_distance(cam)),
        "aperture_fstop": f32(dof.aperture_fstop),
        "aperture_blades": int(dof.aperture_blades),
        "aperture_rotation": f32(dof.aperture_rotation),
        "aperture_ratio": f32(dof.aperture_ratio),
    }
    return {p.name: values[p.name] for p in CAMERA_PARAMS if p.name in values}

_settings_class = None


def register():
    global _settings_class
    _settings_class = make_settings_class()
    bpy.utils.register_class(_settings_class)
    bpy.types.Scene.sdf_raymarch = bpy.props.PointerProperty(type=_settings_class)


def unregister():
    global _settings_class
    if hasattr(bpy.types.Scene, "sdf_raymarch"):
        del bpy.types.Scene.sdf_raymarch
    if _settings_class is not None:
        bpy.utils.unregister_class(_settings_class)
        _settings_class = None

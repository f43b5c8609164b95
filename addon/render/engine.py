"""The "SDF Raymarch" render engine: F12, animations and `blender -b` batch renders through the
project's renderer, and (viewport.py) the live 3D viewport."""
import os
from array import array

import bpy

from ...glsl.render import camera as camera_mod
from ...glsl.render import renderer as renderer_mod
from ...sdf_nodes import SceneError
from .. import api, ids
from ..scene_settings import focus_distance
from . import gl_context, viewport


def rows(matrix):
    return tuple(tuple(float(matrix[r][c]) for c in range(4)) for r in range(4))


def frame_graph(scene, depsgraph=None, preview=False):
    """The checked Graph a frame renders (api.render_graph). Raises SceneError with a readable
    message."""
    graph, _ = api.render_graph(scene, depsgraph, preview)
    return graph.check()


def blender_camera(depsgraph, camera_obj, width, height, pixel_aspect=(1.0, 1.0)):
    """The scene camera exactly as Blender projects it (sensor fit, shift, clipping, ortho,
    the render's pixel aspect, which frames the image as Blender's calc_matrix_camera does),
    its depth of field and panoramic projections as Cycles renders them. Raises SceneError for
    a camera the renderer cannot draw, rather than drawing another one."""
    data = camera_obj.data
    # The object's scale is not the camera's: Blender's renderers normalise the matrix
    # (BKE_camera_multiview_model_matrix, Cycles' transform_clear_scale), so a camera scaled 2x
    # frames and measures depth as an unscaled one.
    world = camera_obj.matrix_world.normalized()
    view, location = rows(world.inverted()), tuple(world.translation)
    lens = None
    if data.dof.use_dof:
        d = data.dof
        lens = camera_mod.aperture(data.type == "ORTHO", data.lens, d.aperture_fstop, focus_distance(camera_obj),
                                   d.aperture_blades, d.aperture_rotation, d.aperture_ratio)
    if data.type == "PANO":
        try:
            pano = camera_mod.panorama(
                data.panorama_type, width, height, (data.clip_start, data.clip_end), data.fisheye_fov, data.fisheye_lens,
                (data.latitude_min, data.latitude_max), (data.longitude_min, data.longitude_max),
                (data.sensor_width, data.sensor_height), data.sensor_fit, (data.shift_x, data.shift_y), pixel_aspect)
        except ValueError as e:
            raise SceneError(f"camera '{camera_obj.name}': {e}") from None
        return camera_mod.Camera(view, camera_mod.IDENTITY, location, False, pano, lens)
    if data.type not in ("PERSP", "ORTHO"):
        raise SceneError(f"camera '{camera_obj.name}': camera type {data.type} is not supported "
                         "(perspective, orthographic and panoramic cameras are)")
    proj = camera_obj.calc_matrix_camera(depsgraph, x=width, y=height,
                                         scale_x=float(pixel_aspect[0]), scale_y=float(pixel_aspect[1]))
    return camera_mod.Camera(view, rows(proj), location, data.type == "ORTHO", None, lens)


def camera_notes(scene, camera_obj, settings):
    """What the render's report should say about the camera: settings drawn differently from
    Blender's own renderers, each one line."""
    notes = []
    if camera_obj.data.dof.use_dof and int(settings.get("samples", 1)) < 2:
        notes.append("depth of field takes one lens sample per pixel at 1 sample: the blur is noise; "
                     "raise Samples in the SDF Raymarch panel")
    if scene.render.use_multiview:
        notes.append("stereoscopy is not supported: every view is rendered from the camera itself")
    return notes


class SdfRenderEngine(bpy.types.RenderEngine):
    bl_idname = ids.ENGINE
    bl_label = "SDF Raymarch"
    bl_use_preview = False
    bl_use_shading_nodes_custom = False

    # --- viewport (viewport.py) -------------------------------------------------------------

    def _viewport_state(self):
        state = getattr(self, "_sdf_viewport", None)
        if state is None:
            state = self._sdf_viewport = viewport.ViewportState()
        return state

    def view_update(self, context, depsgraph):
        state = self._viewport_state()
        try:
            graph = frame_graph(depsgraph.scene, depsgraph, preview=True)
            settings = dict(graph.sections["render"], samples=1)
            key = graph.dumps()
            if key != state.graph_key:
                state.graph, state.settings, state.graph_key = graph, settings, key
            state.error = None
        except SceneError as e:
            state.error = f"SDF Raymarch: {e}"  # the last good frame stays on screen
        except Exception as e:  # never let an exception reach Blender's draw loop
            state.error = f"SDF Raymarch: {type(e).__name__}: {e}"
        if os.environ.get("SDF_RAYMARCH_DEBUG"):
            print(f"SDF Raymarch: view_update: {state.error or 'ok'}", flush=True)
        self.tag_redraw()  # show the new frame or the message

    def view_draw(self, context, depsgraph):
        try:
            viewport.draw(self._viewport_state(), self, context, depsgraph)
        except Exception as e:
            state = self._viewport_state()
            message = f"SDF Raymarch: viewport drawing failed: {type(e).__name__}: {e}"
            if state.draw_failure != message:  # once per distinct failure, not every redraw
                print(message, flush=True)
                state.draw_failure = message

    def __del__(self):
        # Blender frees the engine behind Python's back: touching the removed struct raises,
        # and an exception leaving __del__ can surface anywhere (even inside a compile).
        try:
            state = self.__dict__.get("_sdf_viewport")
        except BaseException:
            return
        if state is not None and state.worker is not None:
            try:
                state.worker.close()
            except BaseException:
                pass

    # --- final render ---------------------------------------------------------------------

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        if renderlayer is not None and renderlayer.use_pass_z:
            self.register_pass(scene, renderlayer, "Depth", 1, "Z", "VALUE")
        if renderlayer is not None and renderlayer.use_pass_normal:
            self.register_pass(scene, renderlayer, "Normal", 3, "XYZ", "VECTOR")

    def render(self, depsgraph):
        scene = depsgraph.scene
        scale = scene.render.resolution_percentage / 100.0
        width = max(1, int(scene.render.resolution_x * scale))
        height = max(1, int(scene.render.resolution_y * scale))
        result = self.begin_result(0, 0, width, height)
        try:
            image = self._render_image(depsgraph, scene, width, height)
            if image is not None:
                write_passes(result.layers[0].passes, image)
        finally:
            self.end_result(result)

    def _render_image(self, depsgraph, scene, width, height):
        try:
            graph = frame_graph(scene, depsgraph)
            if os.environ.get("SDF_RAYMARCH_DEBUG"):
                print(f"SDF Raymarch: frame {scene.frame_current}: {graph.dumps()}", flush=True)
            if scene.camera is None:
                raise SceneError("the scene has no camera")
            aspect = (scene.render.pixel_aspect_x, scene.render.pixel_aspect_y)
            cam = blender_camera(depsgraph, scene.camera, width, height, aspect)
            for note in camera_notes(scene, scene.camera, graph.sections["render"]):
                self.report({"WARNING"}, f"SDF Raymarch: {note}")
            r = gl_context.get_renderer()
            self.update_stats("", f"SDF Raymarch: rendering {width}x{height} on {r.device}")
            image = r.render(graph, width, height, camera=cam, settings=graph.sections["render"],
                             progress=lambda done, total: self.update_progress(done / total),
                             cancel=self.test_break)
        except (SceneError, renderer_mod.RenderError) as e:
            self.report({"ERROR"}, f"SDF Raymarch: {e}")
            return None
        for w in image.warnings:
            self.report({"WARNING"}, f"SDF Raymarch: {w}")
        return image


def write_passes(passes, image):
    n = image.width * image.height
    for p in passes:
        if p.name == "Combined":
            p.rect.foreach_set(image.color)
        elif p.name == "Depth":
            p.rect.foreach_set(image.normal_depth[3::4])
        elif p.name == "Normal":
            normal = array("f", bytes(12 * n))
            for c in range(3):
                normal[c::3] = image.normal_depth[c::4]
            p.rect.foreach_set(normal)


def compatible_panels():
    """Blender's own panels that make sense with this engine (output, format, dimensions…)."""
    keep = ("RENDER_PT_format", "RENDER_PT_frame_range", "RENDER_PT_output", "RENDER_PT_encoding",
            "RENDER_PT_post_processing", "RENDER_PT_stamp", "RENDER_PT_color_management",
            "DATA_PT_lens", "DATA_PT_camera", "DATA_PT_camera_display", "DATA_PT_light",
            "DATA_PT_EEVEE_light", "VIEWLAYER_PT_layer_passes", "WORLD_PT_context_world")
    return [getattr(bpy.types, name) for name in keep if hasattr(bpy.types, name)]


def register():
    bpy.utils.register_class(SdfRenderEngine)
    viewport.register()
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.add(ids.ENGINE)


def unregister():
    viewport.unregister()
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.discard(ids.ENGINE)
    bpy.utils.unregister_class(SdfRenderEngine)
    gl_context.release_all()

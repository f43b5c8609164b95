"""The scene's camera as the renderer draws it: exactly as Blender projects it for F12 and
`blender -b`, and for a viewport in camera view the same camera inside the view's camera frame
(its panorama and depth of field too, which a view matrix cannot hold)."""
from bpy_extras import view3d_utils

from ...glsl.render import camera as camera_mod
from ...sdf_nodes import SceneError
from ..scene_settings import focus_distance


def rows(matrix):
    return tuple(tuple(float(matrix[r][c]) for c in range(4)) for r in range(4))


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



def camera_frame(scene, camera_obj, region, rv3d):
    """Where the camera's image lies in a viewport in camera view: (x, y, width, height) in
    region pixels from the lower left, the rectangle Blender draws as the camera frame (its
    corners from Camera.view_frame projected through the view, so the view's zoom and pan in
    camera view are in it). None when a corner cannot be projected."""
    world = camera_obj.matrix_world.normalized()
    points = [view3d_utils.location_3d_to_region_2d(region, rv3d, world @ c)
              for c in camera_obj.data.view_frame(scene=scene)]
    if any(p is None for p in points):
        return None
    xs, ys = [p.x for p in points], [p.y for p in points]
    w, h = max(xs) - min(xs), max(ys) - min(ys)
    if w < 1e-3 or h < 1e-3:
        return None
    return (min(xs), min(ys), w, h)


def view_matrices_camera(rv3d):
    """The camera of a view's own matrices: what Blender's Solid and Material Preview modes draw
    meshes with, in camera view too (a panoramic camera drawn as a perspective one, no depth of
    field), so an SDF drawn among meshes lines up with them."""
    view = rv3d.view_matrix
    return camera_mod.Camera(rows(view), rows(rv3d.window_matrix), tuple(view.inverted().translation),
                             not rv3d.is_perspective)


def view_camera(depsgraph, region, rv3d):
    """The camera a viewport draws. Outside camera view: the view itself (its view and window
    matrices). In camera view the scene camera: still the view's matrices for a perspective or
    orthographic camera (they hold the camera frame's zoom and pan) with the camera's depth of
    field, and for a panoramic camera its projection mapped onto the camera frame, since a
    matrix cannot hold it. Raises SceneError for a camera the renderer cannot draw."""
    cam = view_matrices_camera(rv3d)
    scene = depsgraph.scene
    camera_obj = scene.camera
    if rv3d.view_perspective != "CAMERA" or camera_obj is None or camera_obj.type != "CAMERA":
        return cam
    frame = camera_frame(scene, camera_obj, region, rv3d)
    if frame is None:
        return cam
    # The frame on screen already has the render's shape (pixel aspect included), so its own
    # pixels are square. A panorama fits its sensor to the frame's exact shape; a projection's
    # matrix is the view's own, only its lens is wanted (calc_matrix_camera takes whole pixels).
    w, h = frame[2:]
    if camera_obj.data.type != "PANO":
        w, h = max(1, round(w)), max(1, round(h))
    scene_cam = blender_camera(depsgraph, camera_obj, w, h)
    if scene_cam.panorama is not None:
        scene_cam.panorama.frame = frame
        return scene_cam
    cam.aperture = scene_cam.aperture
    return cam

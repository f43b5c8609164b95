"""The SDF engine against Cycles, camera by camera, in bpy: the same shapes as SDF nodes and as
meshes made to match (an icosphere, a cube, a torus, a cube with a Boolean bite), rendered
through each engine with the same camera and compared on the Depth pass.

Cycles runs on the CPU with one sample, a pixel filter so narrow that the sample sits at the
pixel centre (where the SDF engine's first sample is), no bounces: each render takes tens of
milliseconds at these sizes. Coverage is where Depth is finite; masks must agree (IoU) outside
a one-pixel band around Cycles' silhouettes, and planar depth where both cover, which faceting
of the meshes (faces sag up to 5e-5 of a sphere's radius inside it) keeps to a few 1e-5 of
the distance."""
import math

import pytest

bpy = pytest.importorskip("bpy")
np = pytest.importorskip("numpy")
oiio = pytest.importorskip("OpenImageIO")

import blender_env  # noqa: E402
from blender_env import pkg  # noqa: E402,F401  (fixture)

pytestmark = [pytest.mark.blender, pytest.mark.gpu]

MISS = 1e9          # Depth at or beyond this: nothing was hit (Cycles writes 1e10, so do we)
IOU = 0.98
DEPTH_MEDIAN = 1e-4

# (SDF node type, node params) and the mesh built to match; all coordinates in metres.
SPHERE = dict(center=(0.0, 0.0, 0.8), radius=0.8)
BOX = dict(center=(-1.7, 0.6, 0.5), half_size=(0.5, 0.4, 0.5))
TORUS = dict(center=(1.6, 0.6, 0.3), major_radius=0.6, minor_radius=0.22)
BITE_BOX = dict(center=(0.2, 2.4, 0.6), half_size=(0.6, 0.6, 0.6))
BITE_BALL = dict(center=(0.2, 1.8, 1.0), radius=0.5)
TARGET = (0.0, 0.6, 0.5)


def _mesh_object(name):
    obj = bpy.context.active_object
    obj.name = name
    return obj


def build_scene():
    """Both versions of the shapes in a fresh file: the SDF tree as the scene's tree, the
    meshes as objects (which the SDF engine does not draw). Returns the scene."""
    scene = blender_env.fresh_file()
    tree = blender_env.new_tree()
    add = blender_env.add
    ball = add(tree, "sphere", "Ball", **SPHERE)
    box = add(tree, "box", "Box", **BOX)
    torus = add(tree, "torus", "Torus", **TORUS)
    bite_box = add(tree, "box", "BiteBox", **BITE_BOX)
    bite_ball = add(tree, "sphere", "BiteBall", **BITE_BALL)
    bite = add(tree, "subtraction", "Bite")
    blender_env.link(tree, bite_box, bite, "a")
    blender_env.link(tree, bite_ball, bite, "b")
    u = ball
    for other in (box, torus, bite):
        nu = add(tree, "union")
        blender_env.link(tree, u, nu, "a")
        blender_env.link(tree, other, nu, "b")
        u = nu
    blender_env.output(tree, u)
    scene.sdf_raymarch.tree = tree
    scene.sdf_raymarch.ao = False
    scene.sdf_raymarch.shadows = "off"

    # Icospheres: edges of 1/60 of the radius (a UV sphere that fine takes the operator
    # seconds). The cutter's bite is a small part of the picture: a coarser one will do.
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=7, radius=SPHERE["radius"], location=SPHERE["center"])
    _mesh_object("BallMesh")
    bpy.ops.mesh.primitive_cube_add(size=2.0, location=BOX["center"], scale=BOX["half_size"])
    _mesh_object("BoxMesh")
    bpy.ops.mesh.primitive_torus_add(major_segments=384, minor_segments=192, location=TORUS["center"],
                                     major_radius=TORUS["major_radius"], minor_radius=TORUS["minor_radius"])
    _mesh_object("TorusMesh")
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=6, radius=BITE_BALL["radius"],
                                          location=BITE_BALL["center"])
    cutter = _mesh_object("BiteCutter")
    cutter.hide_render = True
    bpy.ops.mesh.primitive_cube_add(size=2.0, location=BITE_BOX["center"], scale=BITE_BOX["half_size"])
    bite_mesh = _mesh_object("BiteMesh")
    mod = bite_mesh.modifiers.new("Bite", "BOOLEAN")
    mod.operation = "DIFFERENCE"
    mod.object = cutter
    # both operands are closed manifolds; MANIFOLD (Blender 4.5+) is seconds faster than EXACT
    mod.solver = "MANIFOLD" if "MANIFOLD" in {i.identifier for i in mod.bl_rna.properties["solver"].enum_items} else "EXACT"

    data = bpy.data.cameras.new("Cam")
    cam = bpy.data.objects.new("Cam", data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    aim(cam, (5.0, -7.0, 4.0))

    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 64, 64, 100
    r.film_transparent = True
    r.use_compositing = False
    r.use_sequencer = False
    scene.view_layers[0].use_pass_z = True
    c = scene.cycles
    c.device = "CPU"
    c.samples = 1
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = 0
    c.filter_width = 0.01  # the one sample at the pixel centre, as the SDF engine's
    return scene


def aim(cam, location, target=TARGET):
    from mathutils import Vector
    cam.location = location
    cam.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    bpy.context.view_layer.update()


def read_exr(path):
    """{pass.channel: 2D array} of a multilayer EXR (one part, or one part per pass)."""
    out = {}
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    try:
        i = 0
        while inp.seek_subimage(i, 0):
            spec = inp.spec()
            px = inp.read_image(oiio.FLOAT)
            for k, name in enumerate(spec.channelnames):
                out[name.split(".", 1)[1]] = np.array(px[..., k])
            i += 1
    finally:
        inp.close()
    return out


def render_passes(scene, engine, path):
    """Every pass of a render through `engine`, as the multilayer EXR stores them (top row
    first)."""
    r = scene.render
    r.engine = engine
    r.filepath = str(path)
    s = r.image_settings
    if hasattr(s, "media_type"):
        s.media_type = "MULTI_LAYER_IMAGE"
    s.file_format = "OPEN_EXR_MULTILAYER"
    s.color_depth = "32"
    # One part for all passes: Blender 5.0 cannot write the multi-part file when the pixel
    # aspect is not 1 ("Conflicting attributes ... pixelAspectRatio").
    if hasattr(s, "use_exr_interleave"):  # Blender 5.0+: one part, as 4.x writes it anyway
        s.use_exr_interleave = True
    bpy.ops.render.render(write_still=True)
    return read_exr(path)


def render_depth(scene, engine, path):
    """The Depth pass of a render through `engine`, top row first."""
    return render_passes(scene, engine, path)["Depth.Z"]


def both(scene, tmp_path, name="case"):
    from sdf_raymarch.addon import ids
    cycles = render_depth(scene, "CYCLES", tmp_path / f"{name}_cycles.exr")
    ours = render_depth(scene, ids.ENGINE, tmp_path / f"{name}_sdf.exr")
    assert cycles.shape == ours.shape
    return cycles, ours


def silhouette_band(mask):
    """Pixels within one pixel of a change of coverage (8-neighbourhood)."""
    p = np.pad(mask, 1, mode="edge")
    h, w = mask.shape
    band = np.zeros_like(mask)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            band |= p[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] != mask
    return band


def compare(cycles, ours):
    """(IoU of the coverage outside Cycles' silhouette band, median and 90th percentile
    relative depth error where both cover, covered pixels)."""
    a, b = cycles < MISS, ours < MISS
    keep = ~silhouette_band(a)
    union = (a | b) & keep
    iou = ((a & b) & keep).sum() / max(union.sum(), 1)
    inside = a & b & keep
    rel = np.abs(ours[inside] - cycles[inside]) / cycles[inside]
    med = float(np.median(rel)) if rel.size else float("nan")
    p90 = float(np.percentile(rel, 90)) if rel.size else float("nan")
    return float(iou), med, p90, int(a.sum())


def check(scene, tmp_path, name, min_cover=40):
    cycles, ours = both(scene, tmp_path, name)
    iou, med, p90, cover = compare(cycles, ours)
    assert cover >= min_cover, f"{name}: the shapes cover only {cover} pixels in Cycles"
    assert iou >= IOU and med <= DEPTH_MEDIAN, f"{name}: IoU {iou:.4f}, depth median {med:.2e}, p90 {p90:.2e}"
    return iou, med


@pytest.fixture
def scene(pkg):
    return build_scene()


def cam_data(scene):
    return scene.camera.data


@pytest.mark.parametrize("lens", [35.0, 85.0])
def test_perspective_lenses(scene, tmp_path, lens):
    cam_data(scene).lens = lens
    if lens > 50:
        aim(scene.camera, (8.0, -11.0, 6.0))
    check(scene, tmp_path, f"lens{lens:.0f}")


def test_orthographic(scene, tmp_path):
    cam_data(scene).type = "ORTHO"
    cam_data(scene).ortho_scale = 6.0
    check(scene, tmp_path, "ortho")


@pytest.mark.parametrize("fit,size", [("AUTO", (64, 40)), ("AUTO", (40, 64)), ("HORIZONTAL", (40, 64)),
                                      ("VERTICAL", (64, 40)), ("VERTICAL", (40, 64))])
def test_sensor_fit_and_orientation(scene, tmp_path, fit, size):
    d = cam_data(scene)
    d.sensor_fit = fit
    d.sensor_width, d.sensor_height = 36.0, 20.0
    scene.render.resolution_x, scene.render.resolution_y = size
    check(scene, tmp_path, f"fit_{fit}_{size[0]}x{size[1]}")


@pytest.mark.parametrize("cam_type", ["PERSP", "ORTHO"])
def test_shift(scene, tmp_path, cam_type):
    d = cam_data(scene)
    d.type = cam_type
    d.ortho_scale = 7.0
    d.shift_x, d.shift_y = 0.18, -0.12
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    check(scene, tmp_path, f"shift_{cam_type}")


@pytest.mark.parametrize("cam_type", ["PERSP", "ORTHO"])
def test_clip_start_and_end_cut_the_shapes(scene, tmp_path, cam_type):
    """clip_start through the ball (its inside shows), clip_end through the bitten cube and
    the box behind: both engines cut at the same planes."""
    d = cam_data(scene)
    d.type = cam_type
    d.ortho_scale = 6.0
    loc = scene.camera.matrix_world.translation
    forward = -scene.camera.matrix_world.col[2].xyz
    to_depth = lambda p: (np.array(p) - np.array(loc)) @ np.array(forward)  # noqa: E731
    d.clip_start = float(to_depth(SPHERE["center"]) - 0.3)
    d.clip_end = float(to_depth(BITE_BOX["center"]) + 0.1)
    cycles, ours = both(scene, tmp_path, f"clip_{cam_type}")
    iou, med, p90, cover = compare(cycles, ours)
    assert iou >= IOU and med <= DEPTH_MEDIAN, (iou, med, p90)
    # the cuts are there: nothing nearer than clip_start or farther than clip_end
    hit = cycles[cycles < MISS]
    assert hit.min() >= d.clip_start - 1e-4 and hit.max() <= d.clip_end + 1e-4


def test_resolution_percentage(scene, tmp_path):
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 128, 96, 50
    cycles, _ = both(scene, tmp_path, "percent")
    assert cycles.shape == (48, 64)
    check(scene, tmp_path, "percent")


@pytest.mark.parametrize("aspect", [(2.0, 1.0), (1.0, 2.0)])
def test_pixel_aspect(scene, tmp_path, aspect):
    r = scene.render
    r.pixel_aspect_x, r.pixel_aspect_y = aspect
    check(scene, tmp_path, f"aspect_{aspect[0]:.0f}x{aspect[1]:.0f}")


@pytest.mark.parametrize("cam_type", ["PERSP", "ORTHO"])
def test_scaled_camera_object(scene, tmp_path, cam_type):
    """Blender and Cycles ignore the camera object's scale (they normalise its matrix)."""
    d = cam_data(scene)
    d.type = cam_type
    d.ortho_scale = 6.0
    scene.camera.scale = (2.0, 2.0, 2.0)
    bpy.context.view_layer.update()
    check(scene, tmp_path, f"scaled_{cam_type}")
    scene.camera.scale = (0.5, 1.5, 3.0)
    bpy.context.view_layer.update()
    check(scene, tmp_path, f"scaled_nonuniform_{cam_type}")


PANORAMAS = [
    ("EQUIRECTANGULAR", (128, 64), {}),
    ("EQUIRECTANGULAR", (96, 64), dict(latitude_min=-0.9, latitude_max=1.2, longitude_min=-2.0,
                                       longitude_max=1.5, shift_x=0.05, shift_y=-0.04)),
    ("FISHEYE_EQUIDISTANT", (64, 64), dict(fisheye_fov=math.radians(200.0))),
    ("FISHEYE_EQUISOLID", (80, 60), dict(fisheye_lens=8.0, fisheye_fov=math.radians(190.0))),
    ("FISHEYE_EQUISOLID", (48, 64), dict(sensor_fit="VERTICAL")),
]


@pytest.mark.parametrize("kind,size,props", PANORAMAS, ids=lambda v: v if isinstance(v, str) else None)
def test_panoramic_cameras(scene, tmp_path, kind, size, props):
    """From among the shapes, looking along +Y: Depth is the distance from the camera in both."""
    d = cam_data(scene)
    d.type = "PANO"
    d.panorama_type = kind
    for k, v in props.items():
        setattr(d, k, v)
    scene.camera.location = (0.2, -2.4, 1.1)
    scene.camera.rotation_euler = (math.pi / 2, 0.0, 0.1)
    bpy.context.view_layer.update()
    scene.render.resolution_x, scene.render.resolution_y = size
    check(scene, tmp_path, f"pano_{kind}")


# --- depth of field -------------------------------------------------------------------------------

DOF_SIZE = (96, 64)
FOCUS, WALL, FSTOP, LENS, SENSOR = 2.0, 6.0, 0.2, 50.0, 36.0


def dof_scene(cam_type="PERSP", blades=0, rotation=0.0, ratio=1.0):
    """A lit wall filling the lower left quadrant of the frame, WALL metres away, the camera
    focused at FOCUS: its two edges blur by the circle of confusion. Cycles sees it as an
    emitter on black; the SDF engine shades it flat (no AO, no shadows) on a black background."""
    scene = blender_env.fresh_file()
    tree = blender_env.new_tree()
    center, half = (-25.0, WALL + 0.05, -25.0), (25.0, 0.05, 25.0)
    blender_env.output(tree, blender_env.add(tree, "box", "Wall", center=center, half_size=half))
    s = scene.sdf_raymarch
    s.tree = tree
    s.ao, s.shadows, s.samples, s.background = False, "off", 64, (0.0, 0.0, 0.0)
    bpy.ops.mesh.primitive_cube_add(size=2.0, location=center, scale=half)
    mat = bpy.data.materials.new("Glow")
    if mat.node_tree is None:  # Blender before 5.0 makes the tree on request
        mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    mat.node_tree.links.new(nodes.new("ShaderNodeEmission").outputs[0],
                            nodes.new("ShaderNodeOutputMaterial").inputs[0])
    bpy.context.active_object.data.materials.append(mat)
    data = bpy.data.cameras.new("Cam")
    cam = bpy.data.objects.new("Cam", data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.rotation_euler = (math.pi / 2, 0.0, 0.0)  # at the origin, looking along +Y
    data.type, data.lens, data.sensor_width, data.ortho_scale = cam_type, LENS, SENSOR, 3.0
    d = data.dof
    d.use_dof, d.focus_distance = True, FOCUS
    d.aperture_fstop = FSTOP if cam_type == "PERSP" else 10.0
    d.aperture_blades, d.aperture_rotation, d.aperture_ratio = blades, rotation, ratio
    r = scene.render
    r.resolution_x, r.resolution_y = DOF_SIZE
    r.use_compositing = r.use_sequencer = False
    c = scene.cycles
    c.device, c.samples, c.use_adaptive_sampling, c.use_denoising, c.max_bounces = "CPU", 256, False, False, 0
    c.pixel_filter_type, c.filter_width = "BOX", 1.0  # samples spread over the pixel, as ours
    bpy.context.view_layer.update()
    return scene


def render_color(scene, engine, path):
    """The Combined pass's red channel, bottom row first."""
    return render_passes(scene, engine, path)["Combined.R"][::-1]


def blur_radius(profile):
    """The radius in pixels of the disk that blurred a step edge into `profile` (averaged
    across the edge): the edge's spread has variance R^2/4 for a disk, plus 1/12 for the pixel
    each value integrates over."""
    edge = np.diff(profile / profile.max())
    edge = edge / edge.sum()
    x = np.arange(len(edge)) + 0.5
    mean = (edge * x).sum()
    var = (edge * (x - mean) ** 2).sum()
    return 2.0 * math.sqrt(max(var - 1.0 / 12.0, 0.0))


def radii(img):
    """(horizontal, vertical) blur radius: of the wall's right edge, along rows well below its
    corner, and of its top edge, along columns well left of it."""
    h, w = img.shape
    return blur_radius(img[: h // 3, :].mean(axis=0)[::-1]), blur_radius(img[:, : w // 3].mean(axis=1)[::-1])


@pytest.mark.parametrize("cam_type,blades,rotation,ratio", [
    ("PERSP", 0, 0.0, 1.0),        # a round aperture
    ("PERSP", 6, 0.4, 1.6),        # six blades, turned, anamorphic
    ("ORTHO", 0, 0.0, 1.0),
])
def test_depth_of_field_blurs_as_cycles_does(pkg, tmp_path, cam_type, blades, rotation, ratio):
    scene = dof_scene(cam_type, blades, rotation, ratio)
    from sdf_raymarch.addon import ids
    cycles = radii(render_color(scene, "CYCLES", tmp_path / "dof_cycles.exr"))
    ours = radii(render_color(scene, ids.ENGINE, tmp_path / "dof_sdf.exr"))
    assert all(abs(a - b) < 1.0 for a, b in zip(ours, cycles)), (ours, cycles)
    if cam_type == "PERSP" and ratio == 1.0:
        # The thin lens: a point WALL away, focused at FOCUS, spreads over the aperture radius
        # times |1/FOCUS - 1/WALL| in image-plane units (lens / sensor per image width).
        expected = LENS * 1e-3 / (2 * FSTOP) * (1 / FOCUS - 1 / WALL) * DOF_SIZE[0] * LENS / SENSOR
        assert cycles == pytest.approx((expected, expected), abs=0.5)
        assert ours == pytest.approx((expected, expected), abs=1.0)
    if ratio > 1.0:
        assert ours[0] < 0.8 * ours[1] and cycles[0] < 0.8 * cycles[1]  # squeezed horizontally


@pytest.mark.parametrize("kind", ["MIRRORBALL", "EQUIANGULAR_CUBEMAP_FACE", "FISHEYE_LENS_POLYNOMIAL",
                                  "CENTRAL_CYLINDRICAL"])
def test_unsupported_panoramas_are_reported_not_drawn(scene, tmp_path, kind):
    from sdf_raymarch.addon import ids
    d = cam_data(scene)
    d.type = "PANO"
    if kind not in {i.identifier for i in d.bl_rna.properties["panorama_type"].enum_items}:
        pytest.skip(f"Blender {bpy.app.version_string} has no {kind} panorama")
    d.panorama_type = kind
    with pytest.raises(RuntimeError, match=f"panoramic camera type {kind} is not supported"):
        render_depth(scene, ids.ENGINE, tmp_path / "unsupported.exr")


def test_depth_of_field_at_one_sample_says_so(scene, tmp_path, capfd):
    from sdf_raymarch.addon import ids
    cam_data(scene).dof.use_dof = True
    scene.sdf_raymarch.samples = 1
    render_depth(scene, ids.ENGINE, tmp_path / "one.exr")
    assert "depth of field takes one lens sample per pixel" in capfd.readouterr().out
    scene.sdf_raymarch.samples = 8
    render_depth(scene, ids.ENGINE, tmp_path / "eight.exr")
    assert "depth of field" not in capfd.readouterr().out


def test_focus_object_sets_the_focus_distance(scene):
    """Cycles' blender_camera_focal_distance: the focus object's distance along the view axis."""
    from sdf_raymarch.addon.render import engine
    target = bpy.data.objects.new("Focus", None)
    scene.collection.objects.link(target)
    cam = scene.camera
    axis = -cam.matrix_world.col[2].xyz
    side = cam.matrix_world.col[0].xyz
    target.location = cam.matrix_world.translation + 4.5 * axis + 1.5 * side
    cam.data.dof.use_dof = True
    cam.data.dof.focus_object = target
    bpy.context.view_layer.update()
    c = engine.blender_camera(bpy.context.evaluated_depsgraph_get(), cam, 64, 64)
    assert c.aperture.focus == pytest.approx(4.5, rel=1e-5)
    assert c.aperture.radius == pytest.approx(cam.data.lens * 1e-3 / (2 * cam.data.dof.aperture_fstop))


@pytest.mark.parametrize("setup", ["equisolid", "equirect_dof", "persp_dof", "ortho_dof"])
def test_scene_file_camera_renders_as_the_engine(scene, tmp_path, setup):
    """Blender's camera written as the scene file's camera section (what Export writes and
    `python -m glsl render` reads) and read back into a Blender camera (what Import does)
    renders the same Depth as the engine's own camera."""
    from sdf_raymarch.addon import api, scene_settings
    from sdf_raymarch.addon.operators import demo_scene
    from sdf_raymarch.addon import ids
    from sdf_raymarch.glsl.render.renderer import Renderer
    d = cam_data(scene)
    if setup != "persp_dof":
        d.type = "ORTHO" if setup == "ortho_dof" else "PANO"
    d.panorama_type = "FISHEYE_EQUISOLID" if setup == "equisolid" else "EQUIRECTANGULAR"
    d.fisheye_lens, d.latitude_min, d.longitude_max, d.ortho_scale = 9.0, -1.0, 2.5, 6.0
    if setup.endswith("dof"):
        d.dof.use_dof, d.dof.focus_distance, d.dof.aperture_fstop = True, 7.0, 0.5
        d.dof.aperture_blades, d.dof.aperture_rotation, d.dof.aperture_ratio = 5, 0.3, 1.3
        scene.sdf_raymarch.samples = 4
    scene.render.resolution_x, scene.render.resolution_y = 64, 40
    ours = render_depth(scene, ids.ENGINE, tmp_path / "engine.exr")[::-1]
    graph, _ = api.scene_graph(scene)
    section = graph.sections["camera"]
    with Renderer() as r:
        img = r.render(graph, 64, 40)
    cli = np.array(img.normal_depth[3::4]).reshape(40, 64)
    hit = (ours < MISS) & (cli < MISS)
    assert ((ours < MISS) != (cli < MISS)).sum() <= 2
    assert np.median(np.abs(ours[hit] - cli[hit]) / cli[hit]) < 1e-5
    before = dict(section)
    demo_scene.set_camera(scene, section, 64, 40, None)
    bpy.context.view_layer.update()
    after = scene_settings.camera_section(scene)
    assert list(after) == list(before)
    for k, v in before.items():
        assert after[k] == (pytest.approx(v, abs=1e-6) if not isinstance(v, str) else v), k


def test_stereoscopy_is_reported(scene, tmp_path, capfd):
    from sdf_raymarch.addon import ids
    scene.render.use_multiview = True
    scene.render.engine = ids.ENGINE
    bpy.ops.render.render()
    assert "stereoscopy is not supported" in capfd.readouterr().out


def camera_view(scene, region_size, frame):
    """A stand-in for a 3D viewport in camera view (Blender's RegionView3D needs a window): its
    view is the camera's, and its window matrix puts the camera's image at `frame` (x, y, width,
    height in region pixels), as the camera view's zoom and pan do."""
    from types import SimpleNamespace
    from mathutils import Matrix
    W, H = region_size
    x0, y0, fw, fh = frame
    depsgraph = bpy.context.evaluated_depsgraph_get()
    cam = scene.camera
    proj = cam.calc_matrix_camera(depsgraph, x=int(fw), y=int(fh))
    to_region = Matrix(((fw / W, 0, 0, (x0 + fw / 2) / (W / 2) - 1), (0, fh / H, 0, (y0 + fh / 2) / (H / 2) - 1),
                        (0, 0, 1, 0), (0, 0, 0, 1)))
    view = cam.matrix_world.normalized().inverted()
    window = to_region @ proj
    rv3d = SimpleNamespace(view_matrix=view, window_matrix=window, perspective_matrix=window @ view,
                           is_perspective=cam.data.type != "ORTHO", view_perspective="CAMERA")
    return depsgraph, SimpleNamespace(width=W, height=H), rv3d


@pytest.mark.parametrize("kind", ["PERSP", "PANO"])
def test_camera_view_finds_the_camera_frame(scene, kind):
    from sdf_raymarch.addon.render import scene_camera
    scene.render.resolution_x, scene.render.resolution_y = 160, 100
    cam_data(scene).type = kind
    if kind == "PANO":
        cam_data(scene).panorama_type = "FISHEYE_EQUISOLID"
    bpy.context.view_layer.update()
    frame = (10.0, 25.0, 64.0, 40.0)
    depsgraph, region, rv3d = camera_view(scene, (100, 80), frame)
    assert scene_camera.camera_frame(scene, scene.camera, region, rv3d) == pytest.approx(frame, abs=1e-3)


def test_camera_view_draws_a_panoramic_camera_inside_its_frame(scene):
    """In camera view a panoramic camera is drawn as F12 draws it, fitted to the camera frame
    (a view matrix would draw it as a perspective camera)."""
    from sdf_raymarch.addon.render import scene_camera
    scene.render.resolution_x, scene.render.resolution_y = 160, 100
    cam_data(scene).type = "PANO"
    cam_data(scene).panorama_type = "FISHEYE_EQUISOLID"
    cam_data(scene).fisheye_lens = 7.0
    bpy.context.view_layer.update()
    frame = (10.0, 25.0, 64.0, 40.0)
    depsgraph, region, rv3d = camera_view(scene, (100, 80), frame)
    got = scene_camera.view_camera(depsgraph, region, rv3d)
    f12 = scene_camera.blender_camera(depsgraph, scene.camera, 64, 40)
    assert got.panorama is not None and got.panorama.frame == pytest.approx(frame, abs=1e-3)
    assert got.panorama.kind == f12.panorama.kind
    assert got.panorama.params == pytest.approx(f12.panorama.params, rel=1e-4)
    assert [v for r in got.view for v in r] == pytest.approx([v for r in f12.view for v in r], abs=1e-6)


def test_camera_view_keeps_the_view_and_adds_the_cameras_depth_of_field(scene):
    from sdf_raymarch.addon.render import scene_camera
    d = cam_data(scene)
    d.type = "PERSP"
    d.dof.use_dof, d.dof.focus_distance, d.dof.aperture_fstop = True, 6.0, 0.8
    bpy.context.view_layer.update()
    depsgraph, region, rv3d = camera_view(scene, (100, 80), (10.0, 25.0, 64.0, 40.0))
    got = scene_camera.view_camera(depsgraph, region, rv3d)
    assert got.panorama is None
    assert [v for r in got.projection for v in r] == pytest.approx([v for r in rv3d.window_matrix for v in r])
    assert got.aperture is not None and got.aperture.focus == pytest.approx(6.0)
    assert got.aperture.radius == pytest.approx(d.lens * 1e-3 / (2 * 0.8))
    rv3d.view_perspective = "PERSP"  # the free view: no lens of any camera
    assert scene_camera.view_camera(depsgraph, region, rv3d).aperture is None

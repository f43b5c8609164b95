"""Heightfield nodes whose heights come from Blender images: on disk, packed, generated, edited.

Heights are checked where the renderer gets them: the Graph the tree converts to, read by the CPU
evaluator (its grid, and distances just above and below the surface). Images are written by
OpenImageIO top row first (file order), with distinct values per texel, and non-square, so a
flip or a transposition shows.
"""
import json
import os
import shutil
from array import array

import pytest

bpy = pytest.importorskip("bpy")
OpenImageIO = pytest.importorskip("OpenImageIO")

import blender_env  # noqa: E402
from blender_env import add, new_tree, output, pkg, scene  # noqa: E402,F401  (fixtures)

pytestmark = pytest.mark.blender

W, H = 7, 5        # image size (texels); the node's extent is SIZE x SIZE metres
SIZE = 4.0
HEIGHT = 2.0


def value(col, row):
    """The value at file column `col`, file row `row` (row 0 on top): all distinct, in 0..1."""
    return 0.05 + 0.12 * row + 0.011 * col


def write_image(path, fmt="uint16", channels=1, f=value, w=W, h=H):
    data = array("f", [f(c, r) for r in range(h) for c in range(w) for _ in range(channels)])
    buf = OpenImageIO.ImageBuf(OpenImageIO.ImageSpec(w, h, channels, fmt))
    assert buf.set_pixels(OpenImageIO.ROI(0, w, 0, h, 0, 1, 0, channels), data)
    assert buf.write(str(path), fmt), buf.geterror()
    return str(path)


def stored(path):
    """The file's values as a grid holds them: grid row j = file row h-1-j, as read by the
    project's reader (the file's stored numbers, no colour management)."""
    from sdf_raymarch.glsl.heightfield import textures as heightfield
    w, h, data = heightfield.read_heights(path, "luminance")
    return w, h, list(data)


def terrain_tree(image=None, name="T", **params):
    tree = new_tree()
    # clamp: no walls, so the distance just under the surface at the edge is negative too
    params.setdefault("outside", "clamp")
    node = add(tree, "heightfield", name, source="image", size=(SIZE, SIZE, 1.0), height=HEIGHT, **params)
    if image is not None:
        node.sdf_image_datablock = image
    output(tree, node)
    return tree, node


def evaluator(graph):
    import sdf_raymarch.glsl.heightfield.textures  # noqa: F401  (installs the image reader)
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator
    return Evaluator(graph)


def convert(tree):
    from sdf_raymarch.addon.node_tree import convert as conv
    graph, _ = conv.tree_to_graph(tree)
    assert graph.validate() == [], graph.validate()
    return graph


def grid_values(graph, gid="T"):
    """(w, h, values) of the grid the renderer and the evaluator take for node `gid`."""
    import sdf_raymarch.glsl.heightfield.textures  # noqa: F401  (installs the image reader)
    from sdf_raymarch.sdf_nodes import CATALOG, height_grid
    node = graph.nodes[gid]
    g = height_grid.grid_for(CATALOG[node.type].resolve(node.params), graph.base_dir, gid)
    return g.width, g.height, list(g.values)


def assert_surface(graph, expected, gid="T", tol=1e-6):
    """The evaluator's surface passes through height * expected value at every grid point:
    outside just above it, inside just below. `expected` is (w, h, values), row 0 at -Y."""
    w, h, vals = expected
    ev = evaluator(graph)
    for j in range(h):
        for i in range(w):
            x = -SIZE / 2 + i * SIZE / (w - 1)
            y = -SIZE / 2 + j * SIZE / (h - 1)
            z = HEIGHT * vals[j * w + i]
            assert ev.distance((x, y, z + 0.01)) > 0 > ev.distance((x, y, z - 0.01)), (i, j)
    gw, gh, got = grid_values(graph, gid)
    assert (gw, gh) == (w, h)
    assert got == pytest.approx(vals, abs=tol)


def file_order_to_grid(f, w=W, h=H):
    return w, h, [f(i, h - 1 - j) for j in range(h) for i in range(w)]


# --- images on disk -----------------------------------------------------------------------------

def test_image_on_disk_converts_to_its_files_heights(scene, tmp_path):
    path = write_image(tmp_path / "terrain.png")
    image = bpy.data.images.load(path)
    tree, node = terrain_tree(image)
    graph = convert(tree)
    assert graph.nodes["T"].params["image"] == os.path.normpath(path)
    assert_surface(graph, file_order_to_grid(value), tol=0.5 / 65535)
    assert_surface(graph, stored(path))  # exactly the numbers the file holds


def test_heights_are_stored_values_whatever_the_colour_space(scene, tmp_path):
    # An 8-bit PNG that Blender tags sRGB is not linearised: heights are bytes / 255.
    path = write_image(tmp_path / "srgb8.png", fmt="uint8")
    image = bpy.data.images.load(path)
    assert image.colorspace_settings.name == "sRGB"
    tree, _ = terrain_tree(image)
    expected = file_order_to_grid(lambda c, r: round(value(c, r) * 255) / 255)
    assert_surface(convert(tree), expected, tol=1e-6)
    assert image.colorspace_settings.name == "sRGB"  # left as the user has it


def test_plain_paths_are_relative_to_the_blend_file(scene, tmp_path):
    write_image(tmp_path / "terrain.png")
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    tree, node = terrain_tree()
    node.sdf_image = "//terrain.png"
    graph = convert(tree)
    assert graph.nodes["T"].params["image"] == str(tmp_path / "terrain.png")
    node.sdf_image = "terrain.png"  # relative without //: relative to graph.base_dir, the same folder
    graph = convert(tree)
    assert graph.base_dir == str(tmp_path)
    assert_surface(graph, file_order_to_grid(value), tol=0.5 / 65535)


# --- packed, generated and edited images --------------------------------------------------------

def cache_files():
    from sdf_raymarch.addon.node_tree import images
    folder = os.path.join(bpy.app.tempdir, images.CACHE_FOLDER)
    return sorted(os.listdir(folder)) if os.path.isdir(folder) else []


def test_packed_image_converts_without_its_file(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import images
    path = write_image(tmp_path / "packed.png")
    image = bpy.data.images.load(path)
    tree, _ = terrain_tree(image)
    before = grid_values(convert(tree))
    image.pack()
    os.remove(path)
    graph = convert(tree)
    cached = graph.nodes["T"].params["image"]
    assert images.in_cache(cached) and cached.endswith(".png")
    assert grid_values(graph) == before  # the same bytes, the same heights
    files = cache_files()
    assert convert(tree).nodes["T"].params["image"] == cached  # reused, not written again
    assert cache_files() == files


def test_generated_image_gives_its_pixels_bottom_row_at_minus_y(scene):
    w, h = 6, 4
    image = bpy.data.images.new("Gen", w, h, float_buffer=True)
    # Blender's pixel rows are bottom first: pixel row j is grid row j, toward -Y for j = 0.
    vals = [0.1 + 0.2 * j + 0.01 * i for j in range(h) for i in range(w)]
    image.pixels.foreach_set(array("f", [v for v in vals for _ in range(4)]))
    tree, _ = terrain_tree(image)
    graph = convert(tree)
    first = graph.nodes["T"].params["image"]
    assert first.endswith(".exr")
    assert_surface(graph, (w, h, vals), tol=1e-6)
    # an edit is a new file with the new values; the same pixels again reuse the first
    edited = [v + 0.3 if i == 0 else v for i, v in enumerate(vals)]
    image.pixels.foreach_set(array("f", [v for v in edited for _ in range(4)]))
    graph = convert(tree)
    assert graph.nodes["T"].params["image"] != first
    assert_surface(graph, (w, h, edited), tol=1e-6)
    image.pixels.foreach_set(array("f", [v for v in vals for _ in range(4)]))
    assert convert(tree).nodes["T"].params["image"] == first


def test_edited_file_image_converts_with_the_edits(scene, tmp_path):
    path = write_image(tmp_path / "paint.png", fmt="uint8")
    image = bpy.data.images.load(path)
    tree, _ = terrain_tree(image)
    px = array("f", bytes(4 * len(image.pixels)))
    image.pixels.foreach_get(px)
    px[0:4] = array("f", [1.0, 1.0, 1.0, 1.0])  # bottom-left texel: grid point (0, 0)
    image.pixels.foreach_set(px)
    assert image.is_dirty
    graph = convert(tree)
    expected = file_order_to_grid(lambda c, r: 1.0 if (c, r) == (0, H - 1) else round(value(c, r) * 255) / 255)
    assert_surface(graph, expected, tol=1e-6)
    assert os.path.getsize(path) > 0 and stored(path)[2][0] != 1.0  # the file itself is untouched


def test_edited_16_bit_srgb_image_keeps_its_stored_values(scene, tmp_path):
    # Blender turns a 16-bit sRGB PNG's pixels to linear floats; its edits are encoded back.
    path = write_image(tmp_path / "deep.png")
    image = bpy.data.images.load(path)
    assert image.is_float and image.colorspace_settings.name == "sRGB"
    tree, _ = terrain_tree(image)
    px = array("f", bytes(4 * len(image.pixels)))
    image.pixels.foreach_get(px)
    image.pixels.foreach_set(px)  # the same pixels, but now "edited"
    assert image.is_dirty
    assert_surface(convert(tree), file_order_to_grid(value), tol=2e-5)
    image.colorspace_settings.name = "ACEScg"  # a space whose conversion is not undone here
    image.pixels.foreach_set(px)
    from sdf_raymarch.addon.node_tree import diagnostics
    diagnostics.refresh(tree)
    assert "save the image, or use Non-Color" in tree.nodes["T"].diag_message


def test_top_row_of_the_image_lies_toward_plus_y(scene, tmp_path):
    top = write_image(tmp_path / "top.png", f=lambda c, r: 1.0 if r == 0 else 0.0, w=5, h=5)
    gen = bpy.data.images.new("TopGen", 5, 5, float_buffer=True)
    gen.pixels.foreach_set(array("f", [1.0 if j == 4 else 0.0 for j in range(5) for i in range(5) for _ in range(4)]))
    for image in (bpy.data.images.load(top), gen):
        tree, _ = terrain_tree(image)
        ev = evaluator(convert(tree))
        # high along the +Y edge: a point there at half height is inside, at -Y outside
        assert ev.distance((0.0, 1.9, 1.0)) < 0 < ev.distance((0.0, -1.9, 1.0)), image.name


# --- problems -----------------------------------------------------------------------------------

def test_problems_show_on_the_node_and_clear(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import base, diagnostics
    path = write_image(tmp_path / "gone.png")
    image = bpy.data.images.load(path)
    tree, node = terrain_tree(image)
    assert diagnostics.refresh(tree) == [] and node.diag_message == ""
    os.remove(path)
    diagnostics.refresh(tree)
    assert node.diag_message == f"image file {path} not found"
    assert tuple(node.color) == pytest.approx(base.ERROR_COLOR)

    bad = tmp_path / "bad.png"
    bad.write_text("not a png")
    broken = bpy.data.images.load(str(bad))
    node.sdf_image_datablock = broken
    diagnostics.refresh(tree)
    assert node.diag_message == f"image 'bad.png' ({bad}) cannot be read (Not a PNG file)"
    odd = tmp_path / "heights.xyz"
    odd.write_text("what is this")
    node.sdf_image_datablock = bpy.data.images.load(str(odd))
    diagnostics.refresh(tree)
    assert "is not in an image format a heightfield reads" in node.diag_message

    empty = bpy.data.images.new("Empty", 4, 4)
    empty.source = "FILE"  # no file behind it, and no pixels
    node.sdf_image_datablock = empty
    problems = diagnostics.refresh(tree)
    assert node.diag_message == "image 'Empty' has no file and no pixels"  # and nothing about no file set
    assert len([p for p in problems if p.node == "T"]) == 2  # the validator's own line stays in the Graph

    movie = bpy.data.images.new("Clip", 4, 4)
    movie.source = "MOVIE"
    node.sdf_image_datablock = movie
    diagnostics.refresh(tree)
    assert node.diag_message == "image 'Clip' is a movie; a heightfield takes one still image"

    node.sdf_image_datablock = bpy.data.images.load(write_image(tmp_path / "fine.png"))
    diagnostics.refresh(tree)
    assert node.diag_message == ""
    assert tuple(node.color) != pytest.approx(base.ERROR_COLOR)


def test_unset_and_empty_images(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import diagnostics
    tree, node = terrain_tree()
    diagnostics.refresh(tree)
    assert node.diag_message == "source is image but no image file is set"
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    node.sdf_image_datablock = bpy.data.images.load(str(empty))  # 0 bytes: no pixels
    diagnostics.refresh(tree)
    assert node.diag_message == f"image file {empty} is empty (0 bytes)"
    node.sdf_image_datablock = None
    node.sdf_image = str(tmp_path / "typed.png")  # a plain path, from a script or an older file
    diagnostics.refresh(tree)
    assert node.diag_message == f"image file {tmp_path / 'typed.png'} not found"


def test_a_failure_while_writing_pixels_shows_on_the_node(scene, monkeypatch, capsys):
    from sdf_raymarch.addon.node_tree import diagnostics, images

    def full(*args):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(images, "write_exr", full)
    image = bpy.data.images.new("Full", 3, 3, float_buffer=True)
    tree, node = terrain_tree(image)
    diagnostics.refresh(tree)
    assert node.diag_message == "image 'Full' cannot be read (OSError: [Errno 28] No space left on device)"
    assert "reading image 'Full'" in capsys.readouterr().err  # the traceback, once, on the console


# --- files ----------------------------------------------------------------------------------------

def test_json_export_import_round_trip(scene, tmp_path):
    from sdf_raymarch.addon.node_tree import images
    from sdf_raymarch.sdf_nodes import Graph
    src = tmp_path / "src"
    src.mkdir()
    disk = bpy.data.images.load(write_image(src / "hills.png"))
    packed = bpy.data.images.load(write_image(src / "dunes.png", f=lambda c, r: value(W - 1 - c, r)))
    packed.pack()
    os.remove(src / "dunes.png")
    gen = bpy.data.images.new("Plateau", 4, 3, float_buffer=True)
    gen.pixels.foreach_set(array("f", [0.25] * 48))
    tree = new_tree("Land")
    nodes = []
    for name, image in (("Hills", disk), ("Dunes", packed), ("Plateau", gen)):
        n = add(tree, "heightfield", name, source="image", size=(SIZE, SIZE, 1.0), height=HEIGHT)
        n.sdf_image_datablock = image
        nodes.append(n)
    u1 = add(tree, "union", "U1")
    u2 = add(tree, "union", "U2")
    blender_env.link(tree, nodes[0], u1, "a")
    blender_env.link(tree, nodes[1], u1, "b")
    blender_env.link(tree, u1, u2, "a")
    blender_env.link(tree, nodes[2], u2, "b")
    output(tree, u2)
    before = {n: grid_values(convert(tree), n) for n in ("Hills", "Dunes", "Plateau")}

    out = tmp_path / "out"
    out.mkdir()
    first = out / "land.json"
    assert bpy.ops.sdf.export_scene(filepath=str(first), tree_name="Land") == {"FINISHED"}
    data = json.loads(first.read_text())
    params = {n: data["nodes"][n]["params"]["image"] for n in ("Hills", "Dunes", "Plateau")}
    assert params == {"Hills": "../src/hills.png", "Dunes": "dunes.png", "Plateau": "Plateau.exr"}
    assert (out / "dunes.png").read_bytes() == packed.packed_file.data
    loaded = Graph.load(str(first))
    assert loaded.validate() == []
    assert {n: grid_values(loaded, n) for n in before} == before
    assert not any(images.in_cache(v) for v in params.values())

    # Exported again, the copies are reused; a different file of the same name is not overwritten.
    assert bpy.ops.sdf.export_scene(filepath=str(first), tree_name="Land") == {"FINISHED"}
    assert json.loads(first.read_text()) == data
    (out / "Plateau.exr").write_bytes(b"someone else's file")
    assert bpy.ops.sdf.export_scene(filepath=str(first), tree_name="Land") == {"FINISHED"}
    assert json.loads(first.read_text())["nodes"]["Plateau"]["params"]["image"] == "Plateau-2.exr"
    assert (out / "Plateau.exr").read_bytes() == b"someone else's file"

    # Moved elsewhere with its images, the scene still loads.
    moved = tmp_path / "moved"
    shutil.copytree(out, moved)
    shutil.copytree(src, tmp_path / "src2")
    assert Graph.load(str(moved / "land.json")).validate() == []

    # Import: Image datablocks for the files, one per file however often it is imported.
    assert bpy.ops.sdf.import_scene(filepath=str(first)) == {"FINISHED"}
    imported = bpy.data.node_groups["land"]
    hills = imported.nodes["Hills"].sdf_image_datablock
    assert hills is not None and os.path.normpath(bpy.path.abspath(hills.filepath)) == str(src / "hills.png")
    assert hills == disk  # check_existing: the image already loaded from that file
    assert imported.nodes["Dunes"].sdf_image_datablock.filepath == str(out / "dunes.png")
    assert imported.nodes["Hills"].sdf_image == ""  # the pointer holds it
    graph = convert(imported)
    assert {n: grid_values(graph, n) for n in before} == before
    count = len(bpy.data.images)
    assert bpy.ops.sdf.import_scene(filepath=str(first)) == {"FINISHED"}
    assert len(bpy.data.images) == count
    second = out / "again.json"
    assert bpy.ops.sdf.export_scene(filepath=str(second), tree_name="land") == {"FINISHED"}
    assert json.loads(second.read_text())["nodes"] == json.loads(first.read_text())["nodes"]


def test_import_of_a_missing_image_shows_it_on_the_node(scene, tmp_path):
    path = tmp_path / "lost.json"
    path.write_text(json.dumps({"format": "sdf-scene", "version": 1, "nodes": {
        "T": {"type": "heightfield", "params": {"source": "image", "image": "maps/lost.png"}}},
        "output": "T"}))
    assert bpy.ops.sdf.import_scene(filepath=str(path)) == {"FINISHED"}
    node = bpy.data.node_groups["lost"].nodes["T"]
    assert node.sdf_image_datablock is None
    assert node.sdf_image == str(tmp_path / "maps" / "lost.png")
    assert node.diag_message == f"image file {tmp_path / 'maps' / 'lost.png'} not found"


def test_blend_file_keeps_the_image_pointer(scene, tmp_path):
    path = write_image(tmp_path / "kept.png")
    disk = bpy.data.images.load(path)
    packed = bpy.data.images.load(write_image(tmp_path / "inside.png", f=lambda c, r: 1.0 - value(c, r)))
    packed.pack()
    tree, _ = terrain_tree(disk, name="Disk")
    node = add(tree, "heightfield", "Packed", source="image", size=(SIZE, SIZE, 1.0), height=HEIGHT)
    node.sdf_image_datablock = packed
    before = {n: grid_values(convert(tree), n) for n in ("Disk", "Packed")}
    scene.sdf_raymarch.tree = tree  # a user, so the tree is saved
    blend = str(tmp_path / "kept.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    bpy.ops.wm.read_homefile(use_empty=True)
    os.remove(tmp_path / "inside.png")
    bpy.ops.wm.open_mainfile(filepath=blend)
    tree = bpy.data.node_groups["Scene"]
    assert tree.nodes["Disk"].sdf_image_datablock == bpy.data.images["kept.png"]
    assert tree.nodes["Packed"].sdf_image_datablock.packed_file is not None
    graph = convert(tree)
    assert {n: grid_values(graph, n) for n in before} == before
    assert all(n.diag_message == "" for n in tree.nodes if hasattr(n, "diag_message"))


def test_the_node_draws_an_image_selector(scene, tmp_path):
    from test_addon_ui import Layout, context_for
    tree, node = terrain_tree()
    ctx = context_for(scene, tree)
    layout = Layout()
    node.draw_buttons(ctx, layout)
    assert ("template_ID", "sdf_image_datablock") in layout.log
    assert ("prop", "sdf_image") not in layout.log  # no path to show
    node.sdf_image = "old/terrain.png"  # a path from a script or an older file is shown
    layout = Layout()
    node.draw_buttons(ctx, layout)
    assert ("prop", "sdf_image") in layout.log
    node.sdf_image_datablock = bpy.data.images.load(write_image(tmp_path / "t.png"))
    layout = Layout()
    node.draw_buttons_ext(ctx, layout)
    assert ("prop", "sdf_image") not in layout.log  # the image wins
    assert ("label", f"{W} x {H}, file") in layout.log
    assert node.bl_width_default == 240


@pytest.mark.gpu
def test_the_renderer_reads_the_cache_files(scene, renderer, tmp_path):
    """The GPU gets the same heights as the evaluator from packed and generated images."""
    import random

    from sdf_nodes import Graph as PlainGraph  # the renderer's copy of the package
    packed = bpy.data.images.load(write_image(tmp_path / "p.png"))
    packed.pack()
    os.remove(tmp_path / "p.png")
    gen = bpy.data.images.new("G", 6, 4, float_buffer=True)
    gen.pixels.foreach_set(array("f", [0.1 * (k // 4 % 6) + 0.05 * (k // 24) for k in range(96)]))
    rng = random.Random(2)
    pts = [(rng.uniform(-2.2, 2.2), rng.uniform(-2.2, 2.2), rng.uniform(-0.3, 2.3)) for _ in range(200)]
    for image in (packed, gen):
        tree, _ = terrain_tree(image)
        graph = convert(tree)
        ev = evaluator(graph)
        gpu = renderer.probe(PlainGraph.from_dict(graph.to_dict()), pts)
        for p, d in zip(pts, gpu):
            assert abs(d - ev.distance(p)) <= 2e-5 + 1e-5 * abs(d), (image.name, p, d)

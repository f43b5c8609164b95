"""Image datablocks for the catalogue parameters that name image files (a heightfield's `image`).

Which parameters: a node type's `texture_param` (sdf_nodes.catalog.NodeType), when it is of kind
`path`. Each such parameter keeps its plain file-path property (`sdf_image`, for scripts and for
trees made before) and gets, declared here once for every node type that has one, an Image
pointer beside it (`sdf_image_datablock`) drawn with Blender's template_ID (open, new, unlink),
as the Image Texture node draws its image. The pointer wins when both are set.

What the Graph gets (tree_to_graph -> param_value):
  - an image file on disk, unchanged since it was loaded: its absolute path (Blender's `//`
    paths resolved, also inside linked libraries);
  - a packed image: its packed bytes, written to a cache file named by their hash;
  - a generated image, or one with unsaved edits (is_dirty): its pixels
    (image.pixels.foreach_get), written as a float EXR cache file named by their hash;
  - a plain path: `//` resolved by Blender; other relative paths stay relative to
    `graph.base_dir`, which tree_to_graph sets to the .blend file's folder (blend_dir()).
Cache files live in CACHE_FOLDER under bpy.app.tempdir (Blender removes it on exit); the same
content gives the same file, so repeated conversions reuse it, and an edit gives a new one (and
so a new grid and texture downstream, whose caches key by path and modification time).

Heights are data: the values as stored in the file, never colour managed. Files (on disk or
packed) are read by OpenImageIO as stored whatever the image's colour space says, so an
8-bit or 16-bit sRGB-tagged PNG is *not* linearised (Blender's own displacement wants such
images as Non-Color; the setting is left as the user has it). Pixels Blender holds are what it
stores for byte images (bytes / 255, also unlinearised); for float images Blender has turned
them to scene linear on load unless the colour space is Non-Color or linear, so edited float
pixels in sRGB are encoded back to sRGB to give the stored values again, and in any other
non-linear space they are refused with a message (save the image, or use Non-Color).

Pixel rows: Blender's are bottom row first, image files' top row first; cache files are
written top row first, so an image seen from above looks as it does on screen whichever way
it reaches the Graph (top row toward +Y, docs/heightfield.md).
"""
import hashlib
import os
import shutil
import tempfile
import threading
from array import array
from collections import OrderedDict

import bpy

from ...glsl.heightfield import textures as hf_textures  # installs OpenImageIO's reader in sdf_nodes.height_grid
from ...sdf_nodes import CATALOG
from ...sdf_nodes import height_grid
from ..console import log_once, one_line
from . import properties

CACHE_FOLDER = "sdf_raymarch_images"
KEEP_FILES = 32          # cache files kept per session, least recently used removed first
# Colour spaces whose float pixels Blender keeps as they are (no conversion to scene linear).
LINEAR_SPACES = ("Linear Rec.709", "Working Space", "Linear", "scene_linear")
SOURCES = {"MOVIE": "a movie", "SEQUENCE": "an image sequence", "TILED": "a UDIM tile set",
           "VIEWER": "a viewer (render result or compositor) image"}
EXTENSIONS = {"PNG": ".png", "OPEN_EXR": ".exr", "OPEN_EXR_MULTILAYER": ".exr", "TIFF": ".tif",
              "JPEG": ".jpg", "JPEG2000": ".jp2", "TARGA": ".tga", "TARGA_RAW": ".tga", "BMP": ".bmp",
              "HDR": ".hdr", "WEBP": ".webp", "DPX": ".dpx", "CINEON": ".cin", "IRIS": ".rgb"}

_used = OrderedDict()    # cache file path -> None, in order of last use
_probed = {}             # (path, mtime_ns, size) -> problem text or None


# --- which parameters, and their Blender properties --------------------------------------------

def image_params(node_type):
    """The parameters of `node_type` that name an image file: its texture parameter, when that
    is a `path`."""
    name = getattr(node_type, "texture_param", "")
    if not name:
        return ()
    p = node_type.param(name)
    # a mesh grid's file (sampler3D) is data the Mesh Object node makes, not an image
    return (p,) if p.kind == "path" and getattr(node_type, "sampler_type", "sampler2D") == "sampler2D" else ()


def datablock_attr(param):
    """The node attribute of the Image pointer beside the path property of `param`."""
    return properties.attr_name(param) + "_datablock"


def node_properties(node_type, update=None):
    """{attribute: PointerProperty} to add to the node class of `node_type`."""
    out = {}
    for p in image_params(node_type):
        kw = {"update": update} if update is not None else {}
        out[datablock_attr(p)] = bpy.props.PointerProperty(
            type=bpy.types.Image, name=properties.ui_name(p.name),
            description=(p.doc or "image") + " (an image datablock: on disk, packed, generated or "
                        "painted; read as stored values, not colour managed)", **kw)
    return out


def image_of(node, param):
    image = getattr(node, datablock_attr(param), None)
    if image is None:
        return None
    # An evaluated tree points at evaluated copies; pixels, packed data and the dirty flag
    # belong to the original.
    return getattr(image, "original", None) or image


# --- drawing ----------------------------------------------------------------------------------

def draw(node, layout, param, full=False):
    attr = datablock_attr(param)
    col = layout.column(align=True)
    col.template_ID(node, attr, new="image.new", open="image.open")
    image = getattr(node, attr)
    if image is None:
        if getattr(node, properties.attr_name(param)):
            # A file path set by a script or an older version; Open turns it into an image.
            col.prop(node, properties.attr_name(param))
        return
    if full:
        col.label(text=describe(image), icon="IMAGE_DATA")
        col.label(text="Heights: stored values, no colour management", icon="INFO")


def describe(image):
    try:
        w, h = image.size
    except Exception:
        w = h = 0
    where = ("packed" if image.packed_file is not None else
             "generated" if image.source == "GENERATED" else image.source.lower())
    if image.is_dirty:
        where += ", unsaved edits"
    return f"{w} x {h}, {where}" if w and h else f"no pixels ({where})"


# --- Blender -> Graph ---------------------------------------------------------------------------

def blend_dir():
    """The folder Blender's `//` stands for: the saved .blend file's, or None (not saved)."""
    if not bpy.data.filepath:
        return None
    return os.path.normpath(bpy.path.abspath("//"))


def param_value(node, param):
    """(value for the Graph's `param`, [problems]) of a node whose param names an image file.
    A value of "" comes with a problem that says why (NodeMap.superseded drops the validator's
    "no image file is set" that follows from it)."""
    image = image_of(node, param)
    if image is None:
        value = properties.read(node, param)
        if value.startswith("//"):
            value = bpy.path.abspath(value)
        problems = []
        if value:
            m = probe(height_grid.resolve_path(value, blend_dir()))
            if m:
                problems.append(f"image {value} {m}")
        return value, problems
    try:
        return image_file(image)
    except Exception as e:  # an unwritable cache folder, a failed write: on the node, not raised
        log_once(f"reading image '{image.name}'")
        return "", [f"image '{image.name}' cannot be read ({type(e).__name__}: {e})"]


def image_file(image):
    """(absolute path of a file holding the image's heights, [problems])."""
    name = image.name
    what = SOURCES.get(image.source)
    if what:
        return "", [f"image '{name}' is {what}; a heightfield takes one still image"]
    if image.is_dirty or image.source == "GENERATED":
        return _pixels_file(image)
    if image.packed_file is not None:
        return _packed_file(image)
    if not image.filepath:
        return "", [f"image '{name}' has no file and no pixels"]
    path = os.path.normpath(bpy.path.abspath(image.filepath, library=image.library))
    m = probe(path)
    # A missing or empty file comes back from graph.validate(), naming the path.
    return path, ([f"image '{name}' ({path}) {m}"] if m else [])


def _packed_file(image):
    data = image.packed_file.data
    if not data:
        return "", [f"image '{image.name}' is packed without data"]
    path = _cache_path(image, hashlib.sha1(data).hexdigest()[:24], _extension(image))
    if not os.path.isfile(path):
        _write_atomic(path, lambda tmp: _write_bytes(tmp, data))
    m = probe(path)
    return path, ([f"image '{image.name}': its packed data {m}"] if m else [])


def _extension(image):
    ext = os.path.splitext(image.filepath)[1].lower()
    return ext or EXTENSIONS.get(image.file_format, ".img")


def _write_bytes(path, data):
    with open(path, "wb") as f:
        f.write(data)


def pixel_encoding(image):
    """How to turn the image's pixels back into stored values: "raw" (they are), "srgb"
    (float pixels Blender linearised from sRGB), or None (a space that cannot be undone here)."""
    if not image.is_float:
        return "raw"
    cs = image.colorspace_settings
    if cs.is_data or cs.name in LINEAR_SPACES:
        return "raw"
    if cs.name == "sRGB":
        return "srgb"
    return None


def _pixels_file(image):
    name = image.name
    w, h = image.size
    if w * h == 0:
        return "", [f"image '{name}' has no pixels (Blender could not load it)"]
    if w * h > height_grid.MAX_TEXELS:
        return "", [f"image '{name}' is {w}x{h}: a heightfield takes at most {height_grid.MAX_TEXELS} "
                    "texels (4096x4096); scale the image down"]
    encoding = pixel_encoding(image)
    if encoding is None:
        return "", [f"image '{name}' has unsaved edits held as scene-linear floats from colour space "
                    f"'{image.colorspace_settings.name}', which cannot be read back as stored "
                    "heights: save the image, or use Non-Color"]
    nc = image.channels
    n = len(image.pixels)
    if n != w * h * nc or nc < 1:
        return "", [f"image '{name}' holds {n} values, not {w}x{h}x{nc}"]
    # Every conversion reads and hashes the pixels (Blender tells of no pixel edit): about 15 ms
    # for 1024 x 1024 RGBA, 100 ms for 2048 x 2048; writing a file only when they changed.
    px = array("f", [0.0]) * n
    image.pixels.foreach_get(px)
    digest = hashlib.sha1(px)
    digest.update(f"{w}x{h}x{nc}:{encoding}".encode())
    path = _cache_path(image, digest.hexdigest()[:24], ".exr")
    if not os.path.isfile(path):
        if encoding == "srgb":
            encode_srgb(px, nc)
        _write_atomic(path, lambda tmp: write_exr(tmp, w, h, nc, px))
    return path, []


def _srgb(v):
    if v < 0.0:
        return -_srgb(-v)
    return 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1.0 / 2.4) - 0.055


def encode_srgb(px, nc):
    """Linear -> sRGB-encoded values in place, colour channels only (alpha stays linear)."""
    colour = nc if nc in (1, 3) else nc - 1  # 2 and 4 channels end with alpha
    for c in range(colour):
        px[c::nc] = array("f", map(_srgb, px[c::nc]))


def write_exr(path, w, h, nc, px):
    """A float EXR of Blender pixels (bottom row first), written top row first as files are."""
    oiio = hf_textures.oiio
    if oiio is None:
        raise RuntimeError("writing an image's pixels needs OpenImageIO")
    row = w * nc
    flipped = array("f")
    for r in range(h - 1, -1, -1):
        flipped.extend(px[r * row:(r + 1) * row])
    spec = oiio.ImageSpec(w, h, nc, oiio.FLOAT)
    spec.attribute("compression", "zip")
    if nc in (2, 4):
        spec.alpha_channel = nc - 1
    out = oiio.ImageOutput.create(path)
    if out is None:
        raise RuntimeError(oiio.geterror())
    try:
        if not out.open(path, spec) or not out.write_image(flipped):
            raise RuntimeError(out.geterror())
    finally:
        out.close()


def _cache_dir():
    base = bpy.app.tempdir or tempfile.gettempdir()
    path = os.path.join(base, CACHE_FOLDER)
    os.makedirs(path, exist_ok=True)
    return path


def in_cache(path):
    base = os.path.join(os.path.normpath(bpy.app.tempdir or tempfile.gettempdir()), CACHE_FOLDER)
    return os.path.normpath(path).startswith(base + os.sep)


def _cache_path(image, digest, ext):
    stem = bpy.path.clean_name(os.path.splitext(image.name)[0])[:40] or "image"
    path = os.path.join(_cache_dir(), f"{stem}-{digest}{ext}")
    _used.pop(path, None)
    _used[path] = None
    return path


def _write_atomic(path, write):
    """Write through a temporary name in the same folder, then rename: a renderer reading the
    cache file never sees half of it."""
    stem, ext = os.path.splitext(path)
    tmp = f"{stem}.part{os.getpid()}-{threading.get_ident()}{ext}"  # a render thread may write too
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    _prune()


def _prune():
    while len(_used) > KEEP_FILES:
        old, _ = _used.popitem(last=False)
        try:
            os.remove(old)
        except OSError:
            pass


# --- reading files ------------------------------------------------------------------------------

def probe(path):
    """What keeps OpenImageIO from reading the image file at `path` (its format, its header,
    its size), or None; None too for a missing or empty file, which graph.validate() reports.
    Decoding errors in the pixels (a truncated file) show when the heights are loaded."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    if st.st_size == 0 or not os.path.isfile(path):
        return None
    key = (path, st.st_mtime_ns, st.st_size)
    if key not in _probed:
        if len(_probed) > 256:
            _probed.clear()
        _probed[key] = _probe(path)
    return _probed[key]


def _probe(path):
    oiio = hf_textures.oiio
    if oiio is None:
        return None  # the render says what it needs
    inp = oiio.ImageInput.open(path)
    if inp is None:
        err = hf_textures.first_line(oiio.geterror())
        if "format reader" in err:
            return "is not in an image format a heightfield reads (PNG, TIFF, EXR, ...)"
        return f"cannot be read ({err})"
    try:
        spec = inp.spec()
        w, h = spec.width, spec.height
    finally:
        inp.close()
    if w <= 0 or h <= 0 or spec.nchannels <= 0:
        return f"has no pixels ({w}x{h}, {spec.nchannels} channels)"
    if w * h > height_grid.MAX_TEXELS or max(w, h) > hf_textures.MAX_SIDE:
        return (f"is {w}x{h}: a heightfield takes at most {height_grid.MAX_TEXELS} texels (4096x4096) "
                f"and {hf_textures.MAX_SIDE} per side; scale the image down")
    return None


# --- scene files ------------------------------------------------------------------------------

def export_paths(graph, node_map, json_path):
    """Make the graph's image paths loadable from `json_path`: files on disk become paths
    relative to its folder (absolute where none exists, another drive), cache files (packed,
    generated, edited images) are copied next to it, named after the image. Sets graph.base_dir
    to that folder. Returns [message] for what could not be done."""
    folder = os.path.dirname(os.path.abspath(json_path))
    messages = []
    for gid, gnode in graph.nodes.items():
        t = CATALOG.get(gnode.type)
        for p in image_params(t) if t else ():
            value = gnode.params.get(p.name)
            if not isinstance(value, str) or not value:
                continue
            src = height_grid.resolve_path(value, graph.base_dir)
            if in_cache(src):
                image = image_of(node_map.get(gid), p) if node_map.get(gid) is not None else None
                try:
                    src = place_copy(folder, export_name(image, src), src)
                except OSError as e:
                    messages.append(f"node '{gid}': could not write its image next to the scene file "
                                    f"({e.strerror or e})")
                    continue
            gnode.params[p.name] = relative_path(src, folder)
    graph.base_dir = folder
    return messages


def relative_path(path, folder):
    try:
        rel = os.path.relpath(path, folder)
    except ValueError:  # another drive
        return path
    return rel.replace(os.sep, "/")


def export_name(image, cache_path):
    ext = os.path.splitext(cache_path)[1]
    if image is not None:
        base = os.path.basename(bpy.path.abspath(image.filepath)) if image.filepath else image.name
        stem = bpy.path.clean_name(os.path.splitext(base)[0]) or "image"
    else:
        stem = os.path.basename(cache_path).rsplit("-", 1)[0] or "image"
    return stem + ext


def _same_file(a, b):
    try:
        if os.path.getsize(a) != os.path.getsize(b):
            return False
        with open(a, "rb") as fa, open(b, "rb") as fb:
            while True:
                x, y = fa.read(1 << 20), fb.read(1 << 20)
                if x != y:
                    return False
                if not x:
                    return True
    except OSError:
        return False


def place_copy(folder, name, src):
    """Copy `src` into `folder` as `name`, or as name-2, name-3... where a different file
    already has the name (a file with the same bytes is used as it is). Returns the path."""
    stem, ext = os.path.splitext(name)
    n = 1
    while True:
        dst = os.path.join(folder, name if n == 1 else f"{stem}-{n}{ext}")
        if not os.path.exists(dst):
            shutil.copyfile(src, dst)
            return dst
        if _same_file(src, dst):
            return dst
        n += 1


def import_value(node, param, value, base_dir):
    """Set an image param of a node built from a scene file: an existing file becomes an Image
    datablock (one already loaded from that file is reused); a missing one stays a path, resolved
    to where it was looked for, so the node shows that it is missing. Returns [message]."""
    if not isinstance(value, str) or not value:
        properties.write(node, param, value)
        return []
    path = height_grid.resolve_path(value, base_dir)
    if os.path.isfile(path):
        try:
            image = bpy.data.images.load(path, check_existing=True)
        except RuntimeError as e:
            properties.write(node, param, path)
            return [f"Blender cannot load image {path} ({one_line(e)})"]
        setattr(node, datablock_attr(param), image)
        return []
    properties.write(node, param, path)
    return []

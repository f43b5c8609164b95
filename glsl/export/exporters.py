"""GLSL exports of a scene: a library snippet, a Shadertoy image shader, a WebGL 2 fragment
shader and a self-contained HTML viewer.

    export(graph, fmt, **options) -> str
    export_files(graph, fmt, name="scene", **options) -> Export(text, files)

are what `python -m glsl export` and the Blender operator call (export_files also returns the
files to write beside the text: the Shadertoy export's channel images). Every format is assembled from
the same pieces as the renderer's shader, never a hand-made copy of them:

  the scene        glsl/scene/codegen.py: map() and mapMaterial() with only the library functions used
  the settings     glsl/render/render_settings.glsl and the camera uniforms of glsl/export/camera.glsl,
                   as uniforms (WebGL) or folded into constants (Shadertoy has no custom
                   uniforms), valued by renderer.shading_uniforms() and camera.lens()
  the shading      glsl/render/raymarch.glsl, the renderer's own sphere tracer and shading
  the entry point  glsl/export/main_shadertoy.glsl or main_webgl.glsl (the renderer's is
                   glsl/render/main_renderer.glsl)

Node ids and labels are user text: they reach the output only inside comments, sanitised by
comment_text(); identifiers come from codegen, which never uses them.

Heightfields (glsl/scene/codegen.py TextureSlot: per node the samplers `heights`, `cones`, `reach`
and the vec4 `hf` of numbers taken from the grid) go into each format as far as it can take
them; docs/heightfield.md ("Exports") says why:

  snippet    the samplers and the vec4 stay uniforms, each with a comment saying what it holds
             (format, size, content) and which function computes it; in constants mode the
             vec4 is folded in. texture_maps() returns the data itself.
  webgl      the same, and the vec4 is in the uniform table (uniforms mode) or folded in.
  html       every map the shader samples travels in the page as float data (zlib, base64),
             uploaded as R32F / RG32F / RGBA32F textures: the grid, and the reach and cone
             maps computed by the renderer's own GPU passes (glsl/heightfield/textures.py Textures) on
             the caller's renderer or a standalone context opened for the export. The page
             draws what the renderer draws.
  shadertoy  a channel per grid: Shadertoy loads images as 8-bit textures and cannot be given
             computed maps, so the export writes each grid (image or function) as a PNG of
             16-bit codes (R high byte, G low byte; glsl/export/heightfield_channels.glsl decodes
             them), to upload as that channel: export_files() returns it as
             NAME_channelK.png beside the shader. The distance is the plain bound (no reach
             map), cone methods fall back to `sphere`, and the grid's numbers (the Lipschitz
             scale, lowest and highest value) are folded in as constants. More than four grids
             is an ExportError.

Mesh grids (a sampler3D `grid` and two vec4s per node, docs/mesh-object.md) go the same way:
the snippet and the WebGL shader say what to bind, texture_maps() gives the grid's own floats
as a 3D TextureMap, the HTML page uploads it as an R32F TEXTURE_3D, and Shadertoy, which has no
user 3D textures, refuses them in one line.
"""
import base64
import html as htmllib
import json
import math
import re
import struct
import sys
import zlib
from array import array
from dataclasses import dataclass, field

from ..heightfield import textures as hf_textures
from ..render import camera as camera_mod
from ..render import renderer as renderer_mod
from ..scene import codegen, library

height_grid = hf_textures.height_grid
CATALOG = codegen.CATALOG

FORMATS = ("snippet", "shadertoy", "webgl", "html")
SHADERTOY_CHANNELS = 4
# The Shadertoy channel images hold 16-bit codes of the grid's values over 0..1.
CODE_MAX = 65535
# Float maps embedded in the HTML page are deflated: a reach map (distances capped at 16
# spacings, mostly 16 or 0) shrinks about ten times, a grid or cone map by a fifth or more.
DEFLATE_LEVEL = 6
# What each heightfield sampler holds, for the comments of the snippet and WebGL exports.
MAP_FORMATS = {"heights": ("R32F", 1), "cones": ("RG32F", 2), "reach": ("RGBA32F", 4)}

# Settings that bound loops. With constant bounds, some WebGL back ends (ANGLE on Direct3D)
# unroll the loops, nested, into enormous shaders that take minutes to compile or fail;
# Shadertoy authors add min(iFrame, 0), which is 0 but unknown at compile time.
LOOP_COUNTS = ("uMaxSteps", "uAoSamples", "uSamples")
SHADERTOY_LOOP_GUARD = "min(iFrame, 0)"

# `uniform TYPE NAME;` or `uniform TYPE NAME[SIZE];` (SIZE a number or a #define), and the rest of the line
_DECL = re.compile(r"^uniform\s+(int|float|vec2|vec3|mat3|mat4)\s+(\w+)\s*(\[\w+\])?\s*;(.*)$", re.M)
_SAMPLER = re.compile(r"^uniform\s+sampler2D\s+(\w+)\s*;[^\n]*\n?", re.M)


class ExportError(Exception):
    """An export problem for the user: str() is one readable line."""


@dataclass
class Export:
    """An export's text and the files that go beside it: {file name: bytes} (the Shadertoy
    export's channel images; empty for the other formats)."""
    text: str
    files: dict = field(default_factory=dict)


@dataclass
class Heightfield:
    """A heightfield node of the exported code: its resolved parameters, its grid and its
    texture slots by role (heights, cones, reach, hf)."""
    node: str
    params: object
    grid: object
    slots: dict

    @property
    def info(self):
        """The vec4 `hf` the renderer sets (glsl/heightfield/textures.py Textures.bind)."""
        return tuple(float(x) for x in self.grid.info(self.params.size, self.params.height))

    @property
    def rho(self):
        dx, dy = self.grid.spacing(self.params.size)
        return dx / dy

    @property
    def relaxed(self):
        """True or False: which cone map the method reads; None when it reads none."""
        return hf_textures.CONE_METHODS.get(self.params.method)


@dataclass
class TextureMap:
    """A float texture the exported shader samples, as the renderer uploads it: rows bottom
    first, `components` floats per texel (1 R32F, 2 RG32F, 4 RGBA32F), and for a 3D texture
    its slices one after the other."""
    names: list         # the sampler uniforms that read it
    width: int
    height: int
    components: int
    data: array         # array('f'), width * height * depth * components
    depth: int = 0      # a 3D texture's (a mesh grid's, x fastest, then y, then z); 0: a 2D one


def export(graph, fmt, **options):
    """The scene as text in format fmt (one of FORMATS). Options:
      snippet    params="uniforms"|"constants", material=True
      shadertoy  params="constants" (the only choice: parameters and settings are constants)
      webgl      params="uniforms"|"constants"
      html       params="constants"|"uniforms", title="...", renderer=None (a glsl Renderer
                 to compute heightfield maps on; default: a standalone context, opened only
                 for a scene with heightfields)
    and for every format root=None (export the subtree of that node) and base_dir (the folder
    relative image paths start from; default graph.base_dir, which Graph.load sets to the
    scene file's folder), and for the formats that render, width/height: the image the camera
    frames when the scene has no camera section (default: the scene's render resolution).
    Raises sdf_nodes.SceneError for an invalid graph and ExportError for what cannot be
    exported; both print as one line. A Shadertoy export of a heightfield refers to channel
    images that only export_files() returns."""
    return export_files(graph, fmt, **options).text


def export_files(graph, fmt, name="scene", **options):
    """export()'s text and the files to write beside it, as an Export. name: the stem of
    those files (the CLI passes the output file's: -o terrain.glsl -> terrain_channel0.png)."""
    if fmt not in FORMATS:
        raise ExportError(f"unknown export format {fmt!r}: choose {', '.join(FORMATS)}")
    allowed = _OPTIONS[fmt]
    for option in options:
        if option not in allowed:
            raise ExportError(f"option {option!r} does not apply to the {fmt} export "
                              f"(it takes {', '.join(sorted(allowed))})")
    base_dir = options.pop("base_dir", None)
    if base_dir is not None and base_dir != graph.base_dir:
        graph = graph.copy()
        graph.base_dir = base_dir
    graph.check()
    _refuse_mesh_grids(graph, fmt, options.get("root"))
    if fmt == "shadertoy":
        return shadertoy_files(graph, name=name, **options)
    return Export(_EXPORTERS[fmt](graph, **options))


def _refuse_mesh_grids(graph, fmt, root=None):
    """Mesh grids are 3D textures, which Shadertoy does not give its users (docs/mesh-object.md,
    "Exports"): one line naming the node."""
    for node_id in graph.reachable(root):
        if graph.nodes[node_id].type != "mesh_grid":
            continue
        who = f"node {hf_textures.sdf_nodes.errors.node_name(node_id)} (a mesh grid)"
        if fmt == "shadertoy":
            raise ExportError(f"{who}: Shadertoy has no 3D textures to give a mesh grid; export it as "
                              "a scene file (.json with its .sdfgrid) or render it instead")
        # the snippet says what to bind (_mesh_grid_lines); WebGL 2 and the page carry it


# --- the pieces ----------------------------------------------------------------------------------


def comment_text(text, limit=60):
    """User text made safe for a GLSL // comment (and for HTML and JS around it): printable
    ASCII only, no backslash (a line continuation would swallow the next line), no comment
    delimiters, cut to limit characters."""
    out = "".join(c if " " <= c <= "~" and c not in "\\`<>&" else "?" for c in str(text))
    out = out.replace("*/", "*?").replace("/*", "?*")
    return out if len(out) <= limit else out[:limit - 3] + "..."


def glsl_literal(glsl_type, value):
    """A GLSL constant expression for value (a number or a flat tuple, matrices column-major)."""
    vals = value if isinstance(value, (tuple, list)) else (value,)
    if glsl_type == "int":
        return str(int(vals[0]))

    def f(x):
        x = float(x)
        if not math.isfinite(x):
            raise ExportError(f"cannot write {x} as a GLSL constant")
        s = repr(x)
        return s if ("." in s or "e" in s) else s + ".0"
    if glsl_type == "float":
        return f(vals[0])
    return f"{glsl_type}({', '.join(f(x) for x in vals)})"


def _declarations(text):
    """(name, type, whether it is an array) of every uniform declaration of text."""
    return [(m.group(2), m.group(1), bool(m.group(3))) for m in _DECL.finditer(text)]


def _declared(glsl_type, name, value, is_array):
    """`TYPE NAME = value` for a constant's declaration, or for an array (value: one value per
    element) `TYPE NAME[n] = TYPE[n](...)`."""
    if not is_array:
        return f"{glsl_type} {name} = {glsl_literal(glsl_type, value)}"
    n = len(value)
    return f"{glsl_type} {name}[{n}] = {glsl_type}[{n}]({', '.join(glsl_literal(glsl_type, v) for v in value)})"


def _flat(value, is_array):
    """A uniform's value as the flat list of numbers WebGL's uniform*v calls take."""
    items = value if is_array else [value]
    return [x for v in items for x in (v if isinstance(v, (tuple, list)) else [v])]


def _fold(text, values, loop_guard=None):
    """Every `uniform TYPE NAME;` line of text as `const TYPE NAME = value;` (comments kept;
    an array's as `const TYPE NAME[n] = TYPE[n](...);`). Names in LOOP_COUNTS become
    `#define NAME (value + loop_guard)` instead when a guard is given: an expression the
    compiler cannot fold, so it keeps the loops they bound as loops."""
    def sub(m):
        gtype, name, is_array, rest = m.group(1), m.group(2), bool(m.group(3)), m.group(4)
        if loop_guard and name in LOOP_COUNTS:
            return f"#define {name} ({glsl_literal(gtype, values[name])} + {loop_guard}){rest}"
        return f"const {_declared(gtype, name, values[name], is_array)};{rest}"
    return _DECL.sub(sub, text)


def _fold_vec4(source, values):
    """codegen's `uniform vec4 NAME;` lines of texture-derived numbers as constants."""
    for name, value in values.items():
        line = f"uniform vec4 {name};"
        assert source.count(line) == 1, line
        source = source.replace(line, f"const vec4 {name} = {glsl_literal('vec4', value)};")
    return source


def _frame(graph, width=None, height=None):
    """The render settings, the camera (as the renderer's matrices and as the exports' Lens)
    and the values of every settings uniform, for the image the scene says it renders."""
    try:
        s, warnings = renderer_mod.render_settings(graph)
        res = s["resolution"]
        w = int(width or res[0] or 640)
        h = int(height or res[1] or 360)
        if w <= 0 or h <= 0:
            raise ExportError(f"image size must be positive, got {w}x{h}")
        cam = renderer_mod.scene_camera(graph, w, h)
    except renderer_mod.RenderError as e:
        raise ExportError(str(e)) from None
    # The exports' camera (lib/export_camera.glsl) is a pinhole perspective or orthographic one
    # that fits any canvas; panoramas and depth of field are the renderer's alone.
    if cam.panorama is not None:
        raise ExportError("the exports draw perspective and orthographic cameras only: this scene's "
                          "camera is panoramic (render it with python -m glsl render or in Blender)")
    if cam.aperture is not None:
        warnings = warnings + ["the camera's depth of field is not drawn by the exports: they show it in focus"]
    lens = camera_mod.lens(graph.sections.get("camera"), w, h, graph.focus_bounds())
    values = renderer_mod.shading_uniforms(s, graph, cam)
    values.update({
        "uCamLocation": lens.location,
        "uCamRotation": lens.rotation,
        "uCamPivot": lens.pivot,
        "uCamOrtho": int(lens.ortho),
        "uCamScale": lens.scale,
        "uCamFit": lens.fit,
        "uCamShift": lens.shift,
        "uCamClip": lens.clip,
    })
    return s, warnings, (w, h), values


def _scene_lines(graph, compiled):
    """Comment lines that say where each parameter came from (node ids sanitised)."""
    types = {n: graph.nodes[n].type for n in compiled.nodes}
    lines = ["// Nodes, in the order the code reaches them: "
             + ", ".join(f"{comment_text(n, 24)} ({types[n]})" for n in compiled.nodes[:12])
             + (f" and {len(compiled.nodes) - 12} more" if len(compiled.nodes) > 12 else "")]
    return lines


def _uniform_lines(compiled):
    lines = []
    for u in compiled.uniforms:
        if u.length:  # an array (a Curve's segments: ax, ay, bx, by each)
            rows = ", ".join(glsl_literal(u.glsl_type, u.value[4 * k:4 * k + 4]) for k in range(u.length))
            lines.append(f"//   {u.glsl_type} {u.name}[{u.length}] = {u.glsl_type}[{u.length}]({rows});"
                         f"  node {comment_text(u.node, 24)}, {u.param}")
            continue
        lines.append(f"//   {u.glsl_type} {u.name} = {glsl_literal(u.glsl_type, u.value)};"
                     f"  node {comment_text(u.node, 24)}, {u.param}")
    return lines


def _scene_code(graph, root, params, material=True):
    if params not in ("uniforms", "constants"):
        raise ExportError(f"params must be uniforms or constants, not {params!r}")
    return codegen.generate(graph, root, params=params, material=material)


def _settings_comment(s, warnings, size, graph):
    camera = "the scene's camera" if graph.sections.get("camera") is not None else \
        f"a camera framing the scene (as the renderer frames it for {size[0]}x{size[1]})"
    line = (f"// Render settings: {s['max_steps']} steps, epsilon {s['epsilon']:g}"
            f"{' (relative)' if s['epsilon_relative'] else ''}, AO {'on' if s['ao'] else 'off'}, "
            f"{s['shadows']} shadows, {s['samples']} sample(s) per pixel, view {s['view']}; {camera}.")
    return "\n".join([line] + [f"// Note: {comment_text(w, 100)}." for w in warnings])


# --- heightfields --------------------------------------------------------------------------------


def heightfields(graph, compiled):
    """The Heightfield of every node whose textures the compiled code samples, in slot order.
    Grids come from sdf_nodes.height_grid (cached by content), relative images from
    graph.base_dir."""
    by_node = {}
    for slot in compiled.textures:
        by_node.setdefault(slot.node, {})[slot.role] = slot
    out = []
    for node_id, slots in by_node.items():
        node = graph.nodes[node_id]
        if node.type == "mesh_grid":
            continue  # its 3D texture: _mesh_grid_lines (the snippet; the others refuse it)
        if node.type != "heightfield":
            raise ExportError(f"node {comment_text(node_id, 24)}: the exports do not know the "
                              f"textures of node type {node.type}")
        P = graph.resolved(node_id)  # constant links folded in
        out.append(Heightfield(node_id, P, height_grid.grid_for(P, graph.base_dir, node_id), slots))
    return out


def _mesh_grids(graph, compiled):
    """(node id, MeshGrid, {role: TextureSlot}) of every mesh grid the compiled code samples."""
    by_node = {}
    for slot in compiled.textures:
        if graph.nodes[slot.node].type == "mesh_grid":
            by_node.setdefault(slot.node, {})[slot.role] = slot
    out = []
    for node_id, slots in by_node.items():
        P = CATALOG["mesh_grid"].resolve(graph.nodes[node_id].params)
        out.append((node_id, hf_textures.mesh_grid.grid_for(P, graph.base_dir, node_id), slots, P.grid))
    return out


def _mesh_grid_lines(grids, folded):
    """What the snippet's reader binds for each mesh grid (docs/mesh-object.md)."""
    lines = []
    for node_id, grid, slots, path in grids:
        nx, ny, nz = grid.size
        lines.append(f"// Node {comment_text(node_id, 24)} (mesh grid): bind {slots['grid'].name} to an R32F "
                     f"3D texture of {nx}x{ny}x{nz}")
        lines.append(f"//   floats from {comment_text(path, 60)} (.sdfgrid: x fastest, then y, then z, after "
                     "12 bytes and the JSON header; docs/mesh-object.md);")
        lines.append("//   read with texelFetch only (trilinear in the code), so no filtering is needed"
                     " (GLSL ES: `precision highp sampler3D;`).")
        if not folded:
            for role, value in grid.uniforms().items():
                lines.append(f"//   {slots[role].name} = vec4({', '.join(f'{v:.9g}' for v in value)})")
    return lines


def _source_text(h, limit=60):
    P = h.params
    if P.source == "image":
        return f"the image {comment_text(P.image, limit)}, {P.channel}"
    return (f"{P.source} (frequency {P.frequency:g}, {P.octaves} octaves, gain {P.gain:g}, "
            f"seed {P.seed}) sampled in Python")


def _texture_lines(hfs, folded):
    """Comments for the snippet and WebGL exports: what to bind to each sampler, and the vec4."""
    if not hfs:
        return []
    lines = [
        "// Heightfield textures (uniforms in every mode): bind each sampler to a float texture,",
        "// rows bottom first (row 0 is the -Y edge of the extent), filter NEAREST without mipmaps",
        "// (the code reads texelFetch only, so float textures need no filtering extension). The",
        "// html export embeds them all; glsl.export.exporters.texture_maps(graph) returns them as arrays.",
    ]
    for h in hfs:
        g, P = h.grid, h.params
        size = f"{g.width}x{g.height}"
        lines.append(f"// Node {comment_text(h.node, 24)} (heightfield, method {P.method}): "
                     f"a {size} grid from {_source_text(h, 40)}.")
        for role, slot in h.slots.items():
            if role == "heights":
                what = (f"R32F {size}: the grid's values (8 and 16 bit images scaled to 0..1, "
                        f"floats as stored); sdf_nodes.height_grid.grid_for(...).values")
            elif role == "cones" and h.relaxed is None:
                what = f"not read by method {P.method}: bind the heights texture (any will do)"
            elif role == "cones":
                what = (f"RG32F {size}: the {'relaxed ' if h.relaxed else ''}cone map (cone ratio in "
                        f"spacings per value, value), glsl.heightfield.textures.Textures.cones(grid, "
                        f"{h.relaxed}): GPU pass glsl/heightfield/cones.glsl")
            elif role == "reach":
                what = (f"RGBA32F {size}: per grid point the distances in spacings to cells steeper "
                        f"than L/2, L/4, L/8, L/16, HeightGrid.reach(dx/dy = {h.rho!r})")
            elif role == "hf":
                how = "folded in below as a constant" if folded else f"set it to {glsl_literal('vec4', h.info)}"
                what = (f"(1/sqrt(1+L^2), lowest value, highest value, cone scale) of the grid, "
                        f"HeightGrid.info(size, height): {how}")
            else:
                raise ExportError(f"node {comment_text(h.node, 24)}: unknown texture role {role}")
            lines.append(f"//   {slot.glsl_type} {slot.name}: {what}")
    return lines


def _ray_hook_lines(compiled):
    if not compiled.ray_nodes:
        return []
    return ["// Ray hooks: sdfRayBegin(ro, rd, tMax) before marching a camera ray runs the",
            "// heightfields' own search (cone stepping, bisection) once, sdfRayEnd() after it;",
            "// until then map() steps along that ray straight to the surface. Without them map()",
            "// is the plain distance bound, correct but slower to march."]


def _float_bytes(data):
    """array('f') as little-endian float32 bytes (Float32Array on every browser platform)."""
    if sys.byteorder == "big":
        data = array("f", data)
        data.byteswap()
    return data.tobytes()


def texture_maps(graph, root=None, renderer=None, compiled=None):
    """The float textures the exported shader samples, as the renderer uploads them: per
    heightfield its grid, its reach map and its cone map (when the method reads one). The maps
    come from glsl/heightfield/textures.py's Textures, the renderer's own GPU passes, on `renderer`
    (a glsl Renderer) or a standalone context opened for the call. Samplers that read the same
    content share a TextureMap; a method without cone map reads the grid in its cones slot,
    as the renderer binds it."""
    compiled = compiled or codegen.generate(graph, root, params="constants")
    hfs = heightfields(graph, compiled)
    # Mesh grids go as they are: a 3D texture of the grid's own values (no GPU pass).
    grids = [TextureMap([slots["grid"].name], *grid.size[:2], 1, array("f", grid.values), grid.size[2])
             for _, grid, slots, _ in _mesh_grids(graph, compiled)]
    if not hfs:
        return grids
    own = None
    if renderer is None:
        try:
            renderer = own = renderer_mod.Renderer()
        except renderer_mod.RenderError as e:
            raise ExportError(f"node {comment_text(hfs[0].node, 24)}: its heightfield maps are "
                              f"computed on the GPU, and {e}") from None
    ctx = renderer.current()
    textures = hf_textures.Textures(ctx)
    maps = {}

    def add(key, name, make):
        if key not in maps:
            maps[key] = make()
        maps[key].names.append(name)
    try:
        for h in hfs:
            g = h.grid
            for role, slot in h.slots.items():
                if slot.glsl_type != "sampler2D":
                    continue
                if role == "reach":
                    add(("reach", g.key, h.rho), slot.name, lambda: TextureMap(
                        [], g.width, g.height, 4, textures.reach_values(g, h.rho)))
                elif role == "cones" and h.relaxed is not None:
                    add(("cones", g.key, h.relaxed), slot.name, lambda: TextureMap(
                        [], g.width, g.height, 2, _read_floats(textures.cones(g, h.relaxed))))
                else:  # heights, and the cones slot of a method that reads no cone map
                    add(("heights", g.key), slot.name, lambda: TextureMap(
                        [], g.width, g.height, 1, array("f", g.values)))
    finally:
        textures.release()
        if own is not None:
            own.release()
    return list(maps.values()) + grids


def _read_floats(tex):
    data = array("f")
    data.frombytes(tex.read())
    return data


# --- Shadertoy channel images --------------------------------------------------------------------


def png_rgb8(width, height, rows):
    """A PNG (8-bit RGB, no colour chunks: loaders take the bytes as they are) of rows given
    top row first, each 3 * width bytes. Standard library only."""
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    raw = b"".join(b"\x00" + bytes(r) for r in rows)  # filter type 0 on every row
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


@dataclass
class _Channel:
    index: int
    file: str
    key: tuple          # the source grid's content key
    grid: object        # the grid as the shader decodes it (16-bit codes over lo..hi)
    lo: float
    hi: float
    png: bytes


def _channel_for(grid, index, file):
    """The channel image of a grid: values over lo..hi (0..1 for every 8 and 16 bit image and
    function source, where the codes are exact; else the grid's own range) as 16-bit codes."""
    lo, hi = 0.0, 1.0
    if grid.vmin < 0.0 or grid.vmax > 1.0:
        lo, hi = grid.vmin, grid.vmax
        if hi <= lo:
            hi = lo + 1.0
    scale = CODE_MAX / (hi - lo)
    codes = [min(max(int(round((v - lo) * scale)), 0), CODE_MAX) for v in grid.values]
    w, h = grid.width, grid.height
    rows = []
    for j in range(h - 1, -1, -1):  # files store the top row (+Y) first
        c = codes[j * w:(j + 1) * w]
        row = bytearray(3 * w)
        row[0::3] = bytes(x >> 8 for x in c)
        row[1::3] = bytes(x & 255 for x in c)
        rows.append(row)
    decoded = height_grid.HeightGrid(w, h, array("f", (x / CODE_MAX for x in codes)), ("shadertoy", grid.key))
    return _Channel(index, file, grid.key, decoded, lo, hi, png_rgb8(w, h, rows))


# --- the formats --------------------------------------------------------------------------------


def snippet(graph, params="uniforms", material=True, root=None):
    compiled = _scene_code(graph, root, params, material)
    hfs = heightfields(graph, compiled)
    grids = _mesh_grids(graph, compiled)
    source = compiled.source
    if params == "constants":
        source = _fold_vec4(source, {h.slots["hf"].name: h.info for h in hfs})
        source = _fold_vec4(source, {slots[role].name: value for _, grid, slots, _ in grids
                                     for role, value in grid.uniforms().items()})
    funcs = "float map(vec3 p)" + (" and vec4 mapMaterial(vec3 p)" if material else "")
    head = [
        f"// SDF Raymarch scene as a GLSL library snippet: {funcs}.",
        "// map() is the signed distance in metres (Blender's world: right-handed, Z up), exact",
        "// or a bound as each node says" + ("; mapMaterial() is (distance, linear RGB albedo)."
                                              if material else "."),
        "// GLSL 330 core, no #version line: paste it into a shader of your own (for GLSL ES 3.00",
        "// put `precision highp float;` and `precision highp sampler2D;` before it). Only the",
        "// library functions it uses are here.",
        *_scene_lines(graph, compiled),
    ]
    if params == "uniforms" and compiled.uniforms:
        head.append("// Uniforms, with the scene's values (set them from your application):")
        head.extend(_uniform_lines(compiled))
    elif params == "constants":
        head.append("// The scene's parameters are folded into the code as constants.")
    head.extend(_texture_lines(hfs, params == "constants"))
    head.extend(_mesh_grid_lines(grids, params == "constants"))
    head.extend(_ray_hook_lines(compiled))
    return "\n".join(head) + "\n\n" + source


def shadertoy_files(graph, params="constants", root=None, width=None, height=None, name="scene"):
    """The Shadertoy export as an Export: the Image tab's text and its channel images."""
    if params != "constants":
        raise ExportError("Shadertoy has no custom uniforms: its parameters are always constants")
    s, warnings, size, values = _frame(graph, width, height)
    hfs = heightfields(graph, codegen.generate(graph, root, params="constants"))
    # Each grid becomes a channel (one per content, however many nodes read it); the nodes'
    # parameters are changed, in a copy, to what the channel's decoded values need.
    channels, by_key = [], {}
    code_graph = graph.copy() if hfs else graph
    for h in hfs:
        ch = by_key.get(h.grid.key)
        if ch is None:
            if len(channels) == SHADERTOY_CHANNELS:
                raise ExportError(f"the scene has {len({x.grid.key for x in hfs})} heightfield grids and "
                                  f"Shadertoy has {SHADERTOY_CHANNELS} channels: use fewer, or the html export")
            ch = by_key[h.grid.key] = _channel_for(h.grid, len(channels), f"{name}_channel{len(channels)}.png")
            channels.append(ch)
        p = code_graph.nodes[h.node].params
        P = h.params
        p["height"] = P.height * (ch.hi - ch.lo)
        p["offset"] = P.offset + P.height * ch.lo
        if h.relaxed is not None:
            p["method"] = "sphere"
    compiled = _scene_code(code_graph, root, "constants")
    source = compiled.source
    head = [
        "// SDF Raymarch scene for Shadertoy: paste this whole text into the Image tab.",
        "// Drag with the mouse to orbit around the look-at point; let go to return to the",
        "// scene's camera. Everything is in constants (Shadertoy has no custom uniforms); the",
        "// shading is the add-on renderer's own, written out as sRGB as Shadertoy displays it.",
        "// The scene is still: iTime is not used. Inputs used: iResolution, iMouse, iFrame (only",
        "// to keep loop counts from being unrolled)" + "".join(f", iChannel{c.index}" for c in channels) + ".",
        _settings_comment(s, warnings, size, graph),
        *_scene_lines(graph, compiled),
    ]
    defines, folded = [], {}
    code_hfs = heightfields(code_graph, compiled)
    for h, orig in zip(code_hfs, hfs):
        ch = by_key[orig.grid.key]
        for role, slot in h.slots.items():
            if slot.glsl_type == "sampler2D":
                defines.append(f"#define {slot.name} iChannel{ch.index}")
        P = h.params
        folded[h.slots["hf"].name] = tuple(float(x) for x in ch.grid.info(P.size, P.height))
    for ch in channels:
        users = [h for h in hfs if h.grid.key == ch.key]
        head += [f"// iChannel{ch.index}: load {comment_text(ch.file)}, written beside this shader:",
                 f"//   the {ch.grid.width}x{ch.grid.height} grid of node "
                 f"{', '.join(comment_text(h.node, 24) for h in users)} from {_source_text(users[0], 40)},",
                 "//   as 16-bit codes, R the high byte and G the low byte. Channel settings: filter",
                 "//   nearest, wrap clamp, vflip on (the image's top row is the +Y edge), sRGB off."]
    for h, orig in zip(code_hfs, hfs):
        L = math.sqrt(max(1.0 / folded[h.slots["hf"].name][0] ** 2 - 1.0, 0.0))
        fell = (f"; its method {orig.params.method} needs a cone map, so it is `sphere` here"
                if orig.relaxed is not None else "")
        head += [f"// Heightfield {comment_text(h.node, 24)}: the plain distance bound |gap| / sqrt(1 + L^2), "
                 f"L = {L:.4g}{fell}.",
                 "//   The add-on also reads a reach map, computed from the grid, which raises the bound on",
                 "//   gentle ground: AO and soft shadows come out darker here than in its render."]
    source = _fold_vec4(_SAMPLER.sub("", source), folded)
    settings = _fold(renderer_mod.settings_source(), values, SHADERTOY_LOOP_GUARD)
    cam = _fold(library.read("export/camera.glsl"), values)
    parts = ["\n".join(head), "\n".join(defines),
             library.read("export/heightfield_channels.glsl") if channels else "",
             source, settings, library.read("render/raymarch.glsl"), cam, library.read("export/main_shadertoy.glsl")]
    text = "\n\n".join(p.strip("\n") for p in parts if p) + "\n"
    return Export(text, {ch.file: ch.png for ch in channels})


def shadertoy(graph, params="constants", root=None, width=None, height=None):
    return shadertoy_files(graph, params, root, width, height).text


def webgl_program(graph, params="uniforms", root=None, width=None, height=None):
    """The WebGL 2 fragment shader, its uniforms as [(name, type, flat values)] (everything
    but uResolution and uDrag, which the page sets, and the samplers) and its Heightfields."""
    s, warnings, size, values = _frame(graph, width, height)
    compiled = _scene_code(graph, root, params)
    hfs = heightfields(graph, compiled)
    head = [
        "#version 300 es",
        "// SDF Raymarch scene as a WebGL 2 fragment shader (GLSL ES 3.00), drawn by a triangle",
        "// that covers the canvas. The page sets uResolution (canvas pixels) and uDrag (mouse",
        "// drags as fractions of the canvas; 0, 0 shows the scene's camera) and the uniforms",
        "// listed below. Output is sRGB, as the canvas displays it.",
        _settings_comment(s, warnings, size, graph),
        *_scene_lines(graph, compiled),
    ]
    if params == "uniforms" and compiled.uniforms:
        head.append("// Scene parameters (uniforms, with the scene's values):")
        head.extend(_uniform_lines(compiled))
    head.extend(_texture_lines(hfs, params == "constants"))
    grids = _mesh_grids(graph, compiled)
    head.extend(_mesh_grid_lines(grids, params == "constants"))
    settings = renderer_mod.settings_source()
    cam = library.read("export/camera.glsl")
    head.append("// Settings and camera uniforms, with the scene's values:")
    for name, gtype, is_array in _declarations(settings + cam):
        head.append(f"//   {_declared(gtype, name, values[name], is_array)};")
    source = compiled.source
    grid_uniforms = {slots[role].name: value for _, grid, slots, _ in grids for role, value in grid.uniforms().items()}
    if params == "constants":
        source = _fold_vec4(source, {h.slots["hf"].name: h.info for h in hfs})
        source = _fold_vec4(source, grid_uniforms)
    parts = ["\n".join(head), library.read("export/es_precision.glsl"), source, settings,
             library.read("render/raymarch.glsl"), cam, library.read("export/main_webgl.glsl")]
    source = "\n\n".join(p.strip("\n") for p in parts) + "\n"
    table = [(u.name, u.glsl_type, list(u.value)) for u in compiled.uniforms] if params == "uniforms" else []
    if params == "uniforms":
        table += [(h.slots["hf"].name, "vec4", list(h.info)) for h in hfs]
        table += [(name, "vec4", [float(x) for x in value]) for name, value in grid_uniforms.items()]
    for name, gtype, is_array in _declarations(settings + cam):
        table.append((name, gtype, _flat(values[name], is_array)))
    return source, table, (compiled, hfs)


def webgl(graph, params="uniforms", root=None, width=None, height=None):
    return webgl_program(graph, params, root, width, height)[0]


def html(graph, params="constants", root=None, width=None, height=None, title=None, renderer=None):
    # Constants by default: the page never edits parameters, and a large scene's uniforms
    # could pass the 224 vectors WebGL 2 promises a fragment shader (the renderer uses a
    # uniform block for this reason).
    source, table, (compiled, _) = webgl_program(graph, params, root, width, height)
    textures = [{"names": m.names, "width": m.width, "height": m.height, "depth": m.depth, "components": m.components,
                 "data": base64.b64encode(zlib.compress(_float_bytes(m.data), DEFLATE_LEVEL)).decode("ascii")}
                for m in texture_maps(graph, root, renderer, compiled)]
    scene = {"vertex": library.read("export/vertex_webgl.glsl"), "fragment": source,
             "uniforms": table, "textures": textures}
    # Inside <script>, "</script>" or "<!--" in a string would end or derail the element:
    # escape <, > and & as JSON allows (\u003c ...), so no shader text or path can.
    blob = json.dumps(scene, ensure_ascii=True).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    name = "".join(c for c in str(title if title is not None else "SDF Raymarch scene") if c.isprintable())
    fill = {"TITLE": htmllib.escape(name[:200]), "SCENE": blob}
    # One pass, so text filled in is never searched for markers again.
    return re.sub(r"\{\{(TITLE|SCENE)\}\}", lambda m: fill[m.group(1)], library.read("export/viewer.html"))


_EXPORTERS = {"snippet": snippet, "webgl": webgl, "html": html}
_OPTIONS = {
    "snippet": {"params", "material", "root", "base_dir"},
    "shadertoy": {"params", "root", "width", "height", "base_dir"},
    "webgl": {"params", "root", "width", "height", "base_dir"},
    "html": {"params", "root", "width", "height", "title", "base_dir", "renderer"},
}

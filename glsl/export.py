"""GLSL exports of a scene: a library snippet, a Shadertoy image shader, a WebGL 2 fragment
shader and a self-contained HTML viewer.

    export(graph, fmt, **options) -> str

is what `python -m glsl export` and the Blender operator call. Every format is assembled from
the same pieces as the renderer's shader, never a hand-made copy of them:

  the scene        glsl/codegen.py: map() and mapMaterial() with only the library functions used
  the settings     lib/render_settings.glsl and the camera uniforms of lib/export_camera.glsl,
                   as uniforms (WebGL) or folded into constants (Shadertoy has no custom
                   uniforms), valued by renderer.shading_uniforms() and camera.lens()
  the shading      lib/raymarch.glsl, the renderer's own sphere tracer and shading
  the entry point  lib/main_shadertoy.glsl or lib/main_webgl.glsl (the renderer's is
                   lib/main_renderer.glsl)

Node ids and labels are user text: they reach the output only inside comments, sanitised by
comment_text(); identifiers come from codegen, which never uses them.

Textures (heightfield images, a node type still to come): codegen lists them in
Compiled.textures as (sampler name, node id, path parameter) and declares each as
`uniform sampler2D NAME;` on a line of its own. The Shadertoy export binds them to iChannel0..3
(`#define NAME iChannelK`, with a comment saying which image to load into which channel); the
HTML export embeds the image files as data URIs; the WebGL shader lists them in its header.
"""
import base64
import html as htmllib
import json
import math
import os
import re
from dataclasses import dataclass

from . import camera as camera_mod
from . import codegen, library, renderer

FORMATS = ("snippet", "shadertoy", "webgl", "html")
SHADERTOY_CHANNELS = 4
# Browsers decode these in <img>; anything else (EXR, 16-bit TIFF) must be converted first.
IMAGE_TYPES = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".webp": "image/webp"}

# Settings that bound loops. With constant bounds, some WebGL back ends (ANGLE on Direct3D)
# unroll the loops, nested, into enormous shaders that take minutes to compile or fail;
# Shadertoy authors add min(iFrame, 0), which is 0 but unknown at compile time.
LOOP_COUNTS = ("uMaxSteps", "uAoSamples", "uSamples")
SHADERTOY_LOOP_GUARD = "min(iFrame, 0)"

_DECL = re.compile(r"^uniform\s+(int|float|vec2|vec3|mat3|mat4)\s+(\w+)\s*;(.*)$", re.M)
_SAMPLER = re.compile(r"^uniform\s+sampler2D\s+(\w+)\s*;[^\n]*\n?", re.M)


class ExportError(Exception):
    """An export problem for the user: str() is one readable line."""


@dataclass
class Texture:
    sampler: str       # GLSL name in the generated code
    node: str          # node id (user text: comments only, sanitised)
    path: str          # the image file, as the node names it
    file: str          # the image file, resolved against base_dir


def export(graph, fmt, **options):
    """The scene as text in format fmt (one of FORMATS). Options:
      snippet    params="uniforms"|"constants", material=True
      shadertoy  params="constants" (the only choice: parameters and settings are constants)
      webgl      params="uniforms"|"constants"
      html       params="constants"|"uniforms", title="..."
    and for every format root=None (export the subtree of that node), and for the formats that
    render, width/height: the image the camera frames when the scene has no camera section
    (default: the scene's render resolution). base_dir resolves relative image paths.
    Raises sdf_nodes.SceneError for an invalid graph and ExportError for what cannot be
    exported; both print as one line."""
    if fmt not in FORMATS:
        raise ExportError(f"unknown export format {fmt!r}: choose {', '.join(FORMATS)}")
    allowed = _OPTIONS[fmt]
    for name in options:
        if name not in allowed:
            raise ExportError(f"option {name!r} does not apply to the {fmt} export "
                              f"(it takes {', '.join(sorted(allowed))})")
    graph.check()
    return _EXPORTERS[fmt](graph, **options)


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
    return [(m.group(2), m.group(1)) for m in _DECL.finditer(text)]


def _fold(text, values, loop_guard=None):
    """Every `uniform TYPE NAME;` line of text as `const TYPE NAME = value;` (comments kept).
    Names in LOOP_COUNTS become `#define NAME (value + loop_guard)` instead when a guard is
    given: an expression the compiler cannot fold, so it keeps the loops they bound as loops."""
    def sub(m):
        gtype, name, rest = m.group(1), m.group(2), m.group(3)
        if loop_guard and name in LOOP_COUNTS:
            return f"#define {name} ({glsl_literal(gtype, values[name])} + {loop_guard}){rest}"
        return f"const {gtype} {name} = {glsl_literal(gtype, values[name])};{rest}"
    return _DECL.sub(sub, text)


def _frame(graph, width=None, height=None):
    """The render settings, the camera (as the renderer's matrices and as the exports' Lens)
    and the values of every settings uniform, for the image the scene says it renders."""
    try:
        s, warnings = renderer.render_settings(graph)
        res = s["resolution"]
        w = int(width or res[0] or 640)
        h = int(height or res[1] or 360)
        if w <= 0 or h <= 0:
            raise ExportError(f"image size must be positive, got {w}x{h}")
        cam = renderer.scene_camera(graph, w, h)
    except renderer.RenderError as e:
        raise ExportError(str(e)) from None
    lens = camera_mod.lens(graph.sections.get("camera"), w, h, graph.focus_bounds())
    values = renderer.shading_uniforms(s, graph, cam)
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


def _textures(graph, compiled, base_dir):
    out = []
    for sampler, node_id, param in compiled.textures:
        path = str(graph.nodes[node_id].params.get(param, ""))
        file = path if os.path.isabs(path) or not base_dir else os.path.join(base_dir, path)
        out.append(Texture(sampler, node_id, path, file))
    return out


def _scene_lines(graph, compiled):
    """Comment lines that say where each parameter came from (node ids sanitised)."""
    types = {n: graph.nodes[n].type for n in compiled.nodes}
    lines = [f"// Nodes, in the order the code reaches them: "
             + ", ".join(f"{comment_text(n, 24)} ({types[n]})" for n in compiled.nodes[:12])
             + (f" and {len(compiled.nodes) - 12} more" if len(compiled.nodes) > 12 else "")]
    return lines


def _uniform_lines(compiled):
    lines = []
    for u in compiled.uniforms:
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


# --- the formats --------------------------------------------------------------------------------


def snippet(graph, params="uniforms", material=True, root=None):
    compiled = _scene_code(graph, root, params, material)
    funcs = "float map(vec3 p)" + (" and vec4 mapMaterial(vec3 p)" if material else "")
    head = [
        f"// SDF Raymarch scene as a GLSL library snippet: {funcs}.",
        "// map() is the signed distance in metres (Blender's world: right-handed, Z up), exact",
        "// or a bound as each node says" + ("; mapMaterial() is (distance, linear RGB albedo)."
                                              if material else "."),
        "// GLSL 330 core, no #version line: paste it into a shader of your own (for GLSL ES 3.00",
        "// put `precision highp float;` before it). Only the library functions it uses are here.",
        *_scene_lines(graph, compiled),
    ]
    if params == "uniforms" and compiled.uniforms:
        head.append("// Uniforms, with the scene's values (set them from your application):")
        head.extend(_uniform_lines(compiled))
    elif params == "constants":
        head.append("// The scene's parameters are folded into the code as constants.")
    for t in _textures(graph, compiled, None):
        head.append(f"// uniform sampler2D {t.sampler}: the image {comment_text(t.path)} "
                    f"of node {comment_text(t.node, 24)}")
    return "\n".join(head) + "\n\n" + compiled.source


def shadertoy(graph, params="constants", root=None, width=None, height=None, base_dir=None):
    if params != "constants":
        raise ExportError("Shadertoy has no custom uniforms: its parameters are always constants")
    s, warnings, size, values = _frame(graph, width, height)
    compiled = _scene_code(graph, root, "constants")
    source = compiled.source
    textures = _textures(graph, compiled, base_dir)
    if len(textures) > SHADERTOY_CHANNELS:
        raise ExportError(f"the scene samples {len(textures)} images; Shadertoy has "
                          f"{SHADERTOY_CHANNELS} channels")
    head = [
        "// SDF Raymarch scene for Shadertoy: paste this whole text into the Image tab.",
        "// Drag with the mouse to orbit around the look-at point; let go to return to the",
        "// scene's camera. Everything is in constants (Shadertoy has no custom uniforms); the",
        "// shading is the add-on renderer's own, written out as sRGB as Shadertoy displays it.",
        "// The scene is still: iTime is not used. Inputs used: iResolution, iMouse, iFrame (only",
        "// to keep loop counts from being unrolled).",
        _settings_comment(s, warnings, size, graph),
        *_scene_lines(graph, compiled),
    ]
    defines = []
    for k, t in enumerate(textures):
        head.append(f"// iChannel{k}: load the image {comment_text(os.path.basename(t.path))} "
                    f"(node {comment_text(t.node, 24)}); filter linear, wrap clamp.")
        defines.append(f"#define {t.sampler} iChannel{k}")
    source = _SAMPLER.sub("", source)
    settings = _fold(library.read("render_settings.glsl"), values, SHADERTOY_LOOP_GUARD)
    cam = _fold(library.read("export_camera.glsl"), values)
    parts = ["\n".join(head), "\n".join(defines), source, settings, library.read("raymarch.glsl"),
             cam, library.read("main_shadertoy.glsl")]
    return "\n\n".join(p.strip("\n") for p in parts if p) + "\n"


def webgl_program(graph, params="uniforms", root=None, width=None, height=None, base_dir=None):
    """The WebGL 2 fragment shader, its uniforms as [(name, type, flat values)] (everything
    but uResolution and uDrag, which the page sets) and its textures."""
    s, warnings, size, values = _frame(graph, width, height)
    compiled = _scene_code(graph, root, params)
    textures = _textures(graph, compiled, base_dir)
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
    for k, t in enumerate(textures):
        head.append(f"// uniform sampler2D {t.sampler}: the image {comment_text(t.path)} "
                    f"of node {comment_text(t.node, 24)}")
    settings = library.read("render_settings.glsl")
    cam = library.read("export_camera.glsl")
    head.append("// Settings and camera uniforms, with the scene's values:")
    for name, gtype in _declarations(settings + cam):
        head.append(f"//   {gtype} {name} = {glsl_literal(gtype, values[name])};")
    parts = ["\n".join(head), library.read("es_precision.glsl"), compiled.source, settings,
             library.read("raymarch.glsl"), cam, library.read("main_webgl.glsl")]
    source = "\n\n".join(p.strip("\n") for p in parts) + "\n"
    table = [(u.name, u.glsl_type, list(u.value)) for u in compiled.uniforms] if params == "uniforms" else []
    for name, gtype in _declarations(settings + cam):
        v = values[name]
        table.append((name, gtype, list(v) if isinstance(v, tuple) else [v]))
    return source, table, textures


def webgl(graph, params="uniforms", root=None, width=None, height=None, base_dir=None):
    return webgl_program(graph, params, root, width, height, base_dir)[0]


def html(graph, params="constants", root=None, width=None, height=None, title=None, base_dir=None):
    # Constants by default: the page never edits parameters, and a large scene's uniforms
    # could pass the 224 vectors WebGL 2 promises a fragment shader (the renderer uses a
    # uniform block for this reason).
    source, table, textures = webgl_program(graph, params, root, width, height, base_dir)
    embedded = []
    for t in textures:
        ext = os.path.splitext(t.file)[1].lower()
        if ext not in IMAGE_TYPES:
            raise ExportError(f"{comment_text(t.path)}: browsers cannot show {ext or 'this'} images; "
                              f"use one of {', '.join(IMAGE_TYPES)}")
        try:
            with open(t.file, "rb") as f:
                data = f.read()
        except OSError as e:
            raise ExportError(f"{comment_text(t.path)}: cannot read the image of node "
                              f"{comment_text(t.node, 24)} ({e.strerror})") from None
        embedded.append((t.sampler, f"data:{IMAGE_TYPES[ext]};base64,{base64.b64encode(data).decode('ascii')}"))
    scene = {"vertex": library.read("vertex_webgl.glsl"), "fragment": source,
             "uniforms": table, "textures": embedded}
    # Inside <script>, "</script>" or "<!--" in a string would end or derail the element:
    # escape <, > and & as JSON allows (\u003c ...), so no shader text or path can.
    blob = json.dumps(scene, ensure_ascii=True).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    name = "".join(c for c in str(title if title is not None else "SDF Raymarch scene") if c.isprintable())
    fill = {"TITLE": htmllib.escape(name[:200]), "SCENE": blob}
    # One pass, so text filled in is never searched for markers again.
    return re.sub(r"\{\{(TITLE|SCENE)\}\}", lambda m: fill[m.group(1)], library.read("viewer.html"))


_EXPORTERS = {"snippet": snippet, "shadertoy": shadertoy, "webgl": webgl, "html": html}
_OPTIONS = {
    "snippet": {"params", "material", "root"},
    "shadertoy": {"params", "root", "width", "height", "base_dir"},
    "webgl": {"params", "root", "width", "height", "base_dir"},
    "html": {"params", "root", "width", "height", "title", "base_dir"},
}

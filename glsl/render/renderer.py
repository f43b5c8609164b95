"""The moderngl raymarcher that every view uses (viewport, F12, `blender -b`, the CLI).

One Renderer owns one OpenGL context: a standalone EGL context by default (Mesa's llvmpipe
here, any GPU elsewhere), or a moderngl context it is handed. Programs are cached by the hash
of their GLSL; scene parameters live in one uniform buffer, so a parameter change is a buffer
write and never a compile. Large images render in tiles (each its own draw call, finished
before the next) with progress callbacks and cancellation between tiles. GL objects are
released when the Renderer is (use it as a context manager).
"""
import math
import re
import time
from array import array
from dataclasses import dataclass, field

from .._siblings import sdf_nodes
from . import camera as camera_mod
from ..heightfield import textures as hf_textures
from ..scene import codegen, interpreter, library

settings_mod = sdf_nodes.settings

DEFAULT_TILE = 512
GLSL_VERSION = "#version 330 core"
# The fragment shader after the scene code: the settings, the shading shared with the exports
# (glsl/export/exporters.py), and the renderer's own entry point with its three outputs.
SHADING_FILES = ("render/raymarch.glsl", "render/camera_models.glsl", "render/main_renderer.glsl")


# How many boxes the sphere tracer is told hold the scene's surfaces (Graph.occluders): the
# city needs two (its blocks and the ground), and every one costs each step a box distance.
OCCLUDER_BOXES = 4
# GLSL's stand-in for an unbounded side of an occluder box: a uniform cannot be infinite in
# every language the shading is exported to.
FAR = 1e30


def settings_source():
    """render_settings.glsl, after a #define for every enum code the settings declare
    (sdf_nodes.settings.enum_defines), so the shaders compare against names, not numbers,
    and for the number of occluder boxes."""
    defines = "".join(f"#define {k} {v}\n" for k, v in
                      {**settings_mod.enum_defines(), "OCCLUDER_BOXES": OCCLUDER_BOXES}.items())
    return defines + library.read("render/render_settings.glsl")


def shading_source():
    """Everything the renderer's fragment shader has after the scene: the settings, the sphere
    tracer and its shading, and the entry point."""
    return "\n".join([settings_source(), *(library.read(f) for f in SHADING_FILES)])

VERTEX_SHADER = """#version 330 core
// One triangle that covers the viewport; no vertex buffer needed.
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

PROBE_MAIN = """
uniform sampler2D uPoints;
layout(location = 0) out vec4 outDistance;
layout(location = 1) out vec4 outMaterial;
void main() {
    vec3 p = texelFetch(uPoints, ivec2(gl_FragCoord.xy), 0).xyz;
    vec4 m = mapMaterial(p);
    outDistance = vec4(map(p), m.x, 0.0, 1.0);
    outMaterial = vec4(m.yzw, 1.0);
}
"""


PROGRAM_CACHE = 32      # compiled scenes kept per renderer
FOLD_MIN_PIXELS = 320 * 180  # final renders this large fold parameters into the text (see fold)
FRAMEBUFFER_CACHE = 3   # framebuffer sizes kept (a viewport's full and reduced sizes, a probe)


class LRU:
    """A small least-recently-used map that releases what it drops."""

    def __init__(self, size, release):
        from collections import OrderedDict
        self._d = OrderedDict()
        self._size, self._release = size, release

    def get(self, key):
        v = self._d.get(key)
        if v is not None:
            self._d.move_to_end(key)
        return v

    def drop(self, key):
        v = self._d.pop(key, None)
        if v is not None:
            self._release(v)

    def put(self, key, value):
        self._d[key] = value
        self._d.move_to_end(key)
        while len(self._d) > self._size:
            self._release(self._d.popitem(last=False)[1])

    def values(self):
        return self._d.values()

    def __len__(self):
        return len(self._d)

    def clear(self):
        while self._d:
            self._release(self._d.popitem(last=False)[1])


def _gl(method):
    """Run a method with this renderer's context current. moderngl does not switch contexts by
    itself: after another context was made in this thread (a second Renderer, a bake), GL calls
    would go to that one. The context stays current afterwards, as a new one is: code that
    uses renderer.ctx directly after a call keeps working."""
    import functools

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        self._make_current()
        return method(self, *args, **kwargs)
    return wrapper


class RenderError(Exception):
    """A rendering problem for the user: str() is one readable line."""


class GLUnavailable(RenderError):
    pass


class ShaderError(RenderError):
    def __init__(self, message, node=None, log=""):
        super().__init__(message)
        self.node = node
        self.log = log


@dataclass
class Image:
    """Float pixels, bottom row first (OpenGL's and Blender's order), RGBA per pixel."""
    width: int
    height: int
    color: array
    normal_depth: array       # world normal xyz, planar depth (1e10 where nothing was hit)
    stats: array              # steps, ray distance, hit (0/1), ambient occlusion
    colorspace: str = "linear"  # "display" for debug views
    warnings: list = field(default_factory=list)
    cancelled: bool = False
    timings: dict = field(default_factory=dict)  # seconds: "render" (GPU, to finish), "readback"

    def pixel(self, x, y, plane="color"):
        a = getattr(self, plane)
        i = 4 * (y * self.width + x)
        return tuple(a[i:i + 4])

    def mean_steps(self):
        s = self.stats
        return sum(s[0::4]) / (self.width * self.height)

    def hit_fraction(self):
        return sum(self.stats[2::4]) / (self.width * self.height)


def render_settings(graph=None, **overrides):
    """The render section of a scene with defaults filled, overrides applied and limits
    enforced. Returns (settings, warnings)."""
    values = dict((graph.sections.get("render") or {}) if graph is not None else {})
    values.update({k: v for k, v in overrides.items() if v is not None})
    problems = settings_mod.messages("render", values)
    if problems:
        raise RenderError(problems[0])
    s = settings_mod.resolve("render", values)
    warnings = []
    if s["max_steps"] > settings_mod.MAX_STEPS_LIMIT:
        warnings.append(f"max_steps {s['max_steps']} clamped to {settings_mod.MAX_STEPS_LIMIT}")
        s["max_steps"] = settings_mod.MAX_STEPS_LIMIT
    return s, warnings


def scene_camera(graph, width, height):
    section = graph.sections.get("camera")
    if section is not None:
        problems = settings_mod.messages("camera", section)
        if problems:
            raise RenderError(problems[0])
    return camera_mod.from_section(section, width, height, graph.focus_bounds())


def occluder_uniforms(graph, boxes=None, analysis=None, clearance=True):
    """uOccluders, uOccluderLo, uOccluderHi, uOccluderScale, uOccluderFloor: the boxes that hold the scene's
    surfaces (Graph.occluders), which let the sphere tracer stop a ray that moves away from all
    of them (raymarch.glsl, clearance); uLipschitzBelow: below what distance the scene's is
    1-Lipschitz (Graph.lipschitz_below), which lets a shadow feeler pass over samples its last
    one bounds. clearance=False tells it neither (every ray runs its course, sample by sample).
    boxes and analysis: graph.node_bounds() and graph.fields(), where already made."""
    if clearance:
        analysis = analysis or graph.fields()
        boxes = boxes or graph.node_bounds(analysis=analysis)
    found = graph.occluders(most=OCCLUDER_BOXES, boxes=boxes, analysis=analysis) if clearance else []
    pad = [((-FAR,) * 3, (FAR,) * 3, 0.0, 0.0)] * (OCCLUDER_BOXES - len(found))

    def side(v):
        return tuple(float(min(max(x, -FAR), FAR)) for x in v)
    below = graph.lipschitz_below(boxes=boxes, analysis=analysis) if clearance else 0.0
    return {"uLipschitzBelow": float(min(below, FAR)),
            "uOccluders": len(found),
            "uOccluderLo": tuple(side(b[0]) for b in found + pad),
            "uOccluderHi": tuple(side(b[1]) for b in found + pad),
            "uOccluderScale": tuple(float(b[2]) for b in found + pad),
            "uOccluderFloor": tuple(float(min(b[3], FAR)) for b in found + pad)}


def shading_uniforms(s, graph, cam, clearance=True):
    """The values of render_settings.glsl's uniforms for resolved settings s, a graph and the
    camera whose depth the depth view shows: the renderer sets them as uniforms, the exports
    as uniforms or constants, so every view shades from the same numbers. clearance: whether
    the sphere tracer is told the boxes that hold the scene (occluder_uniforms)."""
    sun = s["sun_direction"]
    sun_len = math.sqrt(sum(x * x for x in sun)) or 1.0
    analysis = graph.fields()
    boxes = graph.node_bounds(analysis=analysis)
    lo, hi = camera_mod.finite_bounds(graph.focus_bounds(boxes=boxes))
    corners = [(a, b, c) for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])]
    depth_range = max(-camera_mod.transform_point(cam.view, c)[2] for c in corners)
    # The shadow feelers' longest step, 1/96 of the scene's diagonal: long steps past a rim
    # sample the penumbra's closest miss too sparsely and band it into rings.
    shadow_step = math.sqrt(sum((b - a) ** 2 for a, b in zip(lo, hi))) / 96.0
    return {
        "uMaxSteps": int(s["max_steps"]),
        "uMaxDistance": float(s["max_distance"]),
        "uEpsilon": float(s["epsilon"]),
        "uEpsilonRelative": int(bool(s["epsilon_relative"])),
        "uNear": float(s["near"]),
        "uOverRelax": float(s["over_relax"]),
        "uRelaxation": settings_mod.enum_code("render", "relaxation", s["relaxation"]),
        "uAo": int(bool(s["ao"])),
        "uAoSamples": int(s["ao_samples"]),
        "uAoStep": float(s["ao_step"]),
        "uAoStrength": float(s["ao_strength"]),
        "uShadows": settings_mod.enum_code("render", "shadows", s["shadows"]),
        "uShadowSoftness": float(s["shadow_softness"]),
        "uShadowMaxStep": float(max(shadow_step, 1e-4)),
        "uSamples": int(s["samples"]),
        "uDebugView": settings_mod.enum_code("render", "view", s["view"]),
        "uBackground": tuple(float(x) for x in s["background"]),
        "uSunDirection": tuple(x / sun_len for x in sun),
        "uSunColor": tuple(float(c) * s["sun_strength"] for c in s["sun_color"]),
        "uSkyColor": tuple(float(c) * s["sky_strength"] for c in s["sky_color"]),
        "uDepthRange": float(max(depth_range, 1e-3)),
        **occluder_uniforms(graph, boxes, analysis, clearance),
    }


def camera_uniforms(cam):
    """main_renderer.glsl's panorama and depth-of-field uniforms for a glsl.render.camera.Camera."""
    pano, lens = cam.panorama, cam.aperture
    return {
        "uCamType": settings_mod.enum_code("camera", "type", "panoramic" if pano is not None else "perspective"),
        "uPanoType": settings_mod.enum_code("camera", "panorama_type", pano.kind) if pano is not None else 0,
        "uPano": tuple(pano.params) if pano is not None else (0.0, 0.0, 0.0, 0.0),
        "uPanoShift": tuple(pano.shift) if pano is not None else (0.0, 0.0),
        "uPanoFrame": tuple(float(x) for x in pano.frame) if pano is not None and pano.frame else (0.0, 0.0, 0.0, 0.0),
        "uDof": (lens.radius, lens.focus, float(lens.blades), lens.rotation) if lens is not None and lens.radius > 0
                else (0.0, 0.0, 0.0, 0.0),
        "uDofInvRatio": 1.0 / lens.ratio if lens is not None else 1.0,
    }


BOUNDS = sdf_nodes.program.BOUNDS


def draw_tiles(frame, tile=DEFAULT_TILE):
    """Draw a prepared Frame in tiles of at most tile x tile pixels into one Image. A generator:
    it yields (image, tiles done, tiles in all) before the first tile and after each, so that
    the caller reports progress, cancels (by stopping) or hands control back between two tiles;
    image.timings sums the tiles' GPU and readback time."""
    width, height = frame.width, frame.height
    tile = max(16, int(tile))
    tw, th = min(tile, width), min(tile, height)
    planes = [array("f", bytes(16 * width * height)) for _ in range(3)]
    tiles = [(x, y) for y in range(0, height, th) for x in range(0, width, tw)]
    image = Image(width, height, planes[0], planes[1], planes[2],
                  "linear" if frame.settings["view"] == "beauty" else "display", frame.warnings)
    image.timings = {"render": 0.0, "readback": 0.0}
    yield image, 0, len(tiles)
    for n, (x, y) in enumerate(tiles):
        w, h = min(tw, width - x), min(th, height - y)
        data = frame.draw(x, y, w, h, fbo_size=(tw, th))
        for plane, tile_plane in zip(planes, data):
            for row in range(h):
                dst = 4 * ((y + row) * width + x)
                plane[dst:dst + 4 * w] = tile_plane[4 * row * w:4 * (row + 1) * w]
        image.timings["render"] += frame.last_timings["render"]
        image.timings["readback"] += frame.last_timings["readback"]
        yield image, n + 1, len(tiles)


class Renderer:
    def __init__(self, ctx=None, backend="egl", bounds="auto", fold="auto", copies="lazy", clearance=True):
        """bounds: bounding-volume tests in the generated code (sdf_nodes.program.BOUNDS: False,
        "boxes", "unions", True); "auto": "unions" on a GPU, none on software rasterisers. fold:
        parameters as constants for final renders of FOLD_MIN_PIXELS or more; "auto" folds on
        software rasterisers only. copies: how repetitions evaluate their neighbouring copies
        (codegen.generate): "lazy"; "all" or "previous" to compare against. clearance: rays
        (camera rays and shadow feelers) stop where they move away from every box that holds
        the scene (occluder_uniforms); False runs each to its end, to compare against."""
        try:
            import moderngl
        except ImportError as e:
            raise GLUnavailable(f"moderngl is not installed ({e})") from None
        self._moderngl = moderngl
        self._owns_context = ctx is None
        if ctx is None:
            try:
                ctx = moderngl.create_standalone_context(backend=backend, require=330)
            except Exception as e:  # moderngl raises plain Exceptions for missing drivers
                raise GLUnavailable(f"no OpenGL 3.3 context available through {backend.upper()}: "
                                    f"{str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__}") from None
        self.ctx = ctx
        # Bounded caches: switching between many scenes or resizing a viewport must not pile
        # up GL objects; the least recently used entries are released.
        self._programs = LRU(PROGRAM_CACHE, lambda entry: [o.release() for o in entry])
        # Programs that may be held only one at a time, by slot: a viewport's folded variant
        # at rest (glsl/service/server.py) is made anew after every edit of a parameter, and a
        # city program holds 74-165 MB of llvmpipe's memory: the slot's last one goes when the
        # next comes.
        self._slots = {}
        self._framebuffers = LRU(FRAMEBUFFER_CACHE, lambda entry: [o.release() for o in (entry[0], *entry[1])])
        self._ubo = None
        self._placeholder = None
        self._active_frame = None  # the Frame whose uniforms the programs hold (Frame.draw)
        self._textures = None    # heightfield textures by content (glsl/heightfield/textures.py)
        self.compiles = 0        # shader programs linked by this renderer (benchmarks count them)
        self.on_compile = None   # called before the driver compiles a program (a status to show)
        self.device = ctx.info.get("GL_RENDERER", "unknown")
        software = any(name in self.device.lower() for name in ("llvmpipe", "softpipe", "swiftshader"))
        # Bounding volumes (bench/bounds.py, side by side on llvmpipe): on llvmpipe every mode was
        # slower on the city (unions 0.73x live, 0.79x final) or changed its picture (the
        # stand-ins, "boxes": 1.11x and 1.38x faster, but AO and soft shadows read their lower
        # distances: a mean difference of 2.3/255), so software rasterisers keep them off. A GPU
        # gets the unions that skip what is farther than their best so far: exact, the same
        # picture; not measured on a GPU yet (bench/README.md says what to measure).
        self.bounds = (False if software else "unions") if bounds == "auto" else (
            bounds if bounds in BOUNDS else bool(bounds))
        # Final (not interactive) renders fold the parameters into the shader text where reading
        # them from the uniform block is slow: on llvmpipe the city renders 4.7 times faster
        # with constants (10.9 s against 2.3 s at 480x270), which pays for the extra compile
        # (about 2 s) on any frame that size or larger. Interactive renders never recompile.
        self.fold = software if fold == "auto" else bool(fold)
        self.copies = copies
        self.clearance = bool(clearance)
        # Opcodes the interpreter variant of any graph carries beyond the graph's own (params
        # "interpreted"): the server sets them to those of the variant it has loaded, so a
        # later graph that needs no other finds that program (interpreter.py).
        self.interpreter_keys = frozenset()

    # --- resources ------------------------------------------------------------------------------

    def _make_current(self):
        if self.ctx is None:
            raise RenderError("this renderer was released")
        # Context.__enter__ makes the context current; its __exit__ would restore the previous
        # one, which is left alone on purpose (see _gl).
        self.ctx.__enter__()

    def current(self):
        """Make this renderer's context current and return it (for code that uses its GL
        objects directly, such as the mesh bake)."""
        self._make_current()
        return self.ctx

    def release(self):
        if self.ctx is None:
            return
        self._make_current()
        self._release_objects()
        if self._owns_context:
            self.ctx.release()
        self.ctx = None

    def _release_objects(self):
        self._active_frame = None
        self._programs.clear()
        self._slots.clear()
        self._framebuffers.clear()
        if self._ubo is not None:
            self._ubo.release()
            self._ubo = None
        if self._placeholder is not None:
            self._placeholder.release()
            self._placeholder = None
        if self._textures is not None:
            self._textures.release()
            self._textures = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def _program(self, fragment_source, compiled, slot=None):
        key = codegen.hashlib.sha1(fragment_source.encode()).hexdigest()
        if slot is not None:
            old = self._slots.get(slot)
            if old is not None and old != key:
                self._programs.drop(old)
            self._slots[slot] = key
        cached = self._programs.get(key)
        if cached:
            return cached[1], cached[0]
        if self.on_compile is not None:
            self.on_compile()
        try:
            prog = self.ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=fragment_source)
        except self._moderngl.Error as e:
            raise _shader_error(str(e), compiled, fragment_source) from None
        self.compiles += 1
        if "SdfParams" in prog:
            prog["SdfParams"].binding = 0
        vao = self.ctx.vertex_array(prog, [])
        self._programs.put(key, (vao, prog))
        return prog, vao

    def slot_holds(self, slot, key):
        """Whether the program of key is compiled and held in slot (Renderer.prepare)."""
        return self._slots.get(slot) == key and self._programs.get(key) is not None

    @_gl
    def placeholder_texture(self):
        """A 3x3 RGBA32F texture nothing reads: what a progressive draw binds where a sample
        pass binds its running mean (progressive.py), so llvmpipe compiles one fragment variant
        for both. Its sides are not powers of two, like the running mean's: llvmpipe keys the
        variant on the texture's format and on that, not on its size."""
        if self._placeholder is None:
            self._placeholder = self.ctx.texture((3, 3), 4, dtype="f4")
            self._placeholder.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
        return self._placeholder

    def _framebuffer(self, width, height, attachments):
        key = (width, height, attachments)
        entry = self._framebuffers.get(key)
        if entry is None:
            textures = [self.ctx.texture((width, height), 4, dtype="f4") for _ in range(attachments)]
            for t in textures:
                t.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
            entry = (self.ctx.framebuffer(color_attachments=textures), textures)
            self._framebuffers.put(key, entry)
        return entry[0]

    def _vao_render(self, vao):
        vao.render(mode=self._moderngl.TRIANGLES, vertices=3)

    @_gl
    def clear_programs(self):
        """Drop every compiled program (benchmarks measure cold compiles with this)."""
        self._programs.clear()
        self._slots.clear()

    def live_objects(self):
        """GL objects this renderer holds now (programs, vertex arrays, framebuffers and their
        textures, the uniform buffer): what a leak would make grow."""
        n = 2 * len(self._programs) + sum(1 + len(e[1]) for e in self._framebuffers.values())
        return n + (self._ubo is not None) + (self._placeholder is not None)

    def _upload_params(self, compiled):
        self._active_frame = None  # whichever frame held the block, it holds these now
        data = compiled.pack().tobytes()
        if self._ubo is None or self._ubo.size < len(data):
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=max(len(data), 256))
        self._ubo.write(data)
        self._ubo.bind_to_uniform_block(0)

    def _bind_textures(self, prog, compiled, graph):
        """Textures the scene samples (heightfields), uploaded once per content, on units 1+."""
        if compiled.textures:
            if self._textures is None:
                self._textures = hf_textures.Textures(self.ctx)
            self._textures.bind(prog, compiled, graph)

    # --- rendering ------------------------------------------------------------------------------

    def _check_limits(self, compiled):
        """A scene whose parameters outgrow the driver's uniform block is reported as too
        large for the driver, before the driver is asked to compile it."""
        limit = int(self.ctx.info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384))
        need = 16 * compiled.block_size
        if need > limit:
            raise ShaderError(f"the scene is too large for this GPU driver: its {len(compiled.nodes)} nodes "
                              f"need {need // 1024} KiB of parameters and {self.device} allows "
                              f"{limit // 1024} KiB (GL_MAX_UNIFORM_BLOCK_SIZE); use repetition instead of "
                              "copies, or group shapes")

    def scene_code(self, graph, root=None, params="block", interpreter_keys=None):
        """The scene's Compiled: generated code, or with params "interpreted" the interpreter's
        source with its opcodes and those of interpreter_keys (default: the renderer's;
        glsl/scene/interpreter.py; raises interpreter.Unsupported for a graph it cannot run)."""
        if params == "interpreted":
            if self.copies != "lazy":
                raise interpreter.Unsupported(f"the interpreter searches repetitions lazily, not {self.copies!r}")
            keys = self.interpreter_keys if interpreter_keys is None else interpreter_keys
            return interpreter.generate(graph.check(), root, bounds=self.bounds, keys=keys)[0]
        return codegen.generate(graph.check(), root, params=params, bounds=self.bounds, copies=self.copies)

    def generate(self, graph, root=None, params="block", interpreter_keys=None):
        """The scene's code as this renderer compiles it: (Compiled, the fragment shader's
        source, the key its program is cached by)."""
        compiled = self.scene_code(graph, root, params, interpreter_keys)
        source = "\n".join([GLSL_VERSION, compiled.source, shading_source()])
        return compiled, source, codegen.hashlib.sha1(source.encode()).hexdigest()

    @_gl
    def compile(self, graph, root=None, params="block", slot=None):
        compiled, source, _ = self.generate(graph, root, params)
        if params in ("block", "interpreted"):
            self._check_limits(compiled)
        self._program(source, compiled, slot)
        return compiled, source

    @_gl
    def prepare(self, graph, width, height, camera=None, settings=None, root=None,
                scene_source=None, interactive=False, params=None, slot=None, **overrides):
        """Compile (or find) the program for graph and return a Frame: the image's program,
        parameters and uniforms, ready to draw any region of it (Frame.draw). render() draws
        a whole image in tiles; progressive frames (progressive.py) draw lattices and samples.
        The arguments are render()'s; params ("block" or "constants") overrides the choice
        `interactive` and the size make, slot keeps the program in a slot of one (_program)."""
        if width <= 0 or height <= 0:
            raise RenderError(f"image size must be positive, got {width}x{height}")
        if settings is None:
            settings, warnings = render_settings(graph, **overrides)
        else:
            settings, warnings = render_settings(None, **{**settings, **overrides})
        compiled = None
        if scene_source is None:
            if params is None:
                fold = self.fold and not interactive and width * height >= FOLD_MIN_PIXELS
                params = "constants" if fold else "block"
            compiled, source = self.compile(graph, root, params, slot)
        else:
            source = "\n".join([GLSL_VERSION, scene_source, shading_source()])
        cam = camera or scene_camera(graph, width, height)
        return Frame(self, graph, compiled, source, settings, cam, width, height, warnings)

    def has_program(self, graph, root=None, interactive=True, params=None):
        """Whether prepare() would find graph's program compiled (no compile to wait for)."""
        params = params or ("block" if interactive else "constants")
        return self._programs.get(self.generate(graph, root, params)[2]) is not None

    @_gl
    def render(self, graph, width, height, camera=None, settings=None, root=None,
               tile=DEFAULT_TILE, progress=None, cancel=None, scene_source=None, interactive=False,
               **overrides):
        """Render graph at width x height. camera: a glsl.render.camera.Camera (default: the scene's
        camera section, or one framing the scene). settings: a render-settings dict (default:
        the scene's render section) with overrides applied (max_steps=..., view=...).
        scene_source: GLSL defining map() and mapMaterial() to use instead of the generated
        code (the benchmark's hand-written shader). No parameters are uploaded for it: its
        numbers are its own. The graph still gives the camera, the settings and the framing,
        and the shading is the same. interactive: a frame of a live view (the viewport, an
        edit), which must never wait for a compile: parameters stay in the uniform block."""
        frame = self.prepare(graph, width, height, camera=camera, settings=settings, root=root,
                             scene_source=scene_source, interactive=interactive, **overrides)
        image = None
        for image, done, total in draw_tiles(frame, tile):
            if progress is not None and done:
                progress(done, total)
            if cancel is not None and done < total and cancel():
                image.cancelled = True
                break
        return image

    def _set_uniforms(self, prog, s, cam, width, height, graph):
        values = shading_uniforms(s, graph, cam, self.clearance)
        values.update({
            "uInvProj": camera_mod.flat_column_major(camera_mod.invert(cam.projection)),
            "uCamToWorld": camera_mod.flat_column_major(camera_mod.invert(cam.view)),
            "uView": camera_mod.flat_column_major(cam.view),
            "uOrtho": int(cam.ortho),
            "uClip": cam.clip(),
            **camera_uniforms(cam),
            "uResolution": (float(width), float(height)),
            "uTileOffset": (0.0, 0.0),
            "uPixelStride": (1.0, 1.0),
            "uFirstSample": 0,
            "uAccumWeight": 1.0,
            "uAccum": 0,
            "uTransparent": int(bool(s["transparent"])),
        })
        for name, value in values.items():
            if name in prog:
                prog[name].value = value

    # --- probing ------------------------------------------------------------------------------

    @_gl
    def probe(self, graph, points, root=None, with_material=False, scene_source=None, params="block"):
        """Distances of the compiled map() at points, computed on the GPU and read back.
        with_material also returns mapMaterial's (distance, r, g, b) per point. scene_source:
        as for render(), code to probe instead of the graph's; params "interpreted": the
        interpreter's map() running the graph's program."""
        if scene_source is None:
            compiled = self.scene_code(graph, root, params)
            self._check_limits(compiled)
            source = "\n".join([GLSL_VERSION, compiled.source, PROBE_MAIN])
        else:
            compiled, source = None, "\n".join([GLSL_VERSION, scene_source, PROBE_MAIN])
        prog, vao = self._program(source, compiled)
        self._active_frame = None  # the textures and the uniforms may be the probe's now
        n = len(points)
        if n == 0:
            return ([], []) if with_material else []
        width = min(n, 1024)
        height = (n + width - 1) // width
        data = array("f", bytes(16 * width * height))
        for i, p in enumerate(points):
            data[4 * i:4 * i + 3] = array("f", [float(p[0]), float(p[1]), float(p[2])])
        tex = self.ctx.texture((width, height), 4, data=data.tobytes(), dtype="f4")
        tex.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
        try:
            if compiled is not None:
                self._upload_params(compiled)
                self._bind_textures(prog, compiled, graph)
            tex.use(location=0)
            if "uPoints" in prog:
                prog["uPoints"].value = 0
            fbo = self._framebuffer(width, height, 2)
            fbo.use()
            self.ctx.viewport = (0, 0, width, height)
            vao.render(mode=self._moderngl.TRIANGLES, vertices=3)
            dist, mat = array("f"), array("f")
            dist.frombytes(fbo.read(components=4, dtype="f4", attachment=0))
            mat.frombytes(fbo.read(components=4, dtype="f4", attachment=1))
        finally:
            tex.release()
        distances = [dist[4 * i] for i in range(n)]
        if not with_material:
            return distances
        return distances, [(dist[4 * i + 1], mat[4 * i], mat[4 * i + 1], mat[4 * i + 2]) for i in range(n)]


class Frame:
    """One image's program, parameters and uniforms (Renderer.prepare), drawn region by region.

    draw() renders a rectangle of a lattice of the image (every stride-th pixel from offset,
    packed: its pixel (i, j) is the image's (offset + stride * (x + i), ...)), with samples
    first_sample.. of the anti-aliasing sequence, each region finished before it returns, so
    one call is one bounded piece of GPU work. Another frame prepared on the same renderer in
    between is fine: draw() sets this frame's state again when it was not the last drawn."""

    def __init__(self, renderer, graph, compiled, source, settings, camera, width, height, warnings):
        self.renderer, self.graph, self.compiled = renderer, graph, compiled
        self.settings, self.camera = settings, camera
        self.width, self.height, self.warnings = width, height, warnings
        self.source = source
        self.prog, self.vao = renderer._program(source, compiled)
        self.program_key = codegen.hashlib.sha1(source.encode()).hexdigest()  # the scene's code, not its numbers
        self.last_timings = {}
        self._activate()

    def _activate(self):
        r = self.renderer
        if self.compiled is not None:
            r._upload_params(self.compiled)
            r._bind_textures(self.prog, self.compiled, self.graph)
        r._set_uniforms(self.prog, self.settings, self.camera, self.width, self.height, self.graph)
        r._active_frame = self

    def draw(self, x, y, w, h, stride=1, offset=(0, 0), first_sample=0, samples=None,
             accumulate=None, planes=3, fbo_size=None):
        """Draw the region (x, y, w, h) of the lattice (stride: one number, or (x, y)) and read
        it back: `planes` arrays of
        RGBA floats (colour, normal and depth, statistics), w*h pixels each, bottom row first.
        samples: how many samples per pixel (default: the settings'). accumulate: (texture,
        weight) to blend this colour into the running mean held in the texture (an RGBA32F
        texture of the whole image, as moderngl.Texture): colour = mix(mean, new, weight).
        fbo_size: the framebuffer to draw into (a tile size reused by every tile)."""
        r = self.renderer
        r._make_current()
        if r._programs.get(self.program_key) is None:
            # Released under this frame (the cache's oldest, or a slot's previous program):
            # found again (a compile, or Mesa's cache).
            self.prog, self.vao = r._program(self.source, self.compiled)
            r._active_frame = None
        if r._active_frame is not self:
            self._activate()
        prog = self.prog
        fw, fh = fbo_size or (w, h)
        fbo = r._framebuffer(fw, fh, 3)
        ox, oy = offset
        sx, sy = (stride, stride) if isinstance(stride, int) else stride
        t0 = time.perf_counter()
        fbo.use()
        r.ctx.viewport = (0, 0, w, h)
        prog["uTileOffset"].value = (float(ox + sx * x), float(oy + sy * y))
        if "uPixelStride" in prog:
            prog["uPixelStride"].value = (float(sx), float(sy))
        if "uFirstSample" in prog:
            prog["uFirstSample"].value = int(first_sample)
        if "uSamples" in prog:
            prog["uSamples"].value = int(self.settings["samples"] if samples is None else samples)
        if "uAccumWeight" in prog:
            prog["uAccumWeight"].value = 1.0 if accumulate is None else float(accumulate[1])
        if accumulate is not None:
            accumulate[0].use(location=0)
        r._vao_render(self.vao)
        r.ctx.finish()  # one region at a time: no GPU watchdog sees a whole 8K frame
        t1 = time.perf_counter()
        out = []
        for i in range(planes):
            data = array("f")
            data.frombytes(fbo.read(viewport=(0, 0, w, h), components=4, dtype="f4", attachment=i))
            out.append(data)
        self.last_timings = {"render": t1 - t0, "readback": time.perf_counter() - t1}
        return out



_LINE = re.compile(r"^\s*(?:\d+:(\d+)\(\d+\)|\d+\((\d+)\)|ERROR: \d+:(\d+))", re.M)


def _shader_error(log, compiled, source):
    """Map a driver's compile log back to the node whose code failed."""
    scene_first = 2  # the #version line comes first
    node = None
    first = next((l.strip() for l in log.splitlines() if "error" in l.lower()), log.strip().splitlines()[-1] if log.strip() else "unknown error")
    m = _LINE.search(log)
    if m and compiled is not None:  # None: source not generated from a graph (scene_source)
        line = int(next(g for g in m.groups() if g))
        scene_line = line - scene_first + 1
        if 1 <= scene_line <= compiled.source.count("\n") + 1:
            node = compiled.node_at_line(scene_line)
    where = f" in the code of node '{node}'" if node else ""
    return ShaderError(f"the shader failed to compile{where}: {first}", node, log)

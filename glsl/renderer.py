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
from array import array
from dataclasses import dataclass, field

from ._siblings import sdf_nodes
from . import camera as camera_mod
from . import codegen, heightfield, library

settings_mod = sdf_nodes.settings

VIEWS = {"beauty": 0, "steps": 1, "depth": 2, "normal": 3, "ao": 4}
SHADOWS = {"off": 0, "hard": 1, "soft": 2}
DEFAULT_TILE = 512
GLSL_VERSION = "#version 330 core"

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


class Renderer:
    def __init__(self, ctx=None, backend="egl"):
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
        self._programs = {}      # GLSL hash -> (program, vertex array)
        self._framebuffers = {}  # (width, height, attachments) -> (framebuffer, textures)
        self._ubo = None
        self._textures = None    # heightfield textures by content (glsl/heightfield.py)
        self.compiles = 0        # shader programs linked by this renderer (benchmarks count them)
        self.device = ctx.info.get("GL_RENDERER", "unknown")

    # --- resources ------------------------------------------------------------------------------

    def release(self):
        for prog, vao in self._programs.values():
            vao.release()
            prog.release()
        self._programs.clear()
        for fbo, textures in self._framebuffers.values():
            fbo.release()
            for t in textures:
                t.release()
        self._framebuffers.clear()
        if self._ubo is not None:
            self._ubo.release()
            self._ubo = None
        if self._textures is not None:
            self._textures.release()
            self._textures = None
        if self._owns_context and self.ctx is not None:
            self.ctx.release()
        self.ctx = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def _program(self, fragment_source, compiled):
        key = codegen.hashlib.sha1(fragment_source.encode()).hexdigest()
        cached = self._programs.get(key)
        if cached:
            return cached
        try:
            prog = self.ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=fragment_source)
        except self._moderngl.Error as e:
            raise _shader_error(str(e), compiled, fragment_source) from None
        self.compiles += 1
        if "SdfParams" in prog:
            prog["SdfParams"].binding = 0
        vao = self.ctx.vertex_array(prog, [])
        self._programs[key] = (prog, vao)
        return prog, vao

    def _framebuffer(self, width, height, attachments):
        key = (width, height, attachments)
        if key not in self._framebuffers:
            textures = [self.ctx.texture((width, height), 4, dtype="f4") for _ in range(attachments)]
            for t in textures:
                t.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
            fbo = self.ctx.framebuffer(color_attachments=textures)
            self._framebuffers[key] = (fbo, textures)
        return self._framebuffers[key][0]

    def _upload_params(self, compiled):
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
                self._textures = heightfield.Textures(self.ctx)
            self._textures.bind(prog, compiled, graph)

    # --- rendering ------------------------------------------------------------------------------

    def compile(self, graph, root=None):
        graph.check()
        compiled = codegen.generate(graph, root, params="block")
        source = "\n".join([GLSL_VERSION, compiled.source, library.read("raymarch.glsl")])
        self._program(source, compiled)
        return compiled, source

    def render(self, graph, width, height, camera=None, settings=None, root=None,
               tile=DEFAULT_TILE, progress=None, cancel=None, **overrides):
        """Render graph at width x height. camera: a glsl.camera.Camera (default: the scene's
        camera section, or one framing the scene). settings: a render-settings dict (default:
        the scene's render section) with overrides applied (max_steps=..., view=...)."""
        if width <= 0 or height <= 0:
            raise RenderError(f"image size must be positive, got {width}x{height}")
        if settings is None:
            settings, warnings = render_settings(graph, **overrides)
        else:
            settings, warnings = render_settings(None, **{**settings, **overrides})
        compiled, source = self.compile(graph, root)
        prog, vao = self._program(source, compiled)
        cam = camera or scene_camera(graph, width, height)
        self._upload_params(compiled)
        self._bind_textures(prog, compiled, graph)
        self._set_uniforms(prog, settings, cam, width, height, graph)

        tile = max(16, int(tile))
        tw, th = min(tile, width), min(tile, height)
        fbo = self._framebuffer(tw, th, 3)
        planes = [array("f", bytes(16 * width * height)) for _ in range(3)]
        tiles = [(x, y) for y in range(0, height, th) for x in range(0, width, tw)]
        image = Image(width, height, planes[0], planes[1], planes[2],
                      "linear" if settings["view"] == "beauty" else "display", warnings)
        for n, (x, y) in enumerate(tiles):
            if cancel is not None and cancel():
                image.cancelled = True
                break
            w, h = min(tw, width - x), min(th, height - y)
            fbo.use()
            self.ctx.viewport = (0, 0, w, h)
            prog["uTileOffset"].value = (float(x), float(y))
            vao.render(mode=self._moderngl.TRIANGLES, vertices=3)
            self.ctx.finish()  # one tile at a time: no GPU watchdog sees a whole 8K frame
            for i, plane in enumerate(planes):
                data = array("f")
                data.frombytes(fbo.read(viewport=(0, 0, w, h), components=4, dtype="f4", attachment=i))
                for row in range(h):
                    dst = 4 * ((y + row) * width + x)
                    plane[dst:dst + 4 * w] = data[4 * row * w:4 * (row + 1) * w]
            if progress is not None:
                progress(n + 1, len(tiles))
        return image

    def _set_uniforms(self, prog, s, cam, width, height, graph):
        vp = cam.view_projection
        inv = camera_mod.invert(vp)
        sun = s["sun_direction"]
        sun_len = math.sqrt(sum(x * x for x in sun)) or 1.0
        lo, hi = camera_mod.finite_bounds(graph.focus_bounds())
        corners = [(a, b, c) for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])]
        depth_range = max(-camera_mod.transform_point(cam.view, c)[2] for c in corners)
        values = {
            "uInvViewProj": camera_mod.flat_column_major(inv),
            "uView": camera_mod.flat_column_major(cam.view),
            "uResolution": (float(width), float(height)),
            "uTileOffset": (0.0, 0.0),
            "uMaxSteps": int(s["max_steps"]),
            "uMaxDistance": float(s["max_distance"]),
            "uEpsilon": float(s["epsilon"]),
            "uEpsilonRelative": int(bool(s["epsilon_relative"])),
            "uNear": float(s["near"]),
            "uOverRelax": float(s["over_relax"]),
            "uAo": int(bool(s["ao"])),
            "uAoSamples": int(s["ao_samples"]),
            "uAoStep": float(s["ao_step"]),
            "uAoStrength": float(s["ao_strength"]),
            "uShadows": SHADOWS[s["shadows"]],
            "uShadowSoftness": float(s["shadow_softness"]),
            "uSamples": int(s["samples"]),
            "uDebugView": VIEWS[s["view"]],
            "uBackground": tuple(float(x) for x in s["background"]),
            "uSunDirection": tuple(x / sun_len for x in sun),
            "uSunColor": tuple(float(c) * s["sun_strength"] for c in s["sun_color"]),
            "uSkyColor": tuple(float(c) * s["sky_strength"] for c in s["sky_color"]),
            "uDepthRange": float(max(depth_range, 1e-3)),
        }
        for name, value in values.items():
            if name in prog:
                prog[name].value = value

    # --- probing ------------------------------------------------------------------------------

    def probe(self, graph, points, root=None, with_material=False):
        """Distances of the compiled map() at points, computed on the GPU and read back.
        with_material also returns mapMaterial's (distance, r, g, b) per point."""
        graph.check()
        compiled = codegen.generate(graph, root, params="block")
        source = "\n".join([GLSL_VERSION, compiled.source, PROBE_MAIN])
        prog, vao = self._program(source, compiled)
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


_LINE = re.compile(r"^\s*(?:\d+:(\d+)\(\d+\)|\d+\((\d+)\)|ERROR: \d+:(\d+))", re.M)


def _shader_error(log, compiled, source):
    """Map a driver's compile log back to the node whose code failed."""
    scene_first = 2  # the #version line comes first
    node = None
    first = next((l.strip() for l in log.splitlines() if "error" in l.lower()), log.strip().splitlines()[-1] if log.strip() else "unknown error")
    m = _LINE.search(log)
    if m:
        line = int(next(g for g in m.groups() if g))
        scene_line = line - scene_first + 1
        if 1 <= scene_line <= compiled.source.count("\n") + 1:
            node = compiled.node_at_line(scene_line)
    where = f" in the code of node '{node}'" if node else ""
    return ShaderError(f"the shader failed to compile{where}: {first}", node, log)

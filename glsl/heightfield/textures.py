"""Heightfields on the GPU: height images through OpenImageIO, their textures, cone maps.

Importing this module installs the OpenImageIO reader in sdf_nodes.height_grid, so the CPU
evaluator reads the same numbers the GPU samples. `Textures` keeps one moderngl context's
textures by content key (the grid's key: path + mtime + size + channel, or the function's
parameters) and fills a compiled program's texture slots (glsl/scene/codegen.py TextureSlot):

  heights  the grid as R32F, sampled with texelFetch (bilinear in the shader)
  cones    the cone map (method `cone`) or relaxed cone map (`relaxed_cone`) as RG32F (cone
           ratio, value), computed on the GPU by a fragment pass (glsl/heightfield/cones.glsl)
           on first use and kept
  reach    per grid point the distances to cells steeper than 1/2 ... 1/16 of the steepest
           (HeightGrid.reach) as RGBA32F, for the distance bound; two fragment passes
           (glsl/heightfield/reach.glsl)
  hf       vec4 (1/sqrt(1+L^2), min value, max value, cone scale) from the grid and the
           node's size and height (HeightGrid.info)

The cone pass needs the grid's max pyramid; building it is a linear-time reduction, done here
in Python on upload (a few ms for 256 x 256), which keeps the pass a single GL 3.3 draw.
"""
import contextlib
import math
import os
from array import array
from collections import OrderedDict

from .._siblings import sdf_nodes
from ..scene import library

height_grid = sdf_nodes.height_grid
mesh_grid = sdf_nodes.mesh_grid
HeightfieldError = sdf_nodes.HeightfieldError
CATALOG = sdf_nodes.catalog.CATALOG

GLSL_VERSION = "#version 330 core"
FIRST_UNIT = 1          # texture unit 0 is the probe's points texture
KEEP_GRIDS = 8          # textures of this many grids stay on the GPU, least recently used dropped
CONE_RADIUS = 8         # texels searched one by one around each texel (docs/heightfield.md)
EXACT_BELOW = 32        # grids up to this size are searched exhaustively
EXIT_STEPS = 16         # relaxed cones: steps of one spacing to find where a ray leaves the solid
MAP_TILE = 256          # map passes draw tiles of this size, one at a time (GPU watchdogs)
CONE_METHODS = {"cone": False, "relaxed_cone": True}  # method -> relaxed map
MAX_SIDE = 16384        # OpenGL implementations guarantee less; this is what llvmpipe and GPUs take

VERTEX_SHADER = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

try:
    import OpenImageIO as oiio
except ImportError:
    oiio = None


# --- reading images --------------------------------------------------------------------------

def first_line(text):
    lines = [l.strip() for l in (text or "").splitlines() if l.strip()]
    return lines[0] if lines else "unknown error"


@contextlib.contextmanager
def _quiet_stderr():
    """libpng and OpenEXR print their own error lines on stderr while OpenImageIO collects the
    same messages for geterror(); ours is the one line the user gets, so theirs go to
    /dev/null for the duration of the decode."""
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _channel_weights(spec, channel, path):
    """(first channel, channel count, weights) to read for a `channel` choice."""
    nc = spec.nchannels
    if channel == "a":
        alpha = spec.alpha_channel if spec.alpha_channel >= 0 else {2: 1, 4: 3}.get(nc, -1)
        if alpha < 0:
            raise HeightfieldError(f"image {path} has no alpha channel ({nc} channel{'s' if nc != 1 else ''})")
        return alpha, 1, None
    if nc < 3:  # grey (and alpha): R, G, B and luminance are all the grey channel
        return 0, 1, None
    if channel == "luminance":
        return 0, 3, height_grid.LUMA
    return "rgb".index(channel), 1, None


def read_heights(path, channel):
    """(width, height, array('f')) of one channel (or the luminance) of an image, bottom row
    first, values as stored: 8 and 16 bit integers scaled to 0..1, floats as they are."""
    if oiio is None:
        raise HeightfieldError(f"reading image {path} needs OpenImageIO (make setup installs it)")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise HeightfieldError(f"image {path} cannot be read ({first_line(oiio.geterror())})")
    try:
        spec = inp.spec()
        w, h = spec.width, spec.height
        if w <= 0 or h <= 0 or spec.nchannels <= 0:
            raise HeightfieldError(f"image {path} is empty ({w}x{h}, {spec.nchannels} channels)")
        if w * h > height_grid.MAX_TEXELS or max(w, h) > MAX_SIDE:
            raise HeightfieldError(
                f"image {path} is {w}x{h}: a heightfield takes at most {height_grid.MAX_TEXELS} texels "
                f"(4096x4096) and {MAX_SIDE} per side; scale the image down")
        first, count, weights = _channel_weights(spec, channel, path)
        with _quiet_stderr():
            px = inp.read_image(0, 0, first, first + count, oiio.FLOAT)
        err = inp.geterror()
        if px is None or err:
            raise HeightfieldError(f"image {path} is truncated or corrupt ({first_line(err)})")
    finally:
        inp.close()
    # The decoded pixels go through an ImageBuf so the weighting and the flip run in C++.
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, count, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, count), px)
    if weights:
        buf = oiio.ImageBufAlgo.channel_sum(buf, weights)
    buf = oiio.ImageBufAlgo.flip(buf)  # files store the top row first; grids the bottom row
    out = buf.get_pixels(oiio.FLOAT)
    if out is None or buf.has_error:
        raise HeightfieldError(f"image {path}: cannot convert its pixels ({first_line(buf.geterror())})")
    data = array("f")
    data.frombytes(memoryview(out).cast("B"))
    return w, h, data


height_grid.register_reader(read_heights)


# --- the max pyramid and cone maps ------------------------------------------------------------

def max_pyramid(grid):
    """Levels 1..L of block maxima (level l: blocks of 2^l x 2^l texels, ceil(W/2^l) x
    ceil(H/2^l) of them), L the first level of one block; as [(w, h, array('f'))]."""
    levels = []
    cur, cw, ch = grid.values, grid.width, grid.height
    for _ in range((max(grid.width, grid.height) - 1).bit_length()):
        nw, nh = (cw + 1) // 2, (ch + 1) // 2
        out = array("f", bytes(4 * nw * nh))
        for y in range(nh):
            r0 = cur[2 * y * cw:(2 * y + 1) * cw]
            r1 = cur[(2 * y + 1) * cw:(2 * y + 2) * cw] if 2 * y + 1 < ch else r0
            m = list(map(max, r0, r1))
            if cw % 2:
                m.append(m[-1])
            out[y * nw:(y + 1) * nw] = array("f", map(max, m[0::2], m[1::2]))
        levels.append((nw, nh, out))
        cur, cw, ch = out, nw, nh
    return levels


def pyramid_atlas(levels):
    """The levels side by side along x in one (width, height, array('f')) image."""
    if not levels:
        return 1, 1, array("f", [0.0])
    width = sum(w for w, _, _ in levels)
    height = levels[0][1]
    atlas = array("f", bytes(4 * width * height))
    x0 = 0
    for w, h, data in levels:
        for y in range(h):
            atlas[y * width + x0:y * width + x0 + w] = data[y * w:(y + 1) * w]
        x0 += w
    return width, height, atlas


def max_pyramid_levels(grid):
    return range((max(grid.width, grid.height) - 1).bit_length())


def cone_radius(grid):
    n = max(grid.width, grid.height)
    return n if n <= EXACT_BELOW else CONE_RADIUS


class Textures:
    """The heightfield textures of one moderngl context, by content key."""

    def __init__(self, ctx):
        import moderngl
        self._moderngl = moderngl
        self.ctx = ctx
        self._grids = OrderedDict()  # grid key -> {"heights": tex, ("cones", relaxed): tex}
        self._programs = {}   # map pass name -> (program, vertex array)
        self.cone_passes = 0  # cone maps computed (tests and benchmarks count them)

    def release(self):
        for entry in self._grids.values():
            for tex in entry.values():
                tex.release()
        self._grids.clear()
        for prog, vao in self._programs.values():
            vao.release()
            prog.release()
        self._programs.clear()

    def _entry(self, grid):
        entry = self._grids.get(grid.key)
        if entry is None:
            entry = self._grids[grid.key] = {}
            while len(self._grids) > KEEP_GRIDS:
                _, old = self._grids.popitem(last=False)
                for tex in old.values():
                    tex.release()
        else:
            self._grids.move_to_end(grid.key)
        return entry

    def mesh_grid(self, grid):
        """A mesh grid's R32F 3D texture (texelFetch only: trilinear in the shader), kept by the
        grid's key with the heightfields' textures."""
        entry = self._entry(grid)
        if "grid" not in entry:
            tex = self.ctx.texture3d(grid.size, 1, data=grid.values.tobytes(), dtype="f4")
            tex.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
            tex.repeat_x = tex.repeat_y = tex.repeat_z = False
            entry["grid"] = tex
        return entry["grid"]

    def _texture(self, w, h, data, components=1):
        tex = self.ctx.texture((w, h), components, data=data.tobytes(), dtype="f4")
        tex.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
        tex.repeat_x = tex.repeat_y = False
        return tex

    def heights(self, grid):
        entry = self._entry(grid)
        if "heights" not in entry:
            entry["heights"] = self._texture(grid.width, grid.height, grid.values)
        return entry["heights"]

    def reach(self, grid, rho):
        """The reach map for spacings in the ratio rho = dx/dy: two fragment passes
        (glsl/heightfield/reach.glsl), computed on first use."""
        entry = self._entry(grid)
        key = ("reach", float(rho))
        if key not in entry:
            heights = self.heights(grid)
            norm = math.sqrt(grid.slope_x ** 2 + (rho * grid.slope_y) ** 2)
            corners = self._texture(grid.width, grid.height, array("f", bytes(4 * grid.width * grid.height)))
            out = self._texture(grid.width, grid.height, array("f", bytes(16 * grid.width * grid.height)), 4)
            try:
                heights.use(location=0)
                self._pass("corners", grid, corners, {"uHeights": 0, "uRho": float(rho),
                                                      "uInvNorm": 1.0 / norm if norm > 0.0 else 0.0})
                corners.use(location=0)
                self._pass("reach", grid, out, {"uCorners": 0, "uCap": height_grid.REACH_CAP})
            finally:
                corners.release()
            entry[key] = out
        return entry[key]

    def reach_values(self, grid, rho):
        """The reach map as array('f'), REACH_LEVELS floats per grid point (tests)."""
        data = array("f")
        data.frombytes(self.reach(grid, rho).read())
        return data

    def cones(self, grid, relaxed):
        entry = self._entry(grid)
        key = ("cones", bool(relaxed))
        if key not in entry:
            entry[key] = self._compute_cones(grid, relaxed)
        return entry[key]

    def _program(self, name):
        """The fragment programs of the map passes: "cones", "corners", "reach"."""
        if name not in self._programs:
            if name == "cones":
                parts = [library.functions()[n] for n in library.closure(["hfValue"])]
                parts.append(library.read("heightfield/cones.glsl"))
            else:
                parts = [f"#define HF_{name.upper()} 1", library.read("heightfield/reach.glsl")]
            prog = self.ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader="\n".join([GLSL_VERSION] + parts))
            self._programs[name] = (prog, self.ctx.vertex_array(prog, []))
        return self._programs[name]

    def _pass(self, name, grid, target, uniforms):
        """Draw one map pass into target (grid-sized), tile by tile."""
        prog, vao = self._program(name)
        for key, value in uniforms.items():
            if key in prog:
                prog[key].value = value
        fbo = self.ctx.framebuffer(color_attachments=[target])
        try:
            fbo.use()
            for y in range(0, grid.height, MAP_TILE):
                for x in range(0, grid.width, MAP_TILE):
                    # The viewport places the tile in the map; gl_FragCoord is the texel.
                    self.ctx.viewport = (x, y, min(MAP_TILE, grid.width - x), min(MAP_TILE, grid.height - y))
                    vao.render(mode=self._moderngl.TRIANGLES, vertices=3)
                    self.ctx.finish()  # one tile at a time: no watchdog sees the whole map
        finally:
            fbo.release()

    def _compute_cones(self, grid, relaxed):
        heights = self.heights(grid)
        pw, ph, pdata = pyramid_atlas(max_pyramid(grid))
        pyramid = self._texture(pw, ph, pdata)
        out = self._texture(grid.width, grid.height, array("f", bytes(8 * grid.width * grid.height)), 2)
        try:
            heights.use(location=0)
            pyramid.use(location=1)
            self._pass("cones", grid, out, {
                "uHeights": 0, "uPyramid": 1, "uLevels": len(max_pyramid_levels(grid)),
                "uRadius": cone_radius(grid), "uRelaxed": int(bool(relaxed)), "uExitSteps": EXIT_STEPS,
                "uTop": grid.vmax})
        finally:
            pyramid.release()
        self.cone_passes += 1
        return out

    def cone_ratios(self, grid, relaxed):
        """The cone map's ratios (grid spacings per value) as array('f'), bottom row first:
        tests compare them with Python."""
        data = array("f")
        data.frombytes(self.cones(grid, relaxed).read())
        return data[0::2]

    # --- filling a program's slots --------------------------------------------------------------

    def bind(self, prog, compiled, graph):
        """Upload (or find) every texture the compiled scene samples, bind each sampler to its
        own unit and set the texture-derived vec4s. Slots the program does not use (the cone
        map of a probe, which traces no rays) are left alone, so nothing is computed for them."""
        bindings = []
        for slot in compiled.textures:
            if slot.name not in prog:
                continue
            node = graph.nodes[slot.node]
            P = graph.resolved(slot.node)  # constant links folded in
            if node.type == "mesh_grid":  # a mesh grid's 3D texture (glsl/meshfield/textures.py)
                mgrid = mesh_grid.grid_for(P, graph.base_dir, slot.node)
                if slot.glsl_type == "vec4":
                    prog[slot.name].value = tuple(float(x) for x in mgrid.uniforms()[slot.role])
                else:
                    bindings.append((slot.name, self.mesh_grid(mgrid)))
                continue
            grid = height_grid.grid_for(P, graph.base_dir, slot.node)
            if slot.glsl_type == "vec4":
                prog[slot.name].value = tuple(float(x) for x in grid.info(P.size, P.height))
                continue
            if slot.role == "cones" and P.method in CONE_METHODS:
                tex = self.cones(grid, CONE_METHODS[P.method])
            elif slot.role == "reach":
                dx, dy = grid.spacing(P.size)
                tex = self.reach(grid, dx / dy)
            else:  # heights, and the cones slot of a method that does not read it
                tex = self.heights(grid)
            bindings.append((slot.name, tex))
        # The cone passes above bind textures and framebuffers of their own: bind last.
        for unit, (name, tex) in enumerate(bindings, FIRST_UNIT):
            tex.use(location=unit)
            prog[name].value = unit

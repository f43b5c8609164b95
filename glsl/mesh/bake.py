"""Bake to mesh: any SDF tree becomes a closed triangle mesh.

The distance field is sampled on a regular grid on the GPU with the same generated map() the
renderer draws, one slab of z layers at a time, so memory stays bounded at 256^3 and beyond
(pass 1, glsl/mesh/sample.glsl). A second pass gives every cell of the slab its
marching-cubes key (bake_classify.glsl); the empty cells read back as zero bytes, which a
byte search skips at C speed, so Python only visits cells the surface crosses and the Python
work grows with the surface, not the volume. Triangles come from glsl/mesh/marching_cubes.py,
whose cell table is derived so that neighbouring cells always agree: meshes of closed shapes
are closed, manifold and wound outward, with one vertex per crossed grid edge, shared by index.
Smooth normals are the field's gradient at each vertex, on the GPU (bake_normals.glsl).

Two extractions share the passes. Marching cubes (the default, the fast one): its vertices lie
on grid edges where the field crosses zero, so a shared face needs nothing but the face itself
to agree, which is what makes the manifold guarantee provable; it pays with corners and edges
bevelled by up to a voxel. Dual contouring (method="dual_contouring",
glsl/mesh/dual_contouring.py) builds on the same cells: one vertex per surface loop of a cell,
placed by a QEF over hermite data from one more GPU pass (hermite.glsl: the root of map()
on each crossed edge and its gradient there), so boxes and booleans keep sharp edges and
corners; its mesh is the dual of the marching-cubes polygons, manifold for the same reason.

The outermost layer of grid points is always outside, so a shape that the box cuts is closed
with a flat cap at the box face: every bake is closed.
"""
import math
import re
import struct
import time
from array import array
from dataclasses import dataclass, field

from ..render.renderer import GLSL_VERSION, Renderer
from ..scene import codegen, library
from . import dual_contouring as dc
from . import marching_cubes as mc
from . import simplify

MIN_RESOLUTION = 8
MAX_RESOLUTION = 2048
# Auto bounds are padded by this many voxels on each side: a couple, so the surface never
# meets the boundary layer, and a fraction, so faces that lie exactly on the shape's bounds
# (the common case for boxes) fall between grid planes instead of on one, where float noise in
# the sign of a zero distance would fray them into slivers.
PAD_VOXELS = 2.31
# A crossing is kept at least this far (in voxels) from either end of its edge: two crossings
# near one grid point then never share a position, even in float32, and no triangle collapses.
T_MIN, T_MAX = 0.01, 0.99
SLAB_TEXELS = 1 << 22  # grid points per slab: 16 MiB of float32 samples read back at a time
NORMAL_CHUNK = 1024 * 1024  # vertices per normals draw
# Finite-difference step of the smooth normals, in voxels. A whole voxel, not less: at a sharp
# edge the gradient jumps from one face's normal to the other's within the bevel that marching
# cubes cuts, and a short step hands neighbouring bevel vertices opposite normals, which
# interpolate across the triangles into a sawtooth. A voxel-wide step blends them.
NORMAL_STEP = 1.0
FORCED = 1e-20  # the value of boundary points that would be inside (see bake_sample.glsl)
FORCED32 = struct.unpack("f", struct.pack("f", FORCED))[0]
NORMALS = ("smooth", "flat")
METHODS = ("marching_cubes", "dual_contouring")
# Central-difference step of dual contouring's hermite normals, in voxels: short, so a crossing
# next to a sharp edge still sees its own face's normal (the QEF needs the true planes), long
# enough that float32 rounding in map() (about 1e-7 of the coordinates) stays below 0.1 degree.
HERMITE_STEP = 0.01
_ACTIVE = re.compile(rb"[^\x00]+")


class MeshError(Exception):
    """A problem with a bake request: str() is one readable line."""


@dataclass(frozen=True)
class Grid:
    """A regular grid of (cells[0] + 1) x (cells[1] + 1) x (cells[2] + 1) points."""
    origin: tuple   # world position of point (0, 0, 0)
    step: tuple     # voxel size per axis
    cells: tuple    # cells per axis

    def point(self, i, j, k):
        return tuple(self.origin[a] + (i, j, k)[a] * self.step[a] for a in range(3))

    @property
    def hi(self):
        return tuple(self.origin[a] + self.cells[a] * self.step[a] for a in range(3))

    @property
    def voxel(self):
        return max(self.step)

    def is_boundary(self, i, j, k):
        return 0 in (i, j, k) or i == self.cells[0] or j == self.cells[1] or k == self.cells[2]


def grid_for(graph, resolution, bounds=None):
    """The grid to bake graph at: `resolution` cells along the longest axis of the box, near
    cubic voxels. bounds: ((x0, y0, z0), (x1, y1, z1)) to bake inside (the mesh is the shape
    clipped to it), or None for the shape's own bounds, padded by PAD_VOXELS."""
    if isinstance(resolution, bool) or not isinstance(resolution, int):
        raise MeshError(f"the resolution must be a whole number, not {resolution!r}")
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        raise MeshError(f"the resolution must be between {MIN_RESOLUTION} and {MAX_RESOLUTION} "
                        f"cells along the longest axis, not {resolution}")
    if bounds is None:
        lo, hi = graph.bounds()
        if not all(math.isfinite(v) for v in lo + hi):
            raise MeshError("the shape is unbounded (an infinite plane or repetition reaches past "
                            "any box): give bounds to bake inside")
        longest = max(hi[a] - lo[a] for a in range(3))
        if not longest > 0.0:
            raise MeshError("the shape's bounds have no size: there is nothing to bake")
        pad = PAD_VOXELS * longest / (resolution - 2 * PAD_VOXELS)
        lo = tuple(v - pad for v in lo)
        hi = tuple(v + pad for v in hi)
    else:
        lo, hi = (tuple(float(v) for v in b) for b in bounds)
        if not all(math.isfinite(v) for v in lo + hi):
            raise MeshError("the bounds must be finite numbers")
        if not all(hi[a] > lo[a] for a in range(3)):
            raise MeshError(f"the bounds must have x1 > x0, y1 > y0 and z1 > z0; got "
                            f"{' '.join(f'{v:g}' for v in lo + hi)}")
    ext = tuple(hi[a] - lo[a] for a in range(3))
    h = max(ext) / resolution
    cells = tuple(max(1, round(e / h)) for e in ext)
    return Grid(lo, tuple(ext[a] / cells[a] for a in range(3)), cells)


def resolution_for_voxel(graph, voxel_size, bounds=None):
    """The resolution (cells along the longest axis) whose voxels are about voxel_size metres,
    for the same box grid_for() bakes in (the shape's bounds with their padding, or bounds)."""
    if not (isinstance(voxel_size, (int, float)) and voxel_size > 0 and math.isfinite(voxel_size)):
        raise MeshError(f"the voxel size must be a distance above 0, not {voxel_size!r}")
    if bounds is None:
        lo, hi = graph.bounds()
        if not all(math.isfinite(v) for v in lo + hi):
            raise MeshError("the shape is unbounded (an infinite plane or repetition reaches past "
                            "any box): give bounds to bake inside")
        # The padding is PAD_VOXELS voxels on each side of the shape's extent.
        longest = max(hi[a] - lo[a] for a in range(3)) + 2 * PAD_VOXELS * voxel_size
    else:
        longest = max(float(bounds[1][a]) - float(bounds[0][a]) for a in range(3))
    n = math.ceil(longest / voxel_size - 1e-9)
    if not MIN_RESOLUTION <= n <= MAX_RESOLUTION:
        raise MeshError(f"a voxel of {voxel_size:g} m makes {n} cells along the longest side; the bake "
                        f"takes {MIN_RESOLUTION} to {MAX_RESOLUTION}")
    return n


@dataclass
class Mesh:
    """Triangles over shared vertices. Arrays are flat: xyz per vertex, three vertex indices
    per triangle (counter-clockwise seen from outside), a unit normal per vertex or None."""
    vertices: array
    triangles: array
    normals: array = None
    grid: Grid = None
    # Linear RGB per triangle (flat), the scene's colour at the triangle's centre, or None.
    # Per face, not per vertex: where two materials meet, the border runs along triangle edges
    # and stays sharp instead of blending across a triangle.
    face_colors: array = None
    cancelled: bool = False
    warnings: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)

    @property
    def vertex_count(self):
        return len(self.vertices) // 3

    @property
    def triangle_count(self):
        return len(self.triangles) // 3

    def centroids(self):
        """The centre of each triangle, flat xyz."""
        v, t = self.vertices, self.triangles
        out = array("f", bytes(4 * len(t)))
        for n in range(0, len(t), 3):
            a, b, c = 3 * t[n], 3 * t[n + 1], 3 * t[n + 2]
            out[n] = (v[a] + v[b] + v[c]) / 3.0
            out[n + 1] = (v[a + 1] + v[b + 1] + v[c + 1]) / 3.0
            out[n + 2] = (v[a + 2] + v[b + 2] + v[c + 2]) / 3.0
        return out

    def _tris(self):
        v, t = self.vertices, self.triangles
        for n in range(0, len(t), 3):
            a, b, c = 3 * t[n], 3 * t[n + 1], 3 * t[n + 2]
            yield (v[a], v[a + 1], v[a + 2]), (v[b], v[b + 1], v[b + 2]), (v[c], v[c + 1], v[c + 2])

    def volume(self):
        """Enclosed volume: the sum of the signed tetrahedra from the origin to each triangle
        (positive when the winding is outward)."""
        s = 0.0
        for a, b, c in self._tris():
            s += (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2])
                  + a[2] * (b[0] * c[1] - b[1] * c[0]))
        return s / 6.0

    def area(self):
        s = 0.0
        for a, b, c in self._tris():
            u = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
            w = (c[0] - a[0], c[1] - a[1], c[2] - a[2])
            s += math.sqrt((u[1] * w[2] - u[2] * w[1]) ** 2 + (u[2] * w[0] - u[0] * w[2]) ** 2
                           + (u[0] * w[1] - u[1] * w[0]) ** 2)
        return 0.5 * s

    def topology_problems(self, limit=5):
        """What keeps the mesh from being a closed, oriented 2-manifold, as readable lines
        (at most `limit` of each kind); [] when it is one. Checks: every directed edge used by
        exactly one triangle and its reverse by exactly one other (closed, consistent winding,
        two faces per edge), the triangles around each vertex forming a single fan, no
        degenerate triangle, no two vertices at one position, no unused vertex."""
        t = self.triangles
        directed = {}
        out, bad_tri = [], 0
        for n in range(0, len(t), 3):
            a, b, c = t[n], t[n + 1], t[n + 2]
            if a == b or b == c or a == c:
                bad_tri += 1
                continue
            for e in ((a, b), (b, c), (c, a)):
                directed[e] = directed.get(e, 0) + 1
        if bad_tri:
            out.append(f"{bad_tri} triangles repeat a vertex")
        reused = [e for e, n in directed.items() if n > 1]
        if reused:
            out.append(f"{len(reused)} directed edges are used by more than one triangle, e.g. {reused[:limit]}")
        open_edges = [e for e in directed if (e[1], e[0]) not in directed]
        if open_edges:
            out.append(f"{len(open_edges)} edges have no opposite triangle (open or flipped), e.g. {open_edges[:limit]}")
        # The link of a vertex: for each triangle (a, b, c) at a, the link edge b -> c. One
        # closed cycle per vertex is a disc; several cycles are sheets touching at the vertex.
        link = {}
        for n in range(0, len(t), 3):
            a, b, c = t[n], t[n + 1], t[n + 2]
            link.setdefault(a, {})[b] = c
            link.setdefault(b, {})[c] = a
            link.setdefault(c, {})[a] = b
        pinched = []
        for v, nxt in link.items():
            start = next(iter(nxt))
            e, steps = start, 0
            while e in nxt and steps <= len(nxt):
                e = nxt[e]
                steps += 1
                if e == start:
                    break
            if steps != len(nxt) or e != start:
                pinched.append(v)
        if pinched:
            out.append(f"{len(pinched)} vertices join more than one fan of triangles, e.g. {pinched[:limit]}")
        unused = self.vertex_count - len(link)
        if unused:
            out.append(f"{unused} vertices belong to no triangle")
        v = self.vertices
        positions = {tuple(v[i:i + 3]) for i in range(0, len(v), 3)}
        if len(positions) != self.vertex_count:
            out.append(f"{self.vertex_count - len(positions)} vertices repeat another's position")
        return out


class _Extractor:
    """Turns slabs of samples and cell keys into vertices and triangles. The slabs must come in
    order of z; a vertex is made the first time a cell needs its grid edge and found again by
    the edge's key, kept for two grid layers only (no cell further up can reach it)."""

    def __init__(self, grid):
        self.grid = grid
        nx, ny, _ = grid.cells
        px, rows = nx + 1, ny + 1
        strides = (1, px, px * rows)
        # Per cube edge: which layer dict holds it, its key within the layer relative to the
        # cell's, the sample offsets of its two ends relative to the cell's corner 0, its axis
        # and the grid offset of its first end.
        self.edge_records = []
        for a, b, axis in mc.EDGES:
            ax, ay, az = mc.CORNERS[a]
            sa = (az * rows + ay) * px + ax
            self.edge_records.append((az, (ay * px + ax) * 3 + axis, sa, sa + strides[axis], axis, ax, ay, az))
        self.entries = {}
        self.vertices = array("f")
        self.triangles = array("i")
        self.caps = {}          # vertex -> outward normal of the box face it caps
        self._k = -2
        self._cur, self._nxt = {}, {}
        self.cells_visited = 0

    def _entry(self, key):
        edges, tris, centres = mc.cell(key)
        recs = tuple(self.edge_records[e] for e in edges)
        return recs, tuple(i for t in tris for i in t), centres

    def add_slab(self, k0, layers, samples, cells):
        """samples: float32 values of grid layers k0 .. k0 + layers (x fastest, then y).
        cells: two bytes per cell of layers k0 .. k0 + layers - 1: the case (0 when the surface
        misses the cell) and the joined ambiguous faces."""
        grid = self.grid
        nx, ny, _ = grid.cells
        px, rows = nx + 1, ny + 1
        per_layer = nx * ny
        ox, oy, oz = grid.origin
        hx, hy, hz = grid.step
        cases, faces = cells[0::2], cells[1::2]
        entries, make_entry = self.entries, self._entry
        verts, tris, caps = self.vertices, self.triangles, self.caps
        S = samples
        nverts = len(verts) // 3
        cur, nxt, kcur = self._cur, self._nxt, self._k
        visited = 0
        for run in _ACTIVE.finditer(cases):
            start, end = run.span()
            visited += end - start
            for idx in range(start, end):
                key = cases[idx] | (faces[idx] << 8)
                entry = entries.get(key)
                if entry is None:
                    entry = entries[key] = make_entry(key)
                recs, flat, centres = entry
                l, rem = divmod(idx, per_layer)
                j, i = divmod(rem, nx)
                k = k0 + l
                if k != kcur:
                    cur, nxt = (nxt, {}) if k == kcur + 1 else ({}, {})
                    kcur = k
                sbase = (l * rows + j) * px + i
                kbase = (j * px + i) * 3
                ids = []
                for dz, koff, sa, sb, axis, ax, ay, az in recs:
                    layer = nxt if dz else cur
                    v = layer.get(kbase + koff)
                    if v is None:
                        fa, fb = S[sbase + sa], S[sbase + sb]
                        t = fa / (fa - fb)
                        if not T_MIN <= t <= T_MAX:  # also NaN, which lands mid-edge
                            t = T_MIN if t < T_MIN else T_MAX if t > T_MAX else 0.5
                        x, y, z = ox + (i + ax) * hx, oy + (j + ay) * hy, oz + (k + az) * hz
                        if axis == 0:
                            x += t * hx
                        elif axis == 1:
                            y += t * hy
                        else:
                            z += t * hz
                        verts.extend((x, y, z))
                        v = nverts
                        nverts += 1
                        layer[kbase + koff] = v
                        if fb == FORCED32 or fa == FORCED32:
                            # The outside end is a boundary point: this crossing is on a cap,
                            # whose normal points from the inside end to the outside one.
                            s = 1.0 if fb == FORCED32 else -1.0
                            caps[v] = (s if axis == 0 else 0.0, s if axis == 1 else 0.0, s if axis == 2 else 0.0)
                    ids.append(v)
                for loop in centres:
                    n = len(loop)
                    cx = sum(verts[3 * ids[q]] for q in loop) / n
                    cy = sum(verts[3 * ids[q] + 1] for q in loop) / n
                    cz = sum(verts[3 * ids[q] + 2] for q in loop) / n
                    verts.extend((cx, cy, cz))
                    ids.append(nverts)
                    nverts += 1
                tris.extend([ids[q] for q in flat])
        self._cur, self._nxt, self._k = cur, nxt, kcur
        self.cells_visited += visited


# --- CPU sampling (tests, and a reference for the GPU passes) -----------------------------------

def cpu_slab(grid, value, k0, layers):
    """What the two GPU passes produce for one slab, computed in Python: value(i, j, k) gives
    the field at a grid point. Returns (samples, cells)."""
    nx, ny, _ = grid.cells
    samples = array("f")
    for k in range(k0, k0 + layers + 1):
        for j in range(ny + 1):
            for i in range(nx + 1):
                d = value(i, j, k)
                if grid.is_boundary(i, j, k) and not d > 0.0:
                    d = FORCED
                samples.append(d)
    px, plane = nx + 1, (nx + 1) * (ny + 1)
    cells = bytearray()
    for l in range(layers):
        for j in range(ny):
            for i in range(nx):
                base = l * plane + j * px + i
                vals = [samples[base + c_x + c_y * px + c_z * plane] for c_x, c_y, c_z in mc.CORNERS]
                key = mc.classify(vals)
                cells += bytes((key & 255, key >> 8))
    return samples, bytes(cells)


def extract_cpu(grid, value, layers=4, method="marching_cubes", hermite=None):
    """A mesh from a field given per grid point, all in Python (no GPU): tests of the
    extraction on random sign patterns, and slabs of any thickness. For dual contouring,
    hermite(points) gives (t, normals) per crossing from the flat (x, y, z, axis) list of
    crossed edges (see DualExtractor.crossings()); without it, linear roots and axis normals."""
    ex = _Extractor(grid) if method == "marching_cubes" else dc.DualExtractor(grid, FORCED32)
    nz = grid.cells[2]
    for k0 in range(0, nz, layers):
        n = min(layers, nz - k0)
        samples, cells = cpu_slab(grid, value, k0, n)
        ex.add_slab(k0, n, samples, cells)
    if method == "marching_cubes":
        return Mesh(ex.vertices, ex.triangles, None, grid)
    t, nrm = hermite(ex.crossings()) if hermite is not None else (None, None)
    verts, tris, _, _ = ex.finish(t, nrm)
    return Mesh(verts, tris, None, grid)


# --- the GPU passes -----------------------------------------------------------------------------

def _set(prog, **values):
    """Set the uniforms a program uses (the compiler drops unused ones)."""
    for name, value in values.items():
        if name in prog:
            prog[name].value = value


class _GpuPasses:
    """The sampling, classification and normal programs for one compiled scene, with the
    textures of one slab size. GL objects made here are released by release(); programs
    belong to the renderer's cache."""

    def __init__(self, renderer, graph, grid, colors=False):
        self.r, self.grid, self.graph = renderer, grid, graph
        moderngl = renderer._moderngl
        ctx = renderer.ctx
        # mapMaterial() only when colours are asked for: it doubles the scene code to compile.
        self.compiled = codegen.generate(graph, params="block", material=colors)
        scene = self.compiled.source
        self.sample_prog, self.sample_vao = renderer._program(
            "\n".join([GLSL_VERSION, scene, library.read("mesh/sample.glsl")]), self.compiled)
        self.classify_prog, self.classify_vao = renderer._program(
            "\n".join([GLSL_VERSION, library.read("mesh/classify.glsl")]), self.compiled)
        self._normal_source = "\n".join([GLSL_VERSION, scene, library.read("mesh/normals.glsl")])
        self._hermite_source = "\n".join([GLSL_VERSION, scene, library.read("mesh/hermite.glsl")])
        self._color_source = "\n".join([GLSL_VERSION, scene, library.read("mesh/colors.glsl")]) if colors else None
        nx, ny, nz = grid.cells
        limit = min(ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384), *ctx.info.get("GL_MAX_VIEWPORT_DIMS", (16384, 16384)))
        if nx + 1 > limit or 2 * (ny + 1) > limit:
            raise MeshError(f"a {nx}x{ny}x{nz} grid is more than this GPU's {limit}-texel textures hold")
        per_layer = (nx + 1) * (ny + 1)
        self.layers = max(1, min(nz, SLAB_TEXELS // per_layer - 1, limit // (ny + 1) - 1))
        self._objects = []
        self.samples_tex = self._texture((nx + 1, (ny + 1) * (self.layers + 1)), 1, "f4")
        self.samples_fbo = self._keep(ctx.framebuffer(color_attachments=[self.samples_tex]))
        self.cells_tex = self._texture((nx, ny * self.layers), 2, "f1")
        self.cells_fbo = self._keep(ctx.framebuffer(color_attachments=[self.cells_tex]))
        self.nearest = (moderngl.NEAREST, moderngl.NEAREST)
        _set(self.sample_prog, uGridOrigin=tuple(map(float, grid.origin)), uGridStep=tuple(map(float, grid.step)),
             uGridCells=tuple(map(int, grid.cells)), uForced=FORCED)
        _set(self.classify_prog, uGridCells=tuple(map(int, grid.cells)), uSamples=0)
        renderer._upload_params(self.compiled)

    def _keep(self, obj):
        self._objects.append(obj)
        return obj

    def _texture(self, size, components, dtype, data=None):
        tex = self._keep(self.r.ctx.texture(size, components, data=data, dtype=dtype))
        tex.filter = (self.r._moderngl.NEAREST, self.r._moderngl.NEAREST)
        return tex

    def release(self):
        for obj in reversed(self._objects):
            obj.release()
        self._objects.clear()

    def slab(self, k0, layers):
        """Samples of grid layers k0 .. k0 + layers and the keys of the cells between them."""
        nx, ny, _ = self.grid.cells
        ctx = self.r.ctx
        w, h = nx + 1, (ny + 1) * (layers + 1)
        self.samples_fbo.use()
        ctx.viewport = (0, 0, w, h)
        self.sample_prog["uLayer0"].value = int(k0)
        # the scene's textures (heightfields, mesh grids), on units above the samples' 0
        self.r._bind_textures(self.sample_prog, self.compiled, self.graph)
        self.samples_fbo.use()
        self.sample_vao.render(vertices=3)
        self.samples_tex.use(location=0)
        self.cells_fbo.use()
        ctx.viewport = (0, 0, nx, ny * layers)
        self.classify_vao.render(vertices=3)
        samples = array("f")
        samples.frombytes(self.samples_fbo.read(viewport=(0, 0, w, h), components=1, dtype="f4"))
        cells = self.cells_fbo.read(viewport=(0, 0, nx, ny * layers), components=2, dtype="f1")
        return samples, cells

    def normals(self, vertices, step):
        """Unit gradients of the field at the vertices (flat xyz), NORMAL_CHUNK at a time."""
        prog, vao = self.r._program(self._normal_source, self.compiled)
        _set(prog, uNormalStep=float(step), uPoints=0)
        out = self._per_point(prog, vao, vertices, 3)
        return array("f", (v for q in range(0, len(out), 4) for v in out[q:q + 3]))

    def colors(self, points):
        """The scene's linear RGB at points (flat xyz), as flat rgb."""
        prog, vao = self.r._program(self._color_source, self.compiled)
        _set(prog, uPoints=0)
        out = self._per_point(prog, vao, points, 3)
        return array("f", (v for q in range(0, len(out), 4) for v in out[q:q + 3]))

    def hermite(self, edges, grad_step):
        """Dual contouring's hermite data for crossed edges given as flat (x, y, z, axis):
        (t per edge, unit gradient per edge as flat xyz)."""
        prog, vao = self.r._program(self._hermite_source, self.compiled)
        _set(prog, uGridStep=tuple(map(float, self.grid.step)), uGradStep=float(grad_step), uEdges=0)
        out = self._per_point(prog, vao, edges, 4)
        t = array("f", out[0::4])
        nrm = array("f", (v for q in range(0, len(out), 4) for v in out[q + 1:q + 4]))
        return t, nrm

    def _per_point(self, prog, vao, data, components):
        """Draw prog once per item of data (flat, `components` floats each) into an RGBA float
        texture, NORMAL_CHUNK items at a time: the four outputs per item, flat."""
        out = array("f")
        n = len(data) // components
        ctx = self.r.ctx
        for start in range(0, n, NORMAL_CHUNK):
            count = min(NORMAL_CHUNK, n - start)
            width = min(count, 1024)
            height = (count + width - 1) // width
            chunk_in = data[components * start:components * (start + count)]
            chunk_in.extend(array("f", bytes(4 * components * (width * height - count))))  # the last row's tail
            points = ctx.texture((width, height), components, data=chunk_in.tobytes(), dtype="f4")
            target = ctx.texture((width, height), 4, dtype="f4")
            fbo = ctx.framebuffer(color_attachments=[target])
            try:
                points.filter = target.filter = self.nearest
                self.r._bind_textures(prog, self.compiled, self.graph)
                points.use(location=0)
                fbo.use()
                ctx.viewport = (0, 0, width, height)
                vao.render(vertices=3)
                chunk = array("f")
                chunk.frombytes(fbo.read(components=4, dtype="f4"))
                out.extend(chunk[:4 * count])
            finally:
                fbo.release()
                target.release()
                points.release()
        return out


def bake(graph, resolution=128, bounds=None, normals="smooth", renderer=None,
         progress=None, cancel=None, method="marching_cubes", colors=False, tolerance=None,
         target_triangles=None):
    """Bake graph's output to a Mesh. resolution: cells along the longest axis of the box.
    bounds: ((x0, y0, z0), (x1, y1, z1)) to bake inside, else the shape's bounds (required
    when the shape is unbounded). normals: "smooth" (the field's gradient per vertex) or
    "flat" (none). renderer: a glsl.render.renderer.Renderer to use (default: a new EGL one, released
    after). progress(done, total) is called after each slab and after the normals pass;
    cancel() is asked before each, and when it returns True the bake stops and returns a Mesh with
    cancelled=True. method: "marching_cubes" (the default: fast, vertices on grid edges,
    sharp edges bevelled by up to a voxel) or "dual_contouring" (glsl/mesh/dual_contouring.py:
    a vertex per cell and sheet placed by hermite data from a further GPU pass, so edges and
    corners stay sharp). colors: also sample the scene's colour at each triangle's centre
    (Mesh.face_colors). tolerance: simplify (glsl/mesh/simplify.py) while every vertex stays
    within this many metres of the planes of the triangles it replaces, so flat and gently
    curved regions lose their triangles and detail keeps them; target_triangles: simplify down
    to about this many triangles (with tolerance, whichever stops first). Raises MeshError,
    SceneError, RenderError with a readable line."""
    if normals not in NORMALS:
        raise MeshError(f"normals must be one of {', '.join(NORMALS)}, not {normals!r}")
    if method not in METHODS:
        raise MeshError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    if tolerance is not None and not (isinstance(tolerance, (int, float)) and tolerance > 0 and math.isfinite(tolerance)):
        raise MeshError(f"the tolerance must be a distance above 0 in metres, not {tolerance!r}")
    if target_triangles is not None and (isinstance(target_triangles, bool) or not isinstance(target_triangles, int)
                                         or target_triangles < 4):
        raise MeshError(f"the target must be a whole number of triangles, 4 or more, not {target_triangles!r}")
    graph.check()
    grid = grid_for(graph, resolution, bounds)
    own = renderer is None
    if own:
        renderer = Renderer()
    try:
        renderer.current()
        return _bake(renderer, graph, grid, normals, progress, cancel, method, colors, tolerance, target_triangles)
    finally:
        if own:
            renderer.release()


def _bake(renderer, graph, grid, normals, progress, cancel, method="marching_cubes", colors=False,
          tolerance=None, target_triangles=None):
    t0 = time.perf_counter()
    passes = _GpuPasses(renderer, graph, grid, colors)
    mesh = Mesh(array("f"), array("i"), None, grid)
    dual = method == "dual_contouring"
    try:
        ex = dc.DualExtractor(grid, FORCED32) if dual else _Extractor(grid)
        nz = grid.cells[2]
        slabs = list(range(0, nz, passes.layers))
        simplifying = tolerance is not None or target_triangles is not None
        steps = (len(slabs) + (1 if normals == "smooth" else 0) + (1 if dual else 0) + (1 if colors else 0)
                 + (1 if simplifying else 0))
        t_gpu = t_py = 0.0
        for n, k0 in enumerate(slabs):
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            layers = min(passes.layers, nz - k0)
            t1 = time.perf_counter()
            samples, cells = passes.slab(k0, layers)
            t2 = time.perf_counter()
            ex.add_slab(k0, layers, samples, cells)
            t_gpu += t2 - t1
            t_py += time.perf_counter() - t2
            if progress is not None:
                progress(n + 1, steps)
        caps = {}
        if dual:
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            t1 = time.perf_counter()
            t, hn = passes.hermite(ex.crossings(), HERMITE_STEP * min(grid.step))
            t2 = time.perf_counter()
            mesh.vertices, mesh.triangles, _, _ = ex.finish(t, hn)
            mesh.timings["hermite"] = t2 - t1
            t_py += time.perf_counter() - t2
            if progress is not None:
                progress(len(slabs) + 1, steps)
        else:
            mesh.vertices, mesh.triangles = ex.vertices, ex.triangles
            caps = ex.caps
        mesh.timings.update({"sample": t_gpu, "extract": t_py, "cells": ex.cells_visited})
        if simplifying and mesh.triangle_count:
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            t1 = time.perf_counter()
            mesh.timings["triangles_before_simplify"] = mesh.triangle_count
            mesh.vertices, mesh.triangles = simplify.simplify(
                mesh.vertices, mesh.triangles, tolerance, target_triangles, cancel)
            caps = {}  # vertices were renumbered; the caps' normals come from the gradient
            mesh.timings["simplify"] = time.perf_counter() - t1
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            if progress is not None:
                progress(len(slabs) + (1 if dual else 0) + 1, steps)
        if mesh.triangle_count == 0:
            mesh.warnings.append("the surface does not cross the box: the mesh is empty")
        if normals == "smooth" and mesh.vertex_count:
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            t3 = time.perf_counter()
            nrm = passes.normals(mesh.vertices, NORMAL_STEP * min(grid.step))
            for v, (x, y, z) in caps.items():
                nrm[3 * v:3 * v + 3] = array("f", (x, y, z))
            mesh.normals = nrm
            mesh.timings["normals"] = time.perf_counter() - t3
        if colors and mesh.triangle_count:
            if cancel is not None and cancel():
                mesh.cancelled = True
                return mesh
            t3 = time.perf_counter()
            mesh.face_colors = passes.colors(mesh.centroids())
            mesh.timings["colors"] = time.perf_counter() - t3
        if progress is not None:
            progress(steps, steps)
        mesh.timings["total"] = time.perf_counter() - t0
        return mesh
    finally:
        passes.release()


def sample_grid(renderer, graph, grid, k0=0, layers=None):
    """The GPU's samples of grid layers k0 .. k0 + layers as a flat float32 array (x fastest,
    boundary points forced outside as the bake sees them): tests compare it with the CPU."""
    passes = _GpuPasses(renderer, graph, grid)
    try:
        layers = min(passes.layers, grid.cells[2] - k0, passes.layers if layers is None else layers)
        samples, cells = passes.slab(k0, layers)
        return samples, cells
    finally:
        passes.release()

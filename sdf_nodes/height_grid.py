"""Height grids for the heightfield node: the pure-Python half (the GPU half is glsl/heightfield/textures.py).

A HeightGrid is a W x H grid of heights ("values"; 1.0 is `height` metres in the world), row 0
at the -Y edge of the node's extent and row H-1 at +Y, so an image read bottom row first
(OpenGL's order) looks from above as it does on screen: its top row lies toward +Y. Grid point
(0, 0) sits on the (-X, -Y) corner of the extent and (W-1, H-1) on the (+X, +Y) corner; between
grid points the surface is bilinear. The CPU evaluator samples it here; the GPU samples the
same numbers from an R32F texture with the same arithmetic (glsl/scene/heightfield.glsl).

Grids come from a function sampled at `resolution` points per side (waves, noise, ridges: the
"mathematical function" of docs/heightfield.md) or from an image file. Image files are decoded by a reader that
another package registers (glsl registers OpenImageIO's), because this package stays standard
library only. Both kinds are cached by what decides their content: the file's absolute path,
modification time, size and channel, or the function's parameters.
"""
import math
import operator
import os
import random
from array import array
from collections import OrderedDict

from .errors import HeightfieldError, node_name

# Images larger than this are refused (with the node, the file, its size and this limit in the
# message) instead of read: a 16k x 16k image would take 1 GiB as floats here, 1 GiB more as a
# texture and as much again as its cone map. 4096 x 4096 is 64 MiB of floats.
MAX_TEXELS = 4096 * 4096
# The distance bound's view of the terrain's steepness (HeightGrid.bound): distances to cells
# steeper than 1/2, 1/4, 1/8, 1/16 of the steepest, each capped at this many spacings.
REACH_LEVELS = 4
REACH_CAP = 16
SQRT_HALF = math.sqrt(0.5)
CACHE_BYTES = 256 * 1024 * 1024  # grids kept in memory, least recently used dropped first
CHANNELS = ("luminance", "r", "g", "b", "a")
SOURCES = ("image", "waves", "noise", "ridges")
# Rec. 709 luma weights: heights are data, so they apply to the stored values, not to
# linearised colours.
LUMA = (0.2126, 0.7152, 0.0722)


class HeightGrid:
    __slots__ = ("width", "height", "values", "vmin", "vmax", "slope_x", "slope_y", "key", "_reach")

    def __init__(self, width, height, values, key):
        if len(values) != width * height:
            raise ValueError(f"{width}x{height} grid needs {width * height} values, got {len(values)}")
        self.width, self.height, self.values, self.key = width, height, values, key
        self.vmin = min(values)
        self.vmax = max(values)
        self.slope_x, self.slope_y = _slopes(values, width, height)
        self._reach = None

    def texel(self, i, j):
        return self.values[j * self.width + i]

    def sample(self, u, v):
        """Bilinear value at texel coordinates (u, v), clamped to the grid: the arithmetic of
        hfValue in glsl/scene/heightfield.glsl."""
        w, h = self.width, self.height
        u = min(max(u, 0.0), w - 1.0)
        v = min(max(v, 0.0), h - 1.0)
        i0 = min(max(int(math.floor(u)), 0), max(w - 2, 0))
        j0 = min(max(int(math.floor(v)), 0), max(h - 2, 0))
        i1, j1 = min(i0 + 1, w - 1), min(j0 + 1, h - 1)
        fx, fy = u - i0, v - j0
        vals = self.values
        a, b = vals[j0 * w + i0], vals[j0 * w + i1]
        c, d = vals[j1 * w + i0], vals[j1 * w + i1]
        lo = a + (b - a) * fx
        hi = c + (d - c) * fx
        return lo + (hi - lo) * fy

    def texel_coords(self, x, y, size):
        """Texel coordinates of a point (x, y) in the node's frame (centre at the origin)."""
        return ((x / size[0] + 0.5) * (self.width - 1), (y / size[1] + 0.5) * (self.height - 1))

    def spacing(self, size):
        """World distance between grid points along X and Y (the whole extent for a single
        column or row, which has no neighbours to be distant from)."""
        return (size[0] / max(self.width - 1, 1), size[1] / max(self.height - 1, 1))

    def lipschitz(self, size, height):
        """The largest slope |grad s| of the world surface s = offset + height * value.

        A bilinear cell's x-derivative is a blend of its two x-edges' differences (and the same
        for y), so no point of the surface is steeper than the largest neighbour difference
        along x combined with the largest along y."""
        dx, dy = self.spacing(size)
        gx = height * self.slope_x / dx
        gy = height * self.slope_y / dy
        return math.sqrt(gx * gx + gy * gy)

    def corner_steepness(self, rho):
        """Per grid point, the steepest of the (up to four) cells around it, as a fraction of
        the steepest anywhere: a cell's steepness is sqrt(ax^2 + (rho ay)^2), ax and ay the
        larger |difference| of its two x-edges and of its two y-edges, rho = dx/dy (the world
        scale cancels in the fraction). Stored as float32, as the GPU pass (heightfield_reach.glsl)
        computes it."""
        w, h, vals = self.width, self.height, self.values
        cw, ch = max(w - 1, 1), max(h - 1, 1)
        norm = math.sqrt(self.slope_x ** 2 + (rho * self.slope_y) ** 2)
        inv = 1.0 / norm if norm > 0.0 else 0.0
        cells = []
        for j in range(ch):
            r0 = vals[j * w:(j + 1) * w]
            r1 = vals[min(j + 1, h - 1) * w:(min(j + 1, h - 1) + 1) * w]
            if w > 1:
                ax = map(max, map(abs, map(operator.sub, r0[1:], r0[:-1])),
                         map(abs, map(operator.sub, r1[1:], r1[:-1])))
                dy = list(map(abs, map(operator.sub, r1, r0)))
                ay = map(max, dy[:-1], dy[1:])
            else:
                ax, ay = [0.0], map(abs, map(operator.sub, r1, r0))
            cells.append([math.sqrt(x * x + rho * rho * y * y) * inv for x, y in zip(ax, ay)])
        out = array("f", bytes(4 * w * h))
        for j in range(h):
            rows = [cells[c] for c in (j - 1, j) if 0 <= c < ch]
            for i in range(w):
                out[j * w + i] = max(row[c] for row in rows for c in (i - 1, i) if 0 <= c < cw)
        return out

    def reach(self, rho):
        """Per grid point and threshold level k = 1..REACH_LEVELS, the distance in grid spacings
        (capped at REACH_CAP) to the nearest corner of a cell steeper than 2^-k of the steepest:
        REACH_LEVELS floats per point. Exact Euclidean distance transforms (Felzenszwalb and
        Huttenlocher), so it equals the GPU's windowed search (heightfield_reach.glsl)."""
        if self._reach is None:
            self._reach = {}
        if rho not in self._reach:
            corners = self.corner_steepness(rho)
            w, h = self.width, self.height
            out = array("f", bytes(4 * REACH_LEVELS * w * h))
            for k in range(REACH_LEVELS):
                limit = 0.5 ** (k + 1)
                dist = _capped_edt([c > limit for c in corners], w, h, REACH_CAP)
                out[k::REACH_LEVELS] = dist
            self._reach[rho] = out
        return self._reach[rho]

    def bound(self, u, v, gap, size, height):
        """A 1-Lipschitz lower bound of the distance from a point a vertical gap `gap` above (or
        below) the surface at texel coordinates (u, v); the arithmetic of hfBound in
        glsl/scene/heightfield.glsl, where the argument is written out."""
        a = abs(gap)
        L = self.lipschitz(size, height)
        best = a / math.sqrt(1.0 + L * L)
        dx, dy = self.spacing(size)
        reach = self.reach(dx / dy)
        unit = min(dx, dy)
        diagonal = math.hypot(dx, dy)
        w, h = self.width, self.height
        uc, vc = min(max(u, 0.0), w - 1.0), min(max(v, 0.0), h - 1.0)
        i0 = min(max(int(math.floor(uc)), 0), max(w - 2, 0))
        j0 = min(max(int(math.floor(vc)), 0), max(h - 2, 0))
        i1, j1 = min(i0 + 1, w - 1), min(j0 + 1, h - 1)
        fx, fy = uc - i0, vc - j0
        n = REACH_LEVELS
        near = []
        for k in range(n):
            a0, b0 = reach[n * (j0 * w + i0) + k], reach[n * (j0 * w + i1) + k]
            c0, d0 = reach[n * (j1 * w + i0) + k], reach[n * (j1 * w + i1) + k]
            lo = a0 + (b0 - a0) * fx
            hi = c0 + (d0 - c0) * fx
            near.append(((lo + (hi - lo) * fy) * unit - diagonal) * SQRT_HALF)
        k2 = L * L
        for k in range(REACH_LEVELS):
            k2 *= 0.25
            best = max(best, min(near[k], a / math.sqrt(1.0 + k2)))
        return best if gap >= 0.0 else -best

    def info(self, size, height):
        """The numbers the shader needs from the grid, as one vec4: the scale 1/sqrt(1+L^2) that
        turns a vertical distance into a distance bound, the smallest and largest value, and
        the factor that turns a cone ratio stored in texel/value units into world units."""
        L = self.lipschitz(size, height)
        dx, dy = self.spacing(size)
        cone_scale = min(dx, dy) / height if height > 0.0 else 1e6
        return (1.0 / math.sqrt(1.0 + L * L), self.vmin, self.vmax, cone_scale)


def _slopes(values, w, h):
    """Largest |difference| between neighbours along X and along Y. map() over slices keeps the
    loops in C: a 4096 x 4096 grid takes about a second."""
    sx = 0.0
    if w > 1:
        for j in range(h):
            row = values[j * w:(j + 1) * w]
            sx = max(sx, max(map(abs, map(operator.sub, row[1:], row[:-1]))))
    sy = 0.0
    if h > 1:
        sy = max(map(abs, map(operator.sub, values[w:], values[:-w])))
    return float(sx), float(sy)


def _capped_edt(mask, w, h, cap):
    """Euclidean distance (grid spacings) from every point to the nearest point where mask is
    true, min(distance, cap). Column distances first, then along rows the lower envelope of
    parabolas; columns farther than cap count as cap + 1, which changes no distance below cap."""
    far = float(cap + 1)
    col = [far] * (w * h)
    for x in range(w):
        d = far
        for y in range(h):
            d = 0.0 if mask[y * w + x] else min(d + 1.0, far)
            col[y * w + x] = d
        d = far
        for y in range(h - 1, -1, -1):
            d = 0.0 if mask[y * w + x] else min(d + 1.0, far)
            if d < col[y * w + x]:
                col[y * w + x] = d
    out = [0.0] * (w * h)
    cap2 = float(cap * cap)
    v = [0] * w
    z = [0.0] * (w + 1)
    for y in range(h):
        f = [c * c for c in col[y * w:(y + 1) * w]]
        k = 0
        v[0] = 0
        z[0], z[1] = -1e30, 1e30
        for q in range(1, w):
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            while s <= z[k]:  # z[0] is -infinity: the loop stops at the first parabola
                k -= 1
                s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = 1e30
        k = 0
        for q in range(w):
            while z[k + 1] < q:
                k += 1
            p = v[k]
            d2 = (q - p) * (q - p) + f[p]
            out[y * w + q] = math.sqrt(d2) if d2 < cap2 else float(cap)
    return array("f", out)


# --- the node's parameters as a grid -------------------------------------------------------------

_readers = []
_cache = OrderedDict()
_cache_bytes = [0]


def register_reader(read):
    """Install the function that decodes image files: read(path, channel) -> (width, height,
    array('f') of width*height values, bottom row first). It raises HeightfieldError (or any
    exception whose text is one readable line) for files it cannot decode. The last one
    registered wins."""
    _readers.append(read)


def resolve_path(image, base_dir):
    """An image parameter as an absolute path: relative paths are relative to the scene file's
    directory (Graph.base_dir), or to the working directory for a graph that has none."""
    if os.path.isabs(image):
        return os.path.normpath(image)
    return os.path.normpath(os.path.join(base_dir or os.getcwd(), image))


def file_message(image, base_dir):
    """What is wrong with an image parameter before decoding it (missing, not a file, empty),
    or None. Graph.validate reports these; decoding errors come when the grid is loaded."""
    path = resolve_path(image, base_dir)
    shown = image if image == path else f"{image} ({path})"
    try:
        st = os.stat(path)
    except OSError:
        return f"image file {shown} not found"
    if not os.path.isfile(path):
        return f"image {shown} is not a file"
    if st.st_size == 0:
        return f"image file {shown} is empty (0 bytes)"
    return None


def grid_for(P, base_dir=None, node_id="?"):
    """The HeightGrid of a heightfield's resolved parameters, from the cache when its content
    cannot have changed."""
    if P.source == "image":
        if not P.image:
            raise HeightfieldError(f"node {node_name(node_id)}: source is image but no image file is set")
        problem = file_message(P.image, base_dir)
        if problem:
            raise HeightfieldError(f"node {node_name(node_id)}: {problem}")
        path = resolve_path(P.image, base_dir)
        st = os.stat(path)
        key = ("image", path, st.st_mtime_ns, st.st_size, P.channel)
        grid = _cached(key)
        if grid is None:
            grid = _store(key, _read(path, P, node_id, key))
        return grid
    key = ("function", P.source, float(P.frequency), int(P.octaves), float(P.gain), int(P.seed),
           int(P.resolution))
    grid = _cached(key)
    if grid is None:
        n = int(P.resolution)
        grid = _store(key, HeightGrid(n, n, function_values(P.source, n, P.frequency, int(P.octaves),
                                                            P.gain, int(P.seed)), key))
    return grid


def attach(P, graph, node_id):
    """Give a heightfield's resolved parameters their grid and the numbers derived from it, as
    the CPU evaluator's distance function reads them."""
    P.grid = grid_for(P, getattr(graph, "base_dir", None), node_id)
    P.hf_info = P.grid.info(P.size, P.height)
    return P


def _read(path, P, node_id, key):
    if not _readers:
        raise HeightfieldError(f"node {node_name(node_id)}: no image reader is available to read {P.image} "
                               "(importing glsl.heightfield installs OpenImageIO's)")
    try:
        w, h, data = _readers[-1](path, P.channel)
    except HeightfieldError as e:
        raise HeightfieldError(f"node {node_name(node_id)}: {e}") from None
    if w * h > MAX_TEXELS:  # a reader should refuse from the header already; this is the backstop
        raise HeightfieldError(f"node {node_name(node_id)}: image {P.image} is {w}x{h}, more than the "
                               f"{MAX_TEXELS} texels (4096x4096) a heightfield takes")
    bad = next((x for x in data if not math.isfinite(x)), None)
    if bad is not None:
        raise HeightfieldError(f"node {node_name(node_id)}: image {P.image} holds a non-finite value ({bad})")
    return HeightGrid(w, h, data, key)


def _cached(key):
    grid = _cache.get(key)
    if grid is not None:
        _cache.move_to_end(key)
    return grid


def _store(key, grid):
    _cache[key] = grid
    _cache_bytes[0] += 4 * len(grid.values)
    while _cache_bytes[0] > CACHE_BYTES and len(_cache) > 1:
        _, old = _cache.popitem(last=False)
        _cache_bytes[0] -= 4 * len(old.values)
    return grid


def clear_cache():
    _cache.clear()
    _cache_bytes[0] = 0


# --- function sources ----------------------------------------------------------------------------
# Each gives values spanning [0, 1], like an image's, on an n x n grid over the extent (u, v in [0, 1]).
# `frequency` counts features across the extent; each further octave doubles it and multiplies
# its amplitude by `gain`. Loops are arranged so the per-texel work is a few list lookups: a
# 256 x 256 grid of 5-octave noise takes a fraction of a second in pure Python.

def function_values(source, n, frequency, octaves, gain, seed):
    if source not in ("waves", "noise", "ridges"):
        raise ValueError(source)
    total = array("f", bytes(4 * n * n))
    acc = [0.0] * (n * n)
    amplitude = 1.0
    for k in range(octaves):
        f = frequency * (2 ** k)
        rng = random.Random(seed * 7919 + k)
        if source == "waves":
            _add_waves(acc, n, f, amplitude, rng)
        else:
            _add_value_noise(acc, n, f, amplitude, rng, ridged=(source == "ridges"))
        amplitude *= gain
    # Stretched to span exactly [0, 1], so `height` is the relief from lowest to highest point
    # (a sum of octaves of noise otherwise crowds around its mean).
    lo, hi = min(acc), max(acc)
    scale = 1.0 / (hi - lo) if hi > lo else 0.0
    for i, a in enumerate(acc):
        total[i] = (a - lo) * scale
    return total


def _coords(n):
    return [i / (n - 1) if n > 1 else 0.5 for i in range(n)]


def _add_waves(acc, n, f, amplitude, rng):
    px, py = rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi)
    cols = [math.sin(2 * math.pi * f * u + px) for u in _coords(n)]
    for j, v in enumerate(_coords(n)):
        row = amplitude * math.cos(2 * math.pi * f * v + py)
        base = j * n
        for i, c in enumerate(cols):
            acc[base + i] += row * c


def _smooth(t):
    return t * t * (3.0 - 2.0 * t)


def _add_value_noise(acc, n, f, amplitude, rng, ridged):
    """Value noise: random values on a lattice of f x f cells, blended with smoothstep weights.
    Ridged noise folds it, 1 - |2v - 1|, so its maxima are sharp crests."""
    cells = max(int(math.ceil(f)), 1) + 1
    lattice = [[rng.random() for _ in range(cells + 1)] for _ in range(cells + 1)]
    cols = []
    for u in _coords(n):
        x = u * f
        a = min(int(x), cells - 1)
        cols.append((a, _smooth(x - a)))
    for j, v in enumerate(_coords(n)):
        y = v * f
        b = min(int(y), cells - 1)
        t = _smooth(y - b)
        r0, r1 = lattice[b], lattice[b + 1]
        base = j * n
        for i, (a, s) in enumerate(cols):
            lo = r0[a] + (r0[a + 1] - r0[a]) * s
            hi = r1[a] + (r1[a + 1] - r1[a]) * s
            val = lo + (hi - lo) * t
            if ridged:
                val = 1.0 - abs(2.0 * val - 1.0)
                val *= val
            acc[base + i] += amplitude * val

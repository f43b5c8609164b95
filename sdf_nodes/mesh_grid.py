"""Distance grids of meshes: the Mesh Grid node's data, the pure-Python half.

A MeshGrid is an nx x ny x nz lattice of signed distances (negative inside) in a mesh's local
space: grid point (i, j, k) lies at lo + h * (i, j, k), h the voxel size (the same along every
axis), so hi = lo + h * (n - 1). Between grid points the field is trilinear, with the
arithmetic of mgValue in glsl/scene/meshgrid.glsl, so the CPU evaluator and the GPU read the
same numbers. The GPU half, which samples a mesh into a grid, is glsl/meshfield/.

The distance at a point q (the node's frame is the mesh's local space):
  inside the grid's box   the trilinear value;
  outside it              max(b + m, v - b), b the (exact) distance to the box, v the value at
                          the nearest point of the box and m the smallest value on the box's
                          boundary. Both terms are lower bounds of the distance to a surface
                          lying inside the box (a path to it crosses the boundary: at least b
                          plus the boundary's distance; and the field is 1-Lipschitz), so the
                          node combines with every boolean and domain operation.

Files: `.sdfgrid` (docs/mesh-object.md): the 8 bytes b"SDFGRID\\0", a little-endian uint32 N,
N bytes of UTF-8 JSON {"version": 1, "size": [nx, ny, nz], "lo": [x, y, z], "voxel": h, ...},
then nx*ny*nz little-endian float32, x fastest, then y, then z. Standard library only (array +
json), exact float32 values, one file per grid that numpy reads with
np.fromfile(path, "<f4", offset=12 + N); a VDB or NRRD file would need a library this package
does not have, and an NPY header has no room for the grid's placement.
"""
import json
import math
import os
import struct
import sys
from array import array
from collections import OrderedDict

from .errors import SceneError, node_name

MAGIC = b"SDFGRID\x00"
VERSION = 1
EXTENSION = ".sdfgrid"
# What one grid may hold: 512^3 float32 is 512 MiB, more than a 3D texture of most devices
# takes (GL_MAX_3D_TEXTURE_SIZE is 2048 on current GPUs and llvmpipe, but memory is the limit).
MAX_VOXELS = 512 ** 3
MAX_SIDE = 2048
CACHE_BYTES = 512 * 1024 * 1024


class MeshGridError(SceneError):
    """A mesh grid cannot be had (file missing, corrupt, too large); one readable line."""


class MeshGrid:
    __slots__ = ("size", "lo", "voxel", "values", "key", "meta", "_boundary_min")

    def __init__(self, size, lo, voxel, values, key=None, meta=None):
        nx, ny, nz = (int(x) for x in size)
        if min(nx, ny, nz) < 2:
            raise MeshGridError(f"a mesh grid needs at least 2 points per side, got {nx}x{ny}x{nz}")
        if len(values) != nx * ny * nz:
            raise MeshGridError(f"{nx}x{ny}x{nz} grid needs {nx * ny * nz} values, got {len(values)}")
        if not (voxel > 0.0 and math.isfinite(voxel)) or not all(math.isfinite(x) for x in lo):
            raise MeshGridError(f"a mesh grid's placement must be finite (lo {tuple(lo)}, voxel {voxel})")
        if not isinstance(values, array) or values.typecode != "f":
            values = array("f", values)
        self.size = (nx, ny, nz)
        self.lo = tuple(float(x) for x in lo)
        self.voxel = float(voxel)
        self.values = values
        self.key = key
        self.meta = dict(meta or {})
        self._boundary_min = None

    @property
    def hi(self):
        return tuple(self.lo[a] + self.voxel * (self.size[a] - 1) for a in range(3))

    @property
    def nbytes(self):
        return 4 * len(self.values)

    def value(self, i, j, k):
        nx, ny, _ = self.size
        return self.values[(k * ny + j) * nx + i]

    def boundary_min(self):
        """The smallest value on the grid's six faces (m in the bound outside the box)."""
        if self._boundary_min is None:
            nx, ny, nz = self.size
            v = self.values
            best = math.inf
            plane = nx * ny
            best = min(best, min(v[0:plane]), min(v[(nz - 1) * plane:nz * plane]))
            for k in range(nz):
                base = k * plane
                best = min(best, min(v[base:base + nx]), min(v[base + (ny - 1) * nx:base + plane]))
                best = min(best, min(v[base:base + plane:nx]), min(v[base + nx - 1:base + plane:nx]))
            self._boundary_min = float(best)
        return self._boundary_min

    def sample(self, q):
        """Trilinear value at a point of the local space, clamped to the grid: mgValue's arithmetic."""
        nx, ny, nz = self.size
        h, lo = self.voxel, self.lo
        idx, frac = [], []
        for a, n in enumerate((nx, ny, nz)):
            c = min(max((q[a] - lo[a]) / h, 0.0), n - 1.0)
            i0 = min(max(int(math.floor(c)), 0), n - 2)
            idx.append(i0)
            frac.append(c - i0)
        i, j, k = idx
        fx, fy, fz = frac
        v, row, plane = self.values, nx, nx * ny
        b = (k * ny + j) * nx + i
        c000, c100 = v[b], v[b + 1]
        c010, c110 = v[b + row], v[b + row + 1]
        c001, c101 = v[b + plane], v[b + plane + 1]
        c011, c111 = v[b + plane + row], v[b + plane + row + 1]
        x00 = c000 + (c100 - c000) * fx
        x10 = c010 + (c110 - c010) * fx
        x01 = c001 + (c101 - c001) * fx
        x11 = c011 + (c111 - c011) * fx
        y0 = x00 + (x10 - x00) * fy
        y1 = x01 + (x11 - x01) * fy
        return y0 + (y1 - y0) * fz

    def distance(self, q):
        """The node's distance at q (see the module's doc): the value inside the box, a bound outside."""
        lo, hi = self.lo, self.hi
        c = tuple(min(max(q[a], lo[a]), hi[a]) for a in range(3))
        b = math.sqrt(sum((q[a] - c[a]) ** 2 for a in range(3)))
        v = self.sample(c)
        if b <= 0.0:
            return v
        return max(b + self.boundary_min(), v - b)

    def uniforms(self):
        """The two vec4s the shader reads (glsl/scene/meshgrid.glsl): (lo, 1/voxel), (hi, m)."""
        return {"mg_lo": self.lo + (1.0 / self.voxel,), "mg_hi": self.hi + (self.boundary_min(),)}

    # --- files ----------------------------------------------------------------------------------

    def header(self):
        d = {"version": VERSION, "size": list(self.size), "lo": list(self.lo), "voxel": self.voxel,
             "dtype": "float32-le", "order": "x fastest, then y, then z", "sign": "negative inside"}
        d.update({k: v for k, v in self.meta.items() if k not in d})
        return d

    def save(self, path):
        head = json.dumps(self.header(), sort_keys=True).encode("utf-8")
        data = self.values
        if sys.byteorder != "little":
            data = array("f", data)
            data.byteswap()
        tmp = f"{path}.tmp{os.getpid()}"
        with open(tmp, "wb") as f:
            f.write(MAGIC + struct.pack("<I", len(head)) + head)
            data.tofile(f)
        os.replace(tmp, path)  # readers never see half a file
        return path


def read_header(path):
    """(header dict, offset of the values) of a .sdfgrid file; MeshGridError for anything else."""
    try:
        with open(path, "rb") as f:
            start = f.read(12)
            if len(start) < 12 or start[:8] != MAGIC:
                raise MeshGridError(f"{path} is not a mesh grid file (.sdfgrid)")
            (n,) = struct.unpack("<I", start[8:12])
            if n > 1 << 20:
                raise MeshGridError(f"{path}: header of {n} bytes is too long")
            raw = f.read(n)
    except OSError as e:
        raise MeshGridError(f"{path}: cannot read ({e.strerror})") from None
    try:
        head = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise MeshGridError(f"{path}: the header is not valid JSON") from None
    if not isinstance(head, dict) or head.get("version") != VERSION:
        raise MeshGridError(f"{path}: mesh grid version {head.get('version') if isinstance(head, dict) else '?'} "
                            f"is not supported (this add-on reads version {VERSION})")
    try:
        size = tuple(int(x) for x in head["size"])
        lo = tuple(float(x) for x in head["lo"])
        voxel = float(head["voxel"])
        assert len(size) == 3 and len(lo) == 3
    except (KeyError, TypeError, ValueError, AssertionError):
        raise MeshGridError(f"{path}: the header lacks size, lo or voxel") from None
    check_size(size, path)
    head["size"], head["lo"], head["voxel"] = size, lo, voxel
    return head, 12 + n


def check_size(size, what="the grid"):
    n = size[0] * size[1] * size[2]
    if n > MAX_VOXELS or max(size) > MAX_SIDE:
        raise MeshGridError(f"{what} is {size[0]}x{size[1]}x{size[2]}: a mesh grid takes at most "
                            f"{MAX_VOXELS} voxels (512^3) and {MAX_SIDE} per side")


def load(path, key=None):
    head, offset = read_header(path)
    size = head["size"]
    count = size[0] * size[1] * size[2]
    values = array("f")
    try:
        with open(path, "rb") as f:
            f.seek(offset)
            values.fromfile(f, count)
    except EOFError:
        raise MeshGridError(f"{path} is truncated (expected {count} values)") from None
    except OSError as e:
        raise MeshGridError(f"{path}: cannot read ({e.strerror})") from None
    if sys.byteorder != "little":
        values.byteswap()
    if not all(map(math.isfinite, values)):
        raise MeshGridError(f"{path} holds a non-finite distance")
    meta = {k: v for k, v in head.items() if k not in ("size", "lo", "voxel")}
    return MeshGrid(size, head["lo"], head["voxel"], values, key, meta)


# --- the node's parameter as a grid ---------------------------------------------------------------

_cache = OrderedDict()
_cache_bytes = [0]
_headers = {}


def resolve_path(path, base_dir):
    if os.path.isabs(path):
        return os.path.normpath(path)
    return os.path.normpath(os.path.join(base_dir or os.getcwd(), path))


def file_message(path, base_dir):
    """What is wrong with a grid parameter before reading the values, or None."""
    full = resolve_path(path, base_dir)
    shown = path if path == full else f"{path} ({full})"
    if not os.path.isfile(full):
        return f"mesh grid file {shown} not found"
    try:
        read_header(full)
    except MeshGridError as e:
        return str(e)
    return None


def _key(full):
    st = os.stat(full)
    return (full, st.st_mtime_ns, st.st_size)


def grid_for(P, base_dir=None, node_id="?"):
    """The MeshGrid of a mesh grid node's resolved parameters, cached by path, mtime and size."""
    if not P.grid:
        raise MeshGridError(f"node {node_name(node_id)}: no mesh grid file is set")
    full = resolve_path(P.grid, base_dir)
    try:
        key = _key(full)
    except OSError:
        raise MeshGridError(f"node {node_name(node_id)}: mesh grid file {P.grid} not found") from None
    grid = _cache.get(key)
    if grid is not None:
        _cache.move_to_end(key)
        return grid
    try:
        grid = load(full, key)
    except MeshGridError as e:
        raise MeshGridError(f"node {node_name(node_id)}: {e}") from None
    _cache[key] = grid
    _cache_bytes[0] += grid.nbytes
    while _cache_bytes[0] > CACHE_BYTES and len(_cache) > 1:
        _, old = _cache.popitem(last=False)
        _cache_bytes[0] -= old.nbytes
    return grid


def box_for(P, base_dir=None):
    """(lo, hi) of the grid a node names, from the file's header alone, or None."""
    if not P.grid:
        return None
    full = resolve_path(P.grid, base_dir)
    try:
        key = _key(full)
    except OSError:
        return None
    box = _headers.get(key)
    if box is None:
        try:
            head, _ = read_header(full)
        except MeshGridError:
            return None
        lo, h, n = head["lo"], head["voxel"], head["size"]
        box = _headers[key] = (lo, tuple(lo[a] + h * (n[a] - 1) for a in range(3)))
    return box


def attach(P, graph, node_id):
    P.mesh_grid = grid_for(P, getattr(graph, "base_dir", None), node_id)
    return P


def clear_cache():
    _cache.clear()
    _headers.clear()
    _cache_bytes[0] = 0

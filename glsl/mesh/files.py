"""Mesh files in pure Python: OBJ (text) and PLY (binary little-endian or ASCII), written from
and read back into glsl.mesh.bake.Mesh. The readers cover what the writers write (and the common
subset of other tools' files: triangles and polygons, optional normals), enough for tests and
round trips, not every corner of either format."""
import os
import sys
from array import array

from .bake import Mesh

FORMATS = (".obj", ".ply")


class MeshFileError(Exception):
    """A mesh file that cannot be written or read: str() is one readable line."""


def write_mesh(path, mesh, binary=True):
    ext = os.path.splitext(str(path))[1].lower()
    if ext == ".obj":
        return write_obj(path, mesh)
    if ext == ".ply":
        return write_ply(path, mesh, binary=binary)
    raise MeshFileError(f"{path}: the mesh file must end in .obj or .ply")


def _open(path, mode):
    try:
        return open(path, mode)
    except OSError as e:
        raise MeshFileError(f"{path}: cannot {'write' if 'w' in mode else 'read'} ({e.strerror})") from None


def _g(x):
    """Shortest text that reads back as the same float32."""
    return f"{x:.9g}"


def write_obj(path, mesh):
    """Vertices, vertex normals when the mesh has them (faces then name each normal with its
    vertex, v//vn), and 1-based triangles. Written in blocks: a 256^3 bake has millions of lines."""
    v, t, nrm = mesh.vertices, mesh.triangles, mesh.normals
    with _open(path, "w") as f:
        f.write(f"# SDF Raymarch bake: {mesh.vertex_count} vertices, {mesh.triangle_count} triangles\n")
        block = 3 * 65536
        for start in range(0, len(v), block):
            chunk = v[start:start + block]
            f.write("".join(f"v {_g(chunk[i])} {_g(chunk[i + 1])} {_g(chunk[i + 2])}\n" for i in range(0, len(chunk), 3)))
        if nrm is not None:
            for start in range(0, len(nrm), block):
                chunk = nrm[start:start + block]
                f.write("".join(f"vn {_g(chunk[i])} {_g(chunk[i + 1])} {_g(chunk[i + 2])}\n" for i in range(0, len(chunk), 3)))
            face = "f {0}//{0} {1}//{1} {2}//{2}\n"
        else:
            face = "f {0} {1} {2}\n"
        for start in range(0, len(t), block):
            chunk = t[start:start + block]
            f.write("".join(face.format(chunk[i] + 1, chunk[i + 1] + 1, chunk[i + 2] + 1) for i in range(0, len(chunk), 3)))


def _srgb8(x):
    """A linear colour channel as the 8-bit sRGB value PLY readers expect of `uchar red`."""
    x = min(max(x, 0.0), 1.0)
    x = 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055
    return int(round(255 * x))


def _linear(c):
    x = c / 255.0
    return x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4


def write_ply(path, mesh, binary=True):
    """PLY with float x y z (and nx ny nz when the mesh has normals) per vertex and a uchar-
    counted int list per face, then uchar red green blue per face when the mesh has face colours
    (8-bit sRGB, as PLY tools read them; per face so material borders stay sharp). The binary
    body is assembled with strided slice copies (no per-vertex Python work): vertex records
    interleave positions and normals, and each face record is the byte 3 followed by its three
    int32 indices (and its three colour bytes)."""
    v, t, nrm = mesh.vertices, mesh.triangles, mesh.normals
    nv, nt = mesh.vertex_count, mesh.triangle_count
    fc = getattr(mesh, "face_colors", None)
    rgb = bytes(_srgb8(x) for x in fc) if fc is not None else None
    props = ["x", "y", "z"] + (["nx", "ny", "nz"] if nrm is not None else [])
    header = ["ply", f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
              "comment SDF Raymarch bake", f"element vertex {nv}"]
    header += [f"property float {p}" for p in props]
    header += [f"element face {nt}", "property list uchar int vertex_indices"]
    header += [f"property uchar {c}" for c in ("red", "green", "blue")] if rgb is not None else []
    header += ["end_header"]
    with _open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        if binary:
            stride = len(props)
            rec = array("f", bytes(4 * stride * nv))
            for a in range(3):
                rec[a::stride] = v[a::3]
                if nrm is not None:
                    rec[3 + a::stride] = nrm[a::3]
            ints = array("i", t)
            if sys.byteorder != "little":
                rec.byteswap()
                ints.byteswap()
            f.write(rec.tobytes())
            raw = ints.tobytes()
            size = 13 if rgb is None else 16
            faces = bytearray(size * nt)
            faces[0::size] = b"\x03" * nt
            for b in range(12):
                faces[1 + b::size] = raw[b::12]
            if rgb is not None:
                for b in range(3):
                    faces[13 + b::size] = rgb[b::3]
            f.write(bytes(faces))
        else:
            lines = []
            for i in range(nv):
                vals = list(v[3 * i:3 * i + 3]) + (list(nrm[3 * i:3 * i + 3]) if nrm is not None else [])
                lines.append(" ".join(_g(x) for x in vals))
            tail = (lambda i: f" {rgb[3 * i]} {rgb[3 * i + 1]} {rgb[3 * i + 2]}") if rgb is not None else (lambda i: "")
            lines.extend(f"3 {t[3 * i]} {t[3 * i + 1]} {t[3 * i + 2]}{tail(i)}" for i in range(nt))
            f.write(("\n".join(lines) + "\n").encode("ascii"))


def read_mesh(path):
    ext = os.path.splitext(str(path))[1].lower()
    if ext == ".obj":
        return read_obj(path)
    if ext == ".ply":
        return read_ply(path)
    raise MeshFileError(f"{path}: not a .obj or .ply file")


def _triangulate_into(tris, idx):
    for k in range(1, len(idx) - 1):
        tris.extend((idx[0], idx[k], idx[k + 1]))


def read_obj(path):
    """Vertices, vertex normals (as indexed by the faces' first corner naming them, when every
    vertex has one) and faces (fanned into triangles)."""
    verts, normals, tris = array("f"), array("f"), array("i")
    vn_of = {}
    with _open(path, "r") as f:
        for n, line in enumerate(f, 1):
            parts = line.split()
            if not parts or parts[0].startswith("#"):
                continue
            try:
                if parts[0] == "v":
                    verts.extend(float(x) for x in parts[1:4])
                elif parts[0] == "vn":
                    normals.extend(float(x) for x in parts[1:4])
                elif parts[0] == "f":
                    idx = []
                    for corner in parts[1:]:
                        fields = corner.split("/")
                        vi = int(fields[0])
                        vi = vi - 1 if vi > 0 else len(verts) // 3 + vi
                        idx.append(vi)
                        if len(fields) == 3 and fields[2]:
                            ni = int(fields[2])
                            vn_of[vi] = ni - 1 if ni > 0 else len(normals) // 3 + ni
                    _triangulate_into(tris, idx)
            except (ValueError, IndexError):
                raise MeshFileError(f"{path}: line {n} is not valid OBJ: {line.strip()[:60]!r}") from None
    nv = len(verts) // 3
    out_normals = None
    if normals and len(vn_of) == nv:
        out_normals = array("f", bytes(12 * nv))
        for vi, ni in vn_of.items():
            out_normals[3 * vi:3 * vi + 3] = normals[3 * ni:3 * ni + 3]
    return Mesh(verts, tris, out_normals)


_PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
              "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
              "float": "f", "float32": "f", "double": "d", "float64": "d"}


def read_ply(path):
    """PLY vertices (x y z, optional nx ny nz) and faces, ASCII or binary little-endian."""
    import struct
    with _open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise MeshFileError(f"{path}: not a PLY file")
    body_start = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii", "replace").splitlines()
    fmt, elements = None, []
    for line in header:
        p = line.split()
        if not p:
            continue
        if p[0] == "format":
            fmt = p[1]
        elif p[0] == "element":
            elements.append((p[1], int(p[2]), []))
        elif p[0] == "property" and elements:
            elements[-1][2].append(tuple(p[1:]))
    if fmt not in ("ascii", "binary_little_endian"):
        raise MeshFileError(f"{path}: PLY format {fmt!r} is not read here")
    verts, normals, tris, colors = array("f"), array("f"), array("i"), array("f")
    try:
        if fmt == "ascii":
            tokens = data[body_start:].split()
            pos = 0
            for name, count, props in elements:
                for _ in range(count):
                    rec = {}
                    for prop in props:
                        if prop[0] == "list":
                            k = int(tokens[pos])
                            rec[prop[-1]] = [int(x) for x in tokens[pos + 1:pos + 1 + k]]
                            pos += 1 + k
                        else:
                            rec[prop[-1]] = float(tokens[pos])
                            pos += 1
                    _ply_record(name, rec, verts, normals, tris, colors)
        else:
            pos = body_start
            for name, count, props in elements:
                for _ in range(count):
                    rec = {}
                    for prop in props:
                        if prop[0] == "list":
                            ct, it = _PLY_TYPES[prop[1]], _PLY_TYPES[prop[2]]
                            (k,) = struct.unpack_from("<" + ct, data, pos)
                            pos += struct.calcsize(ct)
                            rec[prop[-1]] = list(struct.unpack_from(f"<{k}{it}", data, pos))
                            pos += k * struct.calcsize(it)
                        else:
                            t = _PLY_TYPES[prop[0]]
                            (rec[prop[-1]],) = struct.unpack_from("<" + t, data, pos)
                            pos += struct.calcsize(t)
                    _ply_record(name, rec, verts, normals, tris, colors)
    except (IndexError, ValueError, KeyError, struct.error):
        raise MeshFileError(f"{path}: the PLY body does not match its header") from None
    nv = len(verts) // 3
    m = Mesh(verts, tris, normals if len(normals) == 3 * nv and nv else None)
    if colors and len(colors) == len(tris):  # one colour per face, and every face a triangle
        m.face_colors = colors
    return m


def _ply_record(name, rec, verts, normals, tris, colors):
    if name == "vertex":
        verts.extend((rec["x"], rec["y"], rec["z"]))
        if "nx" in rec:
            normals.extend((rec["nx"], rec["ny"], rec["nz"]))
    elif name == "face":
        _triangulate_into(tris, rec.get("vertex_indices") or rec.get("vertex_index") or [])
        if "red" in rec and colors is not None:
            colors.extend(_linear(rec[c]) for c in ("red", "green", "blue"))

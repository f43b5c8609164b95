"""Dual contouring on the marching-cubes cells: sharp edges and corners, manifold by construction.

Method: Manifold Dual Contouring on a uniform grid (Schaefer, Ju and Warren 2007, without
their octree), with vertices placed by a quadratic error function (Ju, Losasso, Schaefer and
Warren 2002) over hermite data that the GPU computes from the same map() the renderer draws.

Why this variant and not plain dual contouring: plain DC makes one vertex per cell, and a cell
that the surface crosses in two sheets (thin walls, the saddles of booleans) then glues the
sheets at one vertex, which is not a manifold. Here a cell gets one vertex per surface loop of
its marching-cubes polygons (glsl/mesh/marching_cubes.py polygons(), the same table the fast
method draws), so:

- each crossed grid edge belongs to exactly one loop in each of the four cells around it, and
  its quad joins those four loop vertices;
- the mesh is the combinatorial dual of the marching-cubes polygon mesh (a vertex per MC
  polygon, a quad per MC vertex, an edge per MC segment on a cell face). The MC mesh is a closed
  2-manifold whatever the signs (see marching_cubes.py), and so is its dual, with one exception
  that the dual creates: a face with four crossings whose two segments belong to one loop on
  *both* sides would give two dual edges between the same two vertices (an edge of four quads).
  Such a face is found while the cells are read (a loop that runs through one face twice, seen
  from both cells); each of its two segments then gets a vertex of its own on the face, inserted
  into the two polygons the segment borders, so the two dual edges become four distinct ones.

Vertex placement: the crossings of a loop give points p_i (root of map() along the edge, found
on the GPU by false position) and unit normals n_i (map()'s gradient there). The vertex
minimises sum (n_i . (x - p_i))^2, solved as x = m + pinv(A^T A) A^T b about the mass point m
(the mean of the p_i), with the pseudo-inverse from a Jacobi eigen-decomposition that drops
eigenvalues below QEF_TRUNCATION of the largest: on a flat face only one direction is
constrained and the vertex is m moved onto the plane; on an edge two; at a corner three, and the
vertex lands on the corner. The result is kept inside the cell (shrunk by CLAMP_MARGIN so no two
cells' vertices meet on a shared face); a cell with several loops falls back to a loop's mass
point when its solution leaves the cell, so its vertices stay apart.

Each quad is split along the diagonal whose midpoint lies nearer the tangent plane at its
crossing: at a ridge or valley that is the diagonal on the feature line.
"""
import math
import re
from array import array

from . import marching_cubes as mc

# Eigenvalues of A^T A below this fraction of the largest are dropped (singular values below
# about 0.1 of the largest, the threshold of Ju et al.). Larger would round off shallow
# features; smaller lets noise in near-parallel normals throw the vertex along the surface.
QEF_TRUNCATION = 0.01
# Vertices stay this far (in voxels) inside their cell, so vertices of neighbouring cells never
# share a position even when both clamp to the face between them.
CLAMP_MARGIN = 1e-3

# The slot of a cell in the ring of four cells around a grid edge, from the corner of the cell
# the edge starts at, (its u, v bits) with u = axis + 1, v = axis + 2 (mod 3): slots run
# counter-clockwise about +axis, so an edge that goes from inside to outside (outward normal
# +axis) gets the quad (0, 1, 2, 3) and the other way round (3, 2, 1, 0).
_SLOT = {(1, 1): 0, (0, 1): 1, (0, 0): 2, (1, 0): 3}


def eigh3(a00, a01, a02, a11, a12, a22):
    """Eigenvalues and unit eigenvectors of a symmetric 3x3 matrix by cyclic Jacobi rotations:
    ([l0, l1, l2], [v0, v1, v2]). A few sweeps reach float precision for 3x3."""
    a = [[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]]
    v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # columns are the eigenvectors
    scale = abs(a00) + abs(a11) + abs(a22) + abs(a01) + abs(a02) + abs(a12)
    for _ in range(12):
        off = abs(a[0][1]) + abs(a[0][2]) + abs(a[1][2])
        if off <= 1e-15 * scale:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            apq = a[p][q]
            if abs(apq) <= 1e-18 * scale:
                continue
            theta = (a[q][q] - a[p][p]) / (2.0 * apq)
            t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            for r in range(3):  # A <- A J (columns p, q)
                arp, arq = a[r][p], a[r][q]
                a[r][p], a[r][q] = c * arp - s * arq, s * arp + c * arq
            for r in range(3):  # A <- J^T A (rows p, q)
                apr, aqr = a[p][r], a[q][r]
                a[p][r], a[q][r] = c * apr - s * aqr, s * apr + c * aqr
            for r in range(3):
                vrp, vrq = v[r][p], v[r][q]
                v[r][p], v[r][q] = c * vrp - s * vrq, s * vrp + c * vrq
    return [a[0][0], a[1][1], a[2][2]], [(v[0][i], v[1][i], v[2][i]) for i in range(3)]


def solve_qef(points, normals, truncation=QEF_TRUNCATION):
    """The point minimising sum (n_i . (x - p_i))^2 nearest the mass point of points (flat
    lists of xyz): (x, y, z), and the mass point."""
    n = len(points) // 3
    mx = sum(points[0::3]) / n
    my = sum(points[1::3]) / n
    mz = sum(points[2::3]) / n
    a00 = a01 = a02 = a11 = a12 = a22 = b0 = b1 = b2 = 0.0
    for q in range(0, 3 * n, 3):
        nx, ny, nz = normals[q], normals[q + 1], normals[q + 2]
        d = nx * (points[q] - mx) + ny * (points[q + 1] - my) + nz * (points[q + 2] - mz)
        a00 += nx * nx
        a01 += nx * ny
        a02 += nx * nz
        a11 += ny * ny
        a12 += ny * nz
        a22 += nz * nz
        b0 += nx * d
        b1 += ny * d
        b2 += nz * d
    lam, vec = eigh3(a00, a01, a02, a11, a12, a22)
    top = max(lam)
    x, y, z = mx, my, mz
    if top > 0.0:
        for l, (vx, vy, vz) in zip(lam, vec):
            if l > truncation * top:
                w = (vx * b0 + vy * b1 + vz * b2) / l
                x += w * vx
                y += w * vy
                z += w * vz
    return (x, y, z), (mx, my, mz)


def _loop_faces(loop):
    """For each consecutive pair of crossings in a loop (a segment), the one cube face holding
    both edges."""
    out = []
    for q in range(len(loop)):
        a, b = loop[q], loop[(q + 1) % len(loop)]
        (f,) = set(mc.EDGE_FACES[a]) & set(mc.EDGE_FACES[b])
        out.append(f)
    return out


class DualExtractor:
    """Collects, slab by slab (in order of z or not), the crossed grid edges and the surface loops
    of every crossed cell, then places the vertices from hermite data and joins them (finish())."""

    def __init__(self, grid, forced):
        self.grid = grid
        self.forced = forced  # the sample value of boundary points forced outside (caps)
        nx, ny, _ = grid.cells
        self.px, self.rows = nx + 1, ny + 1
        strides = (1, self.px, self.px * self.rows)
        self.strides = strides
        self.entries = {}
        self.cross_of = {}          # grid edge key (point index * 3 + axis) -> crossing index
        self.edge_key = array("q")  # per crossing
        self.fa, self.fb = array("f"), array("f")  # the samples at its two ends
        self.ring = array("i")      # per crossing, the loop of each of the four cells around it
        self.loop_start = array("i", [0])  # loop q's crossings are loop_cross[start[q]:start[q+1]]
        self.loop_cross = array("i")
        self.loop_cell = array("q")  # the grid point index of the cell's corner 0
        self._twice = {}            # face key -> (loop, segments) seen from one side so far
        self.splits = []            # (segment crossings, loop a, loop b) to split, see finish()
        self.cells_visited = 0

    def _entry(self, key):
        strides = self.strides
        out = []
        for loop in mc.polygons(key):
            recs = []
            for e in loop:
                a, b, axis = mc.EDGES[e]
                ca, cb = mc.CORNERS[a], mc.CORNERS[b]
                sa = ca[0] * strides[0] + ca[1] * strides[1] + ca[2] * strides[2]
                sb = cb[0] * strides[0] + cb[1] * strides[1] + cb[2] * strides[2]
                u, v = (axis + 1) % 3, (axis + 2) % 3
                recs.append((sa * 3 + axis, sa, sb, _SLOT[(ca[u], ca[v])]))
            faces = _loop_faces(loop)
            twice = []
            for f in set(faces):
                segs = [q for q, g in enumerate(faces) if g == f]
                if len(segs) == 2:
                    axis, side = divmod(f, 2)
                    twice.append((side * strides[axis] * 3 + axis,
                                  tuple((q, (q + 1) % len(loop)) for q in segs)))
            out.append((tuple(recs), tuple(twice)))
        return tuple(out)

    def add_slab(self, k0, layers, samples, cells):
        """As marching_cubes' extractor: samples of grid layers k0 .. k0 + layers, two bytes per
        cell of layers k0 .. k0 + layers - 1 (case, joined faces)."""
        nx, ny, _ = self.grid.cells
        px, rows = self.px, self.rows
        per_layer = nx * ny
        cases, faces = cells[0::2], cells[1::2]
        entries, cross_of = self.entries, self.cross_of
        edge_key, fa_s, fb_s, ring = self.edge_key, self.fa, self.fb, self.ring
        loop_start, loop_cross, loop_cell = self.loop_start, self.loop_cross, self.loop_cell
        S = samples
        ncross = len(edge_key)
        nloops = len(loop_cell)
        for run in re.finditer(rb"[^\x00]+", cases):
            start, end = run.span()
            self.cells_visited += end - start
            for idx in range(start, end):
                key = cases[idx] | (faces[idx] << 8)
                entry = entries.get(key)
                if entry is None:
                    entry = entries[key] = self._entry(key)
                l, rem = divmod(idx, per_layer)
                j, i = divmod(rem, nx)
                point = ((k0 + l) * rows + j) * px + i
                sbase = (l * rows + j) * px + i
                base = point * 3
                for recs, twice in entry:
                    ids = []
                    for koff, sa, sb, slot in recs:
                        ek = base + koff
                        c = cross_of.get(ek)
                        if c is None:
                            c = cross_of[ek] = ncross
                            ncross += 1
                            edge_key.append(ek)
                            fa_s.append(S[sbase + sa])
                            fb_s.append(S[sbase + sb])
                            ring.extend((-1, -1, -1, -1))
                        ring[4 * c + slot] = nloops
                        ids.append(c)
                    loop_cross.extend(ids)
                    loop_start.append(len(loop_cross))
                    loop_cell.append(point)
                    for fkoff, segs in twice:
                        fk = base + fkoff
                        pair = tuple((ids[a], ids[b]) for a, b in segs)
                        other = self._twice.pop(fk, None)
                        if other is None:
                            self._twice[fk] = nloops
                        else:
                            self.splits.append((pair, other, nloops))
                    nloops += 1

    def crossings(self):
        """Per crossing: the world position of its edge's first end and the edge's axis, as flat
        (x, y, z, axis) floats, and whether it is a cap (an end forced outside)."""
        g = self.grid
        px, plane = self.px, self.px * self.rows
        ox, oy, oz = g.origin
        hx, hy, hz = g.step
        out = array("f")
        for ek in self.edge_key:
            p, axis = divmod(ek, 3)
            k, r = divmod(p, plane)
            j, i = divmod(r, px)
            out.extend((ox + i * hx, oy + j * hy, oz + k * hz, float(axis)))
        return out

    def _hermite_linear(self):
        """Hermite data without a GPU: the linear root of the two samples and the edge's axis as
        normal (tests of the topology on random fields)."""
        n = len(self.edge_key)
        t = array("f", bytes(4 * n))
        nrm = array("f", bytes(12 * n))
        for c in range(n):
            fa, fb = self.fa[c], self.fb[c]
            t[c] = fa / (fa - fb) if fa != fb else 0.5
            nrm[3 * c + self.edge_key[c] % 3] = 1.0 if fa < fb else -1.0
        return t, nrm

    def finish(self, t=None, normals=None):
        """Vertices (flat xyz, float32) and triangles (flat indices) from hermite data per
        crossing: t, its root as a fraction of its edge, and normals, the field's unit gradient
        there (flat xyz); both from _hermite_linear() when not given. Returns (vertices,
        triangles, points, hermite normals)."""
        if t is None:
            t, normals = self._hermite_linear()
        g = self.grid
        px, plane = self.px, self.px * self.rows
        ox, oy, oz = g.origin
        step = g.step
        forced = self.forced
        n = len(self.edge_key)
        pts = array("d", bytes(24 * n))
        nrm = array("d", normals)
        for c in range(n):
            p, axis = divmod(self.edge_key[c], 3)
            k, r = divmod(p, plane)
            j, i = divmod(r, px)
            fa, fb = self.fa[c], self.fb[c]
            tc = t[c]
            if fa == forced or fb == forced:
                # A cap: the field does not cross here, the box does. Its plane is the grid's
                # boundary plane, its normal points from the inside end to the outside one.
                tc = fa / (fa - fb)
                nrm[3 * c:3 * c + 3] = array("d", (0.0, 0.0, 0.0))
                nrm[3 * c + axis] = 1.0 if fb == forced else -1.0
            elif not 0.0 <= tc <= 1.0:  # NaN from the GPU: the middle of the edge
                tc = 0.5
            q = [ox + i * step[0], oy + j * step[1], oz + k * step[2]]
            q[axis] += tc * step[axis]
            pts[3 * c:3 * c + 3] = array("d", q)

        # One vertex per loop.
        nloops = len(self.loop_cell)
        verts = array("f", bytes(12 * nloops))
        start, lc = self.loop_start, self.loop_cross
        shared = {}
        for q in range(nloops):
            shared[self.loop_cell[q]] = shared.get(self.loop_cell[q], 0) + 1
        margin = [CLAMP_MARGIN * s for s in step]
        taken = {}  # cell -> positions of its loops' vertices so far
        for q in range(nloops):
            ids = lc[start[q]:start[q + 1]]
            P, N = [], []
            for c in ids:
                P.extend(pts[3 * c:3 * c + 3])
                N.extend(nrm[3 * c:3 * c + 3])
            x, m = solve_qef(P, N)
            k, r = divmod(self.loop_cell[q], plane)
            j, i = divmod(r, px)
            lo = (ox + i * step[0], oy + j * step[1], oz + k * step[2])
            inside = all(lo[a] + margin[a] <= x[a] <= lo[a] + step[a] - margin[a] for a in range(3))
            if not inside:
                if shared[self.loop_cell[q]] > 1:
                    x = m
                else:
                    x = tuple(min(max(x[a], lo[a] + margin[a]), lo[a] + step[a] - margin[a])
                              for a in range(3))
            verts[3 * q:3 * q + 3] = array("f", x)
            if shared[self.loop_cell[q]] > 1:
                # Two loops of one cell can share a mass point when the cell is symmetric (a
                # tunnel through its middle): move the later one a fifth of the way towards its
                # first crossing, which belongs to it alone.
                seen = taken.setdefault(self.loop_cell[q], set())
                key = tuple(verts[3 * q:3 * q + 3])
                if key in seen:
                    c = ids[0]
                    x = [0.8 * x[a] + 0.2 * pts[3 * c + a] for a in range(3)]
                    verts[3 * q:3 * q + 3] = array("f", x)
                    key = tuple(verts[3 * q:3 * q + 3])
                seen.add(key)

        # Segments to split: each gets a vertex on the face, between its two loop vertices.
        inserted = {}  # crossing -> [(loop before, loop after, new vertex)]
        for pair, la, lb in self.splits:
            for c0, c1 in pair:
                mid = [0.25 * (verts[3 * la + a] + verts[3 * lb + a] + pts[3 * c0 + a] + pts[3 * c1 + a])
                       for a in range(3)]
                v = len(verts) // 3
                verts.extend(mid)
                for c in (c0, c1):
                    inserted.setdefault(c, []).append((la, lb, v))

        tris = array("i")
        ring = self.ring
        V = verts
        for c in range(n):
            r0, r1, r2, r3 = ring[4 * c:4 * c + 4]
            if r0 < 0 or r1 < 0 or r2 < 0 or r3 < 0:
                continue  # an edge on the grid's boundary (only in hand-made fields)
            quad = (r0, r1, r2, r3) if self.fa[c] < 0.0 else (r3, r2, r1, r0)
            extra = inserted.get(c)
            if extra:
                poly = list(quad)
                for la, lb, v in extra:
                    for s in range(len(poly)):
                        a, b = poly[s], poly[(s + 1) % len(poly)]
                        if {a, b} == {la, lb}:
                            poly.insert(s + 1, v)
                            break
                    else:
                        raise AssertionError("a split segment's loops are not neighbours in its quad")
                # Fan from the first inserted vertex: its diagonals are private to this polygon.
                s = poly.index(extra[0][2])
                poly = poly[s:] + poly[:s]
                for s in range(1, len(poly) - 1):
                    tris.extend((poly[0], poly[s], poly[s + 1]))
                continue
            a, b, cc, d = quad
            px_, py_, pz_ = pts[3 * c], pts[3 * c + 1], pts[3 * c + 2]
            nx_, ny_, nz_ = nrm[3 * c], nrm[3 * c + 1], nrm[3 * c + 2]
            ac = abs(nx_ * (0.5 * (V[3 * a] + V[3 * cc]) - px_) + ny_ * (0.5 * (V[3 * a + 1] + V[3 * cc + 1]) - py_)
                     + nz_ * (0.5 * (V[3 * a + 2] + V[3 * cc + 2]) - pz_))
            bd = abs(nx_ * (0.5 * (V[3 * b] + V[3 * d]) - px_) + ny_ * (0.5 * (V[3 * b + 1] + V[3 * d + 1]) - py_)
                     + nz_ * (0.5 * (V[3 * b + 2] + V[3 * d + 2]) - pz_))
            if ac <= bd:
                tris.extend((a, b, cc, a, cc, d))
            else:
                tris.extend((a, b, d, b, cc, d))
        return verts, tris, pts, nrm

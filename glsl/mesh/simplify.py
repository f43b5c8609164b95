"""Simplification under a tolerance in metres: fewer triangles where the surface is flat or gently
curved, as many as before where it has detail.

Method: half-edge collapses (a vertex moved onto a neighbour and merged with it) in order of a
quadric error (Garland and Heckbert 1997), with the quadrics of the original triangles' planes,
unweighted, so that the error of a vertex bounds its distance to each of those planes:
sum_i (n_i . x + d_i)^2 <= tolerance^2 means every plane is within `tolerance`. A collapse whose
error would pass tolerance^2 is not made.

Why half-edge collapses, not an octree of cells: the vertices that survive are vertices of the
input, so dual contouring's corners and feature lines stay exactly where the QEF put them (a
collapse along a feature line costs nothing, one across it costs the distance to the other
face's plane), no two vertices come to share a position, and the topology is kept by the same
two local checks whatever the extraction was:

- the link condition (Dey et al. 1999): u and v may merge only when the vertices adjacent to both
  are exactly the two opposite the edge uv, which keeps a closed 2-manifold one;
- no fold: every triangle that moves keeps its normal within MAX_TURN degrees and an area, so the
  mesh neither flips nor makes slivers of no area.

Octree simplification of the dual-contouring cells (Ju et al. 2002) would cost less time than
collapses but needs its own manifold test per merged cell (Schaefer et al. 2007); this keeps the
one guarantee the extraction already proves. Pure Python: a few tens of microseconds per collapse.
"""
import heapq
import math
from array import array

# A moved triangle's normal may turn by at most this many degrees in one collapse.
MAX_TURN = 60.0
# The heap orders collapses by error plus this times the edge's squared length. On a flat face
# every collapse costs zero, and without a tie-break one vertex would swallow its neighbours one
# after another into a fan of hundreds, each collapse then costing time in proportion; shortest
# first keeps valences small and triangles well shaped. Small enough never to reorder collapses
# whose errors differ by more than float noise at the tolerances used (0.01 voxel and up).
LENGTH_WEIGHT = 1e-4


def _plane(a, b, c):
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    wx, wy, wz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    return nx, ny, nz, length


def _cost(q, p):
    """p^T Q p for the quadric q = (a2, ab, ac, ad, b2, bc, bd, c2, cd, d2) of planes
    (a, b, c, d): the sum of squared distances of p to them."""
    x, y, z = p
    return (q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y
            + 2 * q[5] * y * z + 2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9])


def simplify(vertices, triangles, tolerance=None, target=None, cancel=None):
    """(vertices, triangles) with collapses made while each keeps the vertex within tolerance
    metres of the planes of the triangles it replaces (None: no bound) and the triangle count is
    above target (None: no target). Flat arrays in, flat arrays out (unused vertices dropped).
    cancel() is asked every few thousand collapses; when it says True the mesh so far is
    returned, a valid one."""
    limit = math.inf if tolerance is None else float(tolerance) ** 2
    target = 0 if target is None else int(target)
    nv = len(vertices) // 3
    P = [(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]) for i in range(nv)]
    Q = [[0.0] * 10 for _ in range(nv)]
    F = [[triangles[n], triangles[n + 1], triangles[n + 2]] for n in range(0, len(triangles), 3)]
    live = len(F)
    alive = bytearray(b"\x01") * len(F)
    vf = [set() for _ in range(nv)]
    for f, (a, b, c) in enumerate(F):
        vf[a].add(f)
        vf[b].add(f)
        vf[c].add(f)
        nx, ny, nz, length = _plane(P[a], P[b], P[c])
        if length == 0.0:
            continue
        nx, ny, nz = nx / length, ny / length, nz / length
        d = -(nx * P[a][0] + ny * P[a][1] + nz * P[a][2])
        plane = (nx * nx, nx * ny, nx * nz, nx * d, ny * ny, ny * nz, ny * d, nz * nz, nz * d, d * d)
        for v in (a, b, c):
            qv = Q[v]
            for i in range(10):
                qv[i] += plane[i]
    stamp = [0] * nv
    dead = bytearray(nv)
    min_cos = math.cos(math.radians(MAX_TURN))

    def neighbours(v):
        out = set()
        for f in vf[v]:
            out.update(F[f])
        out.discard(v)
        return out

    heap = []

    def entry(u, v):
        q = [a + b for a, b in zip(Q[u], Q[v])]
        cost = _cost(q, P[v])
        if cost > limit:
            return None
        pu, pv = P[u], P[v]
        length2 = (pu[0] - pv[0]) ** 2 + (pu[1] - pv[1]) ** 2 + (pu[2] - pv[2]) ** 2
        return (cost + LENGTH_WEIGHT * length2, u, v, stamp[u], stamp[v])

    def push(u, v):
        e = entry(u, v)
        if e is not None:
            heap.append(e)

    def push_now(u, v):
        e = entry(u, v)
        if e is not None:
            heapq.heappush(heap, e)

    for f, (a, b, c) in enumerate(F):
        for u, v in ((a, b), (b, c), (c, a)):  # each edge once per direction over its two faces
            push(u, v)
    heapq.heapify(heap)

    def can_collapse(u, v):
        shared = vf[u] & vf[v]
        if len(shared) != 2:
            return False
        opposite = set()
        for f in shared:
            opposite.update(F[f])
        opposite -= {u, v}
        if neighbours(u) & neighbours(v) != opposite or len(opposite) != 2:
            return False
        if len(vf[u]) + len(vf[v]) - 4 < 3:  # the result would be a tetrahedron or less
            return False
        pv = P[v]
        for f in vf[u]:
            if f in shared:
                continue
            tri = F[f]
            old = _plane(P[tri[0]], P[tri[1]], P[tri[2]])
            moved = [pv if w == u else P[w] for w in tri]
            new = _plane(*moved)
            if new[3] <= 1e-12 * old[3] or new[3] == 0.0 or old[3] == 0.0:
                return False
            if (old[0] * new[0] + old[1] * new[1] + old[2] * new[2]) < min_cos * old[3] * new[3]:
                return False
        return True

    done = 0
    while heap and live > target:
        cost, u, v, su, sv = heapq.heappop(heap)
        if dead[u] or dead[v] or stamp[u] != su or stamp[v] != sv:
            continue
        if not can_collapse(u, v):
            continue
        # Merge u into v.
        for f in list(vf[u]):
            tri = F[f]
            if v in tri:
                alive[f] = 0
                live -= 1
                for w in tri:
                    if w != u:
                        vf[w].discard(f)
            else:
                tri[tri.index(u)] = v
                vf[v].add(f)
        vf[u] = set()
        dead[u] = 1
        qv, qu = Q[v], Q[u]
        for i in range(10):
            qv[i] += qu[i]
        # Only v's quadric changed: the costs of edges at v are stale, every other cost stands
        # (positions never move). Whether a popped collapse is still allowed is checked then.
        stamp[v] += 1
        for w in neighbours(v):
            push_now(w, v)
            push_now(v, w)
        done += 1
        if cancel is not None and done % 4096 == 0 and cancel():
            break

    remap = array("i", [-1]) * nv
    out_v = array("f")
    out_t = array("i")
    for f, tri in enumerate(F):
        if not alive[f]:
            continue
        for w in tri:
            if remap[w] < 0:
                remap[w] = len(out_v) // 3
                out_v.extend(P[w])
            out_t.append(remap[w])
    return out_v, out_t

"""Marching-cubes cell triangulations, derived from first principles rather than copied.

Why not the classic 256-entry table: it decides each ambiguous face (two inside corners
diagonally opposite) independently in each cell, so two cells that share such a face can
disagree and leave a hole. Here the surface inside a cell is built from what happens on its
six faces, and each face is decided by the face alone (its four corner values), so the two
cells that share a face always draw the same segments on it:

1. On every face, walk the corners counter-clockwise as seen from outside the cell. An edge
   from an inside corner to an outside one is an "exit" crossing, the reverse an "entry".
   Segments join each exit to an entry. A face has 0, 2 or 4 crossings; with 4 (the
   ambiguous face) the pairing comes from the asymptotic decider of Nielson and Hamann
   (1991): the bilinear interpolant's saddle is inside exactly when the product of the inside
   diagonal exceeds the product of the outside one (inside < 0, so both products are
   positive), and then the inside corners are joined across the face.
2. Every crossing is an exit on one of its two faces and an entry on the other (adjacent faces
   of a convex cell run along their shared edge in opposite directions), so the segments link
   up into closed loops: one polygon per sheet of surface in the cell.
3. Each polygon is triangulated without a diagonal between two crossings on the same cube
   face. Such a diagonal would lie in that face, where the neighbouring cell could pick the
   same diagonal and make an edge with four triangles; diagonals between crossings on no
   common face belong to this cell alone. Among the allowed triangulations the one with the
   shortest diagonals (measured between edge midpoints) is taken. Some tunnel-shaped loops
   (8, 9 or 12 crossings, in 116 of the 654 keys) have no such triangulation: they are fanned
   around an extra vertex at the mean of their crossings, private to the cell.

Result: segments on a shared face are drawn once by each neighbour in opposite directions,
each crossing's triangles form one fan (one disc) around it, so meshes are closed, edge- and
vertex-manifold and consistently oriented, whatever the sign pattern.

Conventions shared with glsl/mesh/classify.glsl:
  corner c (0..7) sits at (c & 1, c >> 1 & 1, c >> 2 & 1); a corner is inside when its value < 0;
  face f = 2 * axis + side lies at coordinate `side` on `axis`;
  the key of a cell is case | faces << 8: case bit c = corner c inside, faces bit f = face f is
  ambiguous and its inside corners are joined (never set on faces that are not ambiguous).
"""
import functools
import math

CORNERS = tuple((c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8))

# Edge e runs from corner a to corner b = a + 2^axis: the four x edges, then y, then z.
EDGES = tuple((c, c | (1 << axis), axis) for axis in range(3) for c in range(8) if not (c >> axis) & 1)
_EDGE_OF = {}
for _e, (_a, _b, _axis) in enumerate(EDGES):
    _EDGE_OF[(_a, _b)] = _EDGE_OF[(_b, _a)] = _e


def _face_cycle(f):
    """Corners of face f counter-clockwise seen from outside the cell (right-hand rule about
    the outward normal)."""
    axis, side = divmod(f, 2)
    u, v = (axis + 1) % 3, (axis + 2) % 3  # e_u x e_v = e_axis
    base = side << axis
    ring = [base, base | (1 << u), base | (1 << u) | (1 << v), base | (1 << v)]  # CCW about +axis
    return tuple(ring if side else ring[::-1])


FACES = tuple(_face_cycle(f) for f in range(6))
EDGE_FACES = tuple(tuple(f for f in range(6) if a in FACES[f] and b in FACES[f]) for a, b, _ in EDGES)


def ambiguous_faces(case):
    """Bit mask of the faces whose inside corners are diagonally opposite."""
    mask = 0
    for f, ring in enumerate(FACES):
        s = [(case >> c) & 1 for c in ring]
        if s[0] == s[2] and s[1] == s[3] and s[0] != s[1]:
            mask |= 1 << f
    return mask


def classify(values):
    """The key of a cell from its 8 corner values: the Python twin of bake_classify.glsl
    (0 for a cell the surface does not cross)."""
    case = 0
    for c in range(8):
        if values[c] < 0.0:
            case |= 1 << c
    if case == 0 or case == 255:
        return 0
    faces = 0
    for f in range(6):
        if (ambiguous_faces(case) >> f) & 1:
            q0, q1, q2, q3 = FACES[f]
            diag02, diag13 = values[q0] * values[q2], values[q1] * values[q3]
            inside, outside = (diag02, diag13) if values[q0] < 0.0 else (diag13, diag02)
            if inside > outside:
                faces |= 1 << f
    return case | (faces << 8)


def polygons(key):
    """The surface loops of a cell as lists of edge indices, each loop wound so that its normal
    (right-hand rule) points to the outside (positive) side."""
    case, faces = key & 255, key >> 8
    nxt = {}
    for f, ring in enumerate(FACES):
        exits, entries = {}, {}
        for m in range(4):
            q, r = ring[m], ring[(m + 1) % 4]
            qi, ri = (case >> q) & 1, (case >> r) & 1
            if qi and not ri:
                exits[m] = _EDGE_OF[(q, r)]
            elif ri and not qi:
                entries[m] = _EDGE_OF[(q, r)]
        if len(exits) == 1:
            (e,), (n,) = exits.values(), entries.values()
            nxt[e] = n
        elif len(exits) == 2:
            # An exit at ring position m leaves inside corner ring[m]. Cutting that corner off
            # pairs it with the entry just before it (m - 1); joining the inside corners cuts
            # off the outside corner ring[m + 1] instead, so it pairs with the entry after it.
            step = 1 if (faces >> f) & 1 else -1
            for m, e in exits.items():
                nxt[e] = entries[(m + step) % 4]
    loops, seen = [], set()
    for start in sorted(nxt):
        if start in seen:
            continue
        loop, e = [], start
        while e not in seen:
            seen.add(e)
            loop.append(e)
            e = nxt[e]
        # Walking exit -> entry keeps the inside on the left of each segment seen from outside
        # the cell, which winds the loop clockwise seen from the outside of the surface:
        # reversed, its normal points outward.
        loops.append(loop[::-1])
    return loops


def _midpoint(e):
    a, b, _ = EDGES[e]
    return tuple(0.5 * (CORNERS[a][i] + CORNERS[b][i]) for i in range(3))


def _shares_face(e1, e2):
    return bool(set(EDGE_FACES[e1]) & set(EDGE_FACES[e2]))


def triangulate(loop):
    """Triangles (edge index triples, same winding as the loop) with no diagonal between two
    crossings on one cube face, the shortest total diagonal length among those (an O(n^3)
    dynamic programme over the polygon, n <= 12); None when there is none."""
    n = len(loop)
    if n == 3:
        return [tuple(loop)]
    pts = [_midpoint(e) for e in loop]

    def weight(i, j):
        if j - i == 1 or (i == 0 and j == n - 1):
            return 0.0  # a side of the polygon, not a diagonal
        if _shares_face(loop[i], loop[j]):
            return math.inf
        return math.dist(pts[i], pts[j])

    cost, split = {}, {}
    for gap in range(2, n):
        for i in range(0, n - gap):
            j = i + gap
            best, arg = math.inf, None
            for k in range(i + 1, j):
                c = cost.get((i, k), 0.0) + cost.get((k, j), 0.0) + weight(i, k) + weight(k, j)
                if c < best:
                    best, arg = c, k
            cost[(i, j)], split[(i, j)] = best, arg
    if not math.isfinite(cost[(0, n - 1)]):
        return None
    tris, stack = [], [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        k = split[(i, j)]
        tris.append((loop[i], loop[k], loop[j]))
        stack.extend(((i, k), (k, j)))
    return tris


@functools.lru_cache(maxsize=None)
def cell(key):
    """(edges, triangles, centres) of a cell. edges: the cube edges that carry a vertex.
    centres: for each extra vertex, the indices (into edges) of the crossings it is the mean
    of. triangles: index triples into edges followed by the centres (local index
    len(edges) + m is centre m). Cached: a bake meets a few hundred distinct keys."""
    loops = polygons(key)
    edges = tuple(sorted({e for loop in loops for e in loop}))
    local = {e: i for i, e in enumerate(edges)}
    tris, centres = [], []
    for loop in loops:
        fan = triangulate(loop)
        if fan is not None:
            tris.extend(tuple(local[e] for e in t) for t in fan)
            continue
        c = len(edges) + len(centres)
        centres.append(tuple(local[e] for e in loop))
        n = len(loop)
        tris.extend((c, local[loop[i]], local[loop[(i + 1) % n]]) for i in range(n))
    return edges, tuple(tris), tuple(centres)


def all_keys():
    """Every key a cell can have: each case with each subset of its ambiguous faces."""
    for case in range(1, 255):
        amb = ambiguous_faces(case)
        sub = amb
        while True:
            yield case | (sub << 8)
            if sub == 0:
                break
            sub = (sub - 1) & amb

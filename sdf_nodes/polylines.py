"""The `polylines` parameter kind: outlines in the XY plane, of any number of points.

A value (what a scene file holds, docs/scene-format.md) is a list of polylines, each an object
`{"closed": true|false, "points": [[x, y], ...]}`: a closed one (at least 3 points) is the
outline of a region, the segment from its last point back to its first included; an open one
(at least 2 points) is a stroke. Closed polylines fill by the even-odd rule, so a polyline inside
another is a hole (the counter of an "O", a "D"), whichever way either runs.

The Curve profile (sdf_nodes/nodes/profiles.py) is the distance to them: the exact signed
distance to the filled region of the closed ones, the unsigned distance to the open ones less
a thickness. The CPU evaluator loops over every segment (Polylines.distances). The GPU gets
the segments in pieces of up to PIECE consecutive ones of one polyline, each piece led by two
vec4: its bounding box (xmin, ymin, xmax, ymax) and (segments, closed, 0, 0); then the segments
as vec4 (ax, ay, bx, by) (Polylines.packed; glsl/scene/codegen.py writes the loop). A piece
whose box is no nearer than the nearest segment so far is skipped, and its crossings counted
only where the ray from p towards +X can meet it (p within its rows, left of its right edge):
the same distance, exactly, for a fraction of the work away from the outlines. All of it in
MAX_ENTRIES vec4 at most, so a scene's parameters fit a GPU's uniform block.
"""
import json
import math

# vec4 one node may carry to the GPU (its segments and two a piece): 2048 are 32 KiB of the
# uniform block, half of what NVIDIA, AMD, Intel and llvmpipe drivers allow
# (GL_MAX_UNIFORM_BLOCK_SIZE = 64 KiB).
MAX_ENTRIES = 2048
PIECE = 24
# The GLSL array's length: the segment count rounded up to a power of two from MIN_CAPACITY,
# so editing a curve changes the shader's text (a compile) only when it doubles or halves.
MIN_CAPACITY = 16
FAR = 1e20


def value_message(v):
    """What is wrong with v as a polylines value, or None."""
    if not isinstance(v, (list, tuple)):
        return f"must be a list of polylines, found {_short(v)}"
    total = entries = 0
    for i, line in enumerate(v):
        where = f"polyline {i + 1}"
        if not isinstance(line, dict):
            return f"{where} must be an object with 'closed' and 'points', found {_short(line)}"
        for key in line:
            if key not in ("closed", "points"):
                return f"{where} has unknown key {key!r}"
        closed = line.get("closed", False)
        if not isinstance(closed, bool):
            return f"{where}: 'closed' must be true or false, found {_short(closed)}"
        pts = line.get("points")
        if not isinstance(pts, (list, tuple)):
            return f"{where}: 'points' must be a list of [x, y] pairs, found {_short(pts)}"
        for p in pts:
            if (not isinstance(p, (list, tuple)) or len(p) != 2
                    or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)):
                return f"{where}: a point must be [x, y] (two numbers), found {_short(p)}"
            if not all(math.isfinite(c) and abs(c) <= 1e15 for c in p):
                return f"{where}: a point must be finite, found {_short(p)}"
        need = 3 if closed else 2
        if len(pts) < need:
            return (f"{where} has {len(pts)} point{'s' if len(pts) != 1 else ''}: a "
                    f"{'closed' if closed else 'open'} polyline needs at least {need}")
        n = len(pts) if closed else len(pts) - 1
        total += n
        entries += n + 2 * -(-n // PIECE)
    if entries > MAX_ENTRIES:
        return (f"has {total} segments ({entries} entries with their pieces' boxes), more than the "
                f"{MAX_ENTRIES} entries one node carries to the GPU: lower the curve's resolution "
                "(Resolution Preview U), or split it over several nodes joined by a union")
    return None


def _short(v, limit=40):
    s = json.dumps(v) if not isinstance(v, (set, bytes)) else repr(v)
    return s if len(s) <= limit else s[:limit - 3] + "..."


def capacity(n):
    cap = MIN_CAPACITY
    while cap < n:
        cap *= 2
    return cap


class Polylines:
    """A validated polylines value, resolved: the segments both evaluators loop over."""

    def __init__(self, value):
        closed, open_, pieces = [], [], []
        lo, hi = [math.inf, math.inf], [-math.inf, -math.inf]
        for line in value or ():
            pts = [(float(p[0]), float(p[1])) for p in line["points"]]
            for x, y in pts:
                lo[0], lo[1] = min(lo[0], x), min(lo[1], y)
                hi[0], hi[1] = max(hi[0], x), max(hi[1], y)
            is_closed = line.get("closed", False)
            segs = [(a[0], a[1], b[0], b[1]) for a, b in zip(pts, pts[1:] + pts[:1] if is_closed else pts[1:])]
            (closed if is_closed else open_).extend(segs)
            for k in range(0, len(segs), PIECE):
                pieces.append((is_closed, segs[k:k + PIECE]))
        self.value = value
        self.closed_count = len(closed)
        self.segments = tuple(closed + open_)  # (ax, ay, bx, by), closed ones first
        self.box = (tuple(lo), tuple(hi)) if self.segments else None
        self.count = len(value or ())
        self.pieces = pieces
        self.entries = sum(2 + len(segs) for _, segs in pieces)

    def __repr__(self):
        return f"Polylines({self.count} polylines, {len(self.segments)} segments)"

    def distances(self, x, y):
        """(signed distance to the region the closed polylines fill, or FAR when there are none;
        unsigned distance to the open ones, or FAR)."""
        closed_d2, open_d2, inside = FAR * FAR, FAR * FAR, False
        for i, (ax, ay, bx, by) in enumerate(self.segments):
            ex, ey, wx, wy = bx - ax, by - ay, x - ax, y - ay
            h = min(max((wx * ex + wy * ey) / max(ex * ex + ey * ey, 1e-30), 0.0), 1.0)
            dx, dy = wx - ex * h, wy - ey * h
            d2 = dx * dx + dy * dy
            if i < self.closed_count:
                closed_d2 = min(closed_d2, d2)
                # even-odd: the horizontal ray from (x, y) towards +X crosses this segment
                if (ay > y) != (by > y) and x < ax + (y - ay) * ex / ey:
                    inside = not inside
            else:
                open_d2 = min(open_d2, d2)
        dc = math.sqrt(closed_d2) if self.closed_count else FAR
        do = math.sqrt(open_d2) if len(self.segments) > self.closed_count else FAR
        return (-dc if inside else dc), do

    def distance(self, x, y, thickness, fill=True):
        """The Curve profile: the filled region of the closed polylines and the open ones as
        strokes of half-width `thickness`; with fill off every polyline is a stroke."""
        dc, do = self.distances(x, y)
        if fill:
            return min(dc, do - thickness)
        return min(abs(dc), do) - thickness

    def packed(self):
        """The GLSL array's contents (see the module's doc), zeros up to the capacity."""
        cap = capacity(self.entries)
        flat = []
        for is_closed, segs in self.pieces:
            xs = [c for s in segs for c in (s[0], s[2])]
            ys = [c for s in segs for c in (s[1], s[3])]
            flat += [min(xs), min(ys), max(xs), max(ys), float(len(segs)), 1.0 if is_closed else 0.0, 0.0, 0.0]
            flat += [c for s in segs for c in s]
        return tuple(flat + [0.0] * (4 * cap - len(flat))), cap

"""Repetition that never overestimates, evaluating one copy of the shape where one suffices.

A repetition node stands for the union of copies of its shape: translated on a lattice (repeat,
repeat_neighbors, repeat_limited) or rotated about Z (polar_repeat). Evaluating only the copy of
the point's own cell overestimates wherever another copy is nearer: a shape off-centre in its
cell, or one that overhangs it (a sphere of radius 0.15 at x = 0.3, period 1, reads 0.64 at
x = 1.51, where the copy at 1.3 is 0.06 away), and sphere tracing then steps through surfaces.
Here every copy is accounted for, using the shape's bounding box (Graph.node_bounds):

  * the distance from p to a copy of the box is a lower bound of the distance to that copy, so a
    copy whose box is farther than the best distance found so far cannot be the nearest;
  * of a window of candidate copies around p's own cell, the own cell's copy is evaluated first,
    then the others nearest box first while the box is nearer than the best so far; a closed-form
    lower bound of all the others' boxes (`others`: per axis the nearest copy but the own) says
    cheaply when none can be, which for a shape well inside its cell is everywhere but near the
    cell's border;
  * every copy outside the window is farther than a closed-form bound (`beyond`: the gap to the
    first copy past the window on each side), where the search starts.
The result is min(beyond, the copies evaluated). Each skipped copy is farther than it, so when
the shape's own distance never exceeds the distance to its surface, neither does the result,
whichever copies were evaluated. Inside overlapping copies the search stops at the first copy
that holds the point (no box is nearer than a negative distance): inside, and no deeper than the
union is, though a copy evaluated later might say deeper.

The window, on each repeated axis: the copies whose box reaches into the own cell or half a
period past it on p's side (q = p in its cell's frame, |q| <= period/2; for q >= 0 the interval
(-period/2, period)). Copies outside it are then at least half a period away from any point of
the own cell, so `beyond` never shortens a step below that. For a shape that stays inside its
cell this is the own cell and the neighbour on p's side: the 2^k cells of Quilez's neighbour
check, which the "all" mode evaluates every time (the neighbour-checked reference; what
repeat_neighbors did before, which the "previous" mode still generates).

A shape with no finite bounds along a repeated axis (a plane, a repetition inside) has no boxes
to compare: there the window is the own cell and the neighbour on p's side, and the copies past
it are not bounded, so the result is a bound only if the shape does not reach past its
neighbouring cell. Node docs say so.

The same arithmetic runs in the shader (glsl/scene/domain.glsl, rep* functions): the layout's
numbers are computed once here, in double precision, and reach the shader as uniforms, so both
evaluators use the same windows.
"""
import math

# No copy past the window (or no bound for them): as large as float32 holds with room to square.
NONE = 1e10
BIG = 1e30  # an unbounded side of the shape's box, as the shader receives it


def _window(lo, hi, s):
    """The candidate copies j (offsets from the own cell, in cells) for q >= 0 and for q < 0:
    those whose box [lo + j s, hi + j s] overlaps (-s/2, s), mirrored for q < 0. Always
    includes the own cell."""
    pos = (math.floor((-0.5 * s - hi) / s) + 1, math.ceil((s - lo) / s) - 1)
    neg = (math.floor((-s - hi) / s) + 1, math.ceil((0.5 * s - lo) / s) - 1)
    return tuple((float(min(a, 0)), float(max(b, 0))) for a, b in (pos, neg))


def _side(v):
    return max(-BIG, min(BIG, v))


# --- lattices: repeat, repeat_neighbors, repeat_limited ------------------------------------------

def linear_layout(period, count, box):
    """period per axis (0: not repeated); count per axis, or None for repetition without end;
    box: the shape's bounds (lo, hi). Returns the numbers both evaluators use, by uniform name."""
    lo, hi = box
    out = {k: [] for k in ("rep_period", "rep_count", "rep_wlo0", "rep_whi0", "rep_wlo1", "rep_whi1",
                           "rep_open")}
    cells = 1
    for i in range(3):
        s = float(period[i])
        n = 0.0 if count is None else float(max(int(count[i]), 1))
        if count is not None and n <= 1.0:
            s = 0.0  # one copy: nothing repeats along this axis
        bounded = math.isfinite(lo[i]) and math.isfinite(hi[i])
        if s == 0.0:
            n, w, op = 0.0, ((0.0, 0.0), (0.0, 0.0)), 0.0
        elif bounded:
            w, op = _window(lo[i], hi[i], s), 1.0
        else:
            w, op = ((0.0, 1.0), (-1.0, 0.0)), 0.0  # the neighbour on p's side, and no bound past it
        if n > 0.0:  # a limited row: offsets beyond its length reach no copy
            w = tuple((max(a, 1.0 - n), min(b, n - 1.0)) for a, b in w)
        for key, v in (("rep_period", s), ("rep_count", n), ("rep_wlo0", w[0][0]), ("rep_whi0", w[0][1]),
                       ("rep_wlo1", w[1][0]), ("rep_whi1", w[1][1]), ("rep_open", op)):
            out[key].append(v)
        cells *= int(max(w[0][1] - w[0][0], w[1][1] - w[1][0])) + 1
    layout = {k: tuple(v) for k, v in out.items()}
    layout["rep_lo"] = tuple(_side(v) for v in lo)
    layout["rep_hi"] = tuple(_side(v) for v in hi)
    layout["rep_cells"] = float(cells)
    return layout


LINEAR_UNIFORMS = (("rep_period", "vec3"), ("rep_count", "vec3"), ("rep_lo", "vec3"), ("rep_hi", "vec3"),
                   ("rep_wlo0", "vec3"), ("rep_whi0", "vec3"), ("rep_wlo1", "vec3"), ("rep_whi1", "vec3"),
                   ("rep_open", "vec3"), ("rep_cells", "float"))
_LINEAR_ARGS = "{p}, {rep_period}, {rep_count}, {rep_lo}, {rep_hi}, {rep_wlo0}, {rep_whi0}, {rep_wlo1}, {rep_whi1}"
LINEAR_NEXT = f"repLinearNext({_LINEAR_ARGS}, {{rep_cells}}, {{best}}, {{last}}, {{q}})"
LINEAR_BEYOND = f"repLinearBeyond({_LINEAR_ARGS}, {{rep_open}})"
LINEAR_OWN = "repLinearOwn({p}, {rep_period}, {rep_count})"
LINEAR_COPY = "repLinearCopy({p}, {rep_period}, {rep_count}, {rep_wlo0}, {rep_whi0}, {rep_wlo1}, {rep_whi1}, {i}, {q})"


def linear_index(p, q, period, count):
    """The index of the copy whose frame q is p in (repLinearIndex): p = q + period x (k + o),
    o centring a limited row, so k = round((p - q) / period - o) per repeated axis, 0 on the
    others. Rounding a number this near an integer gives the same integer in float and double."""
    out = []
    for i in range(3):
        s = float(period[i])
        n = 0.0 if count is None else float(max(int(count[i]), 1))
        if s == 0.0 or n == 1.0:
            out.append(0.0)
            continue
        o = -0.5 * (n - 1.0) if n > 0.0 else 0.0
        out.append(float(math.floor((p[i] - q[i]) / s - o + 0.5)))
    return tuple(out)


LINEAR_INDEX = "repLinearIndex({{p}}, {{q}}, {{period}}, {count})"


def _linear_cell(p, L):
    """p's own cell (index per axis) and p in that cell's frame, as repLinearCell."""
    cell, q = [], []
    for i in range(3):
        s, n = L["rep_period"][i], L["rep_count"][i]
        if s == 0.0:
            cell.append(0.0)
            q.append(p[i])
            continue
        o = -0.5 * (n - 1.0) if n > 0.0 else 0.0
        k = math.floor(p[i] / s - o + 0.5)
        if n > 0.0:
            k = min(max(k, 0.0), n - 1.0)
        cell.append(k)
        q.append(p[i] - s * (k + o))
    return cell, q


def _linear_window(q, cell, L):
    """Per axis (first, last) offset of the candidates on q's side, less those past a limited
    row's ends, as repLinearWindow."""
    out = []
    for i in range(3):
        side = "1" if q[i] < 0.0 else "0"
        a, b = L["rep_wlo" + side][i], L["rep_whi" + side][i]
        n = L["rep_count"][i]
        if n > 0.0:
            a, b = max(a, -cell[i]), min(b, n - 1.0 - cell[i])
        out.append((a, b))
    return out


def _gap(q, s, lo, hi, j):
    off = s * j
    return max(lo + off - q, q - hi - off, 0.0)


def linear_candidates(p, L):
    """(beyond, own, others, candidates): candidates = [(box distance, index, point in the
    copy's frame)] in the shader's index order, own = the position of the own cell's in that
    list, others = a lower bound of every other candidate's box distance (repLinearOthers)."""
    cell, q = _linear_cell(p, L)
    w = _linear_window(q, cell, L)
    size = [int(b - a) + 1 for a, b in w]
    s, n, lo, hi = L["rep_period"], L["rep_count"], L["rep_lo"], L["rep_hi"]
    out, own = [], 0
    for c in range(size[0] * size[1] * size[2]):
        j = (w[0][0] + c % size[0], w[1][0] + (c // size[0]) % size[1], w[2][0] + c // (size[0] * size[1]))
        if j == (0.0, 0.0, 0.0):
            own = c
        g = [_gap(q[i], s[i], lo[i], hi[i], j[i]) for i in range(3)]
        out.append((math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), c,
                    (q[0] - s[0] * j[0], q[1] - s[1] * j[1], q[2] - s[2] * j[2])))
    # Per axis: the nearest copy of the window (m) and the nearest but the own (nn); another
    # candidate differs from the own cell on some axis.
    m, nn = [], []
    for i in range(3):
        gaps = [(_gap(q[i], s[i], lo[i], hi[i], w[i][0] + k), w[i][0] + k) for k in range(size[i])]
        m.append(min(g for g, _ in gaps))
        nn.append(min([g for g, j in gaps if j != 0.0], default=NONE))
    total = sum(x * x for x in m)
    others = min(math.sqrt(nn[i] * nn[i] + (total - m[i] * m[i])) for i in range(3))
    # Past the window: on each bounded repeated axis, the first copy beyond it on either side.
    across = sum(max(lo[i] - p[i], p[i] - hi[i], 0.0) ** 2 for i in range(3) if s[i] == 0.0)
    beyond = NONE
    for i in range(3):
        if not L["rep_open"][i]:
            continue
        ahead = lo[i] + (w[i][1] + 1.0) * s[i] - q[i]
        behind = q[i] - hi[i] - (w[i][0] - 1.0) * s[i]
        if n[i] > 0.0 and cell[i] + w[i][1] + 1.0 > n[i] - 1.0:
            ahead = NONE
        if n[i] > 0.0 and cell[i] + w[i][0] - 1.0 < 0.0:
            behind = NONE
        gap = min(max(min(ahead, behind), 0.0), NONE)
        beyond = min(beyond, math.sqrt(gap * gap + across))
    return beyond, own, others, out


# --- polar repetition -------------------------------------------------------------------------

def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def polar_layout(count, box):
    """count copies around Z; box: the shape's bounds. As linear_layout, on the angle: the
    window is worked out on the shape's angular extent, seen from the axis."""
    n = max(int(count), 1)
    sector = 2.0 * math.pi / n
    lo, hi = box
    xy_finite = all(math.isfinite(v) for v in (lo[0], lo[1], hi[0], hi[1]))
    full = True
    a_lo = a_hi = r_min = r_max = 0.0
    if xy_finite and not (lo[0] <= 0.0 <= hi[0] and lo[1] <= 0.0 <= hi[1]):
        corners = [(x, y) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]
        mid = math.atan2(0.5 * (lo[1] + hi[1]), 0.5 * (lo[0] + hi[0]))
        rel = [_wrap(math.atan2(y, x) - mid) for x, y in corners]  # a box off the axis spans < pi
        a_lo, a_hi = mid + min(rel), mid + max(rel)
        r_min = math.hypot(max(lo[0], -hi[0], 0.0), max(lo[1], -hi[1], 0.0))
        r_max = max(math.hypot(x, y) for x, y in corners)
        w = _window(a_lo, a_hi, sector)
        full = any(b - a + 1.0 >= n for a, b in w)
    if full:  # every copy is a candidate: nothing lies past the window
        first = -float(n // 2)
        w = ((first, first + n - 1.0),) * 2
    cells = int(max(b - a for a, b in w)) + 1
    return {"rep_lo": tuple(_side(v) for v in lo), "rep_hi": tuple(_side(v) for v in hi),
            "rep_win0": (w[0][0], w[0][1], 0.0), "rep_win1": (w[1][0], w[1][1], 0.0),
            "rep_polar": (a_lo, a_hi, 0.0 if full else 1.0), "rep_radial": (r_min, r_max, sector),
            "rep_cells": float(cells)}


POLAR_UNIFORMS = (("rep_lo", "vec3"), ("rep_hi", "vec3"), ("rep_win0", "vec3"), ("rep_win1", "vec3"),
                  ("rep_polar", "vec3"), ("rep_radial", "vec3"), ("rep_cells", "float"))
_POLAR_ARGS = "{p}, {rep_radial}.z, {rep_lo}, {rep_hi}, {rep_win0}, {rep_win1}"
POLAR_NEXT = f"repPolarNext({_POLAR_ARGS}, {{rep_polar}}, {{rep_radial}}, {{rep_cells}}, {{best}}, {{last}}, {{q}})"
POLAR_BEYOND = f"repPolarBeyond({_POLAR_ARGS}, {{rep_polar}}, {{rep_radial}})"
POLAR_OWN = "repPolarOwn({p}, {rep_radial}.z)"
POLAR_COPY = "repPolarCopy({p}, {rep_radial}.z, {rep_win0}, {rep_win1}, {i}, {q})"


def polar_index(p, q, count):
    """The index (k, 0, 0) of the copy whose frame q is p in (repPolarIndex): the copy turned
    k sectors round from +X, 0 <= k < count, the angle between p and q in sectors. On the axis
    itself every copy's frame holds the same point and this says 0 for all of them."""
    n = max(int(count), 1)
    sector = 2.0 * math.pi / n
    if math.hypot(p[0], p[1]) < 1e-20 or math.hypot(q[0], q[1]) < 1e-20:
        return (0.0, 0.0, 0.0)
    a = math.atan2(p[1], p[0]) - math.atan2(q[1], q[0])
    k = math.floor(a / sector + 0.5)
    return (float(k - n * math.floor(k / n)), 0.0, 0.0)


POLAR_INDEX = "repPolarIndex({p}, {q}, {count})"


def _polar_sector(p, sector):
    a = math.atan2(p[1], p[0])
    return a - sector * math.floor(a / sector + 0.5), math.hypot(p[0], p[1])


def _sector_bound(p, r, lo, hi, L, delta):
    """Distance from p to copies whose box lies at least `delta` round from it: they lie in an
    annular sector (repPolarSectorBound)."""
    cd = math.cos(min(max(delta, 0.0), math.pi))
    rho = min(max(r * cd, L["rep_radial"][0]), L["rep_radial"][1])
    across = max(r * r + rho * rho - 2.0 * r * rho * cd, 0.0)
    gz = max(lo[2] - p[2], p[2] - hi[2], 0.0)
    return math.sqrt(across + gz * gz)


def polar_candidates(p, L):
    """As linear_candidates, for the sectors of a polar repetition."""
    sector = L["rep_radial"][2]
    phi, r = _polar_sector(p, sector)
    w = L["rep_win1"] if phi < 0.0 else L["rep_win0"]
    lo, hi = L["rep_lo"], L["rep_hi"]
    out = []
    for i in range(int(w[1] - w[0]) + 1):
        a = phi - (w[0] + i) * sector
        c = (r * math.cos(a), r * math.sin(a), p[2])
        g = [max(lo[k] - c[k], c[k] - hi[k], 0.0) for k in range(3)]
        out.append((math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), i, c))
    own = int(-w[0])
    a_lo, a_hi, open_ = L["rep_polar"]
    if not open_:  # the angular extent is not known: every candidate is searched
        return NONE, own, 0.0, out
    # The others: at least as far round as the nearest on either side of the own sector.
    delta = min(a_lo + sector - phi + (NONE if w[1] < 0.5 else 0.0),
                phi - a_hi + sector + (NONE if w[0] > -0.5 else 0.0))
    others = _sector_bound(p, r, lo, hi, L, delta)
    # Past the window: the first copy beyond it on either side.
    beyond = _sector_bound(p, r, lo, hi, L, min(a_lo + (w[1] + 1.0) * sector - phi,
                                                 phi - a_hi - (w[0] - 1.0) * sector))
    return beyond, own, others, out

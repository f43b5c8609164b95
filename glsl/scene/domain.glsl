// Domain operations. p* returns the point moved into the child's space (hg_sdf's naming).
// Rounding uses floor(x + 0.5) rather than round(), whose choice at .5 GLSL leaves open.

// Blender's XYZ Euler rotation R = Rz·Ry·Rx (euler_xyz_matrix in sdf_nodes/vec.py): for Rotate
// where a field gives the angles, its inverse is computed per point from them.
mat3 eulerXyzMatrix(vec3 a) {
    vec3 c = cos(a);
    vec3 s = sin(a);
    return mat3(c.z * c.y, s.z * c.y, -s.y,
                c.z * s.y * s.x - s.z * c.x, s.z * s.y * s.x + c.z * c.x, c.y * s.x,
                c.z * s.y * c.x + s.z * s.x, s.z * s.y * c.x - c.z * s.x, c.y * c.x);
}

// --- repetition (sdf_nodes/repetition.py has the reasoning and the CPU twin) ------------------
// A repetition is the union of copies of its shape. rep*Own gives p in its own cell's copy's
// frame, evaluated first. rep*Next then gives the next copy to evaluate, q being p in its frame:
// only where the closed-form lower bound of the other candidates (rep*Others) is nearer than
// `best`, the candidates of the window in the order of their box's distance, then index, while
// that box is nearer than `best` (`last`: the box distance and index of the one before, y < 0
// after the own cell). rep*Copy gives candidate i in index order (the "all" mode: every one).
// Copies outside the window are no nearer than rep*Beyond. The layout's numbers (the box, the
// windows for either side of the cell's centre) come as uniforms. Per axis, period 0 leaves the
// axis alone and count 0 repeats without end.
// Written for llvmpipe as much as for GPUs: work is skipped by loops that end (an `if` runs
// both of its sides there), so the trip counts say what is skipped; selections are arithmetic
// on 0/1 masks (mix() with a bvec ran several times slower, and a float-weighted mix() may be
// x + a * (y - x), which loses y next to the 1e10 that stands for "no copy"); counters are
// floats stepped like an odometer, since integer division is slow on CPUs' vector units.

// p's own cell (its index per axis) and p in that cell's frame.
void repLinearCell(vec3 p, vec3 period, vec3 count, out vec3 cell, out vec3 q) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = period + (1.0 - on);
    vec3 top = max(count - 1.0, vec3(0.0));
    vec3 o = -0.5 * top;
    vec3 k = floor(p / safe - o + 0.5);
    vec3 lim = vec3(greaterThan(count, vec3(0.0)));
    cell = (k + lim * (clamp(k, vec3(0.0), top) - k)) * on;
    q = p - period * (cell + o);
}

// The candidates on p's side of its cell's centre (c: p in the cell's frame): the window's first
// and last offsets per axis, less those past a limited row's ends.
void repLinearWindow(vec3 c, vec3 cell, vec3 count, vec3 wlo0, vec3 whi0, vec3 wlo1, vec3 whi1,
                     out vec3 wlo, out vec3 whi) {
    vec3 neg = vec3(lessThan(c, vec3(0.0)));
    vec3 lim = vec3(greaterThan(count, vec3(0.0)));
    wlo = wlo0 + neg * (wlo1 - wlo0);
    whi = whi0 + neg * (whi1 - whi0);
    wlo += lim * (max(wlo, -cell) - wlo);
    whi += lim * (min(whi, count - 1.0 - cell) - whi);
}

// Per axis, the gap from c to the box of the copy j cells along.
vec3 repLinearGap(vec3 c, vec3 period, vec3 lo, vec3 hi, vec3 j) {
    vec3 off = period * j;
    return max(max(lo + off - c, c - hi - off), vec3(0.0));
}

// No candidate but the own cell's is nearer: per axis, m is the nearest copy of the window and n
// the nearest but the own; another candidate differs from the own cell on some axis a, so its
// box is at least sqrt(n_a^2 + the other axes' m^2) away. steps: the longest window (0: none).
float repLinearOthers(vec3 c, vec3 period, vec3 lo, vec3 hi, vec3 wlo, vec3 whi, float steps) {
    vec3 m = vec3(1e10);
    vec3 n = vec3(1e10);
    for (int i = 0; i < int(steps); i++) {
        vec3 j = wlo + float(i);
        vec3 none = vec3(greaterThan(j, whi + 0.5));
        if (none.x * none.y * none.z > 0.5) break;
        vec3 g = repLinearGap(c, period, lo, hi, j) + 1e10 * none;
        m = min(m, g);
        n = min(n, g + 1e10 * (1.0 - abs(sign(j))));
    }
    vec3 t = sqrt(n * n + (dot(m, m) - m * m));
    return min(t.x, min(t.y, t.z));
}

// The index of the copy whose frame q is p in, for a Cell node inside (linear_index and
// polar_index in sdf_nodes/repetition.py): worked out from p and q, the same in every mode.
vec3 repLinearIndex(vec3 p, vec3 q, vec3 period, vec3 count) {
    vec3 o = mix(vec3(0.0), -0.5 * (count - 1.0), greaterThan(count, vec3(0.0)));
    vec3 k = floor((p - q) / max(period, vec3(1e-30)) - o + 0.5);
    return mix(k, vec3(0.0), bvec3(period.x == 0.0 || count.x == 1.0, period.y == 0.0 || count.y == 1.0,
                                   period.z == 0.0 || count.z == 1.0));
}

vec3 repPolarIndex(vec3 p, vec3 q, float count) {
    float n = max(floor(count), 1.0);
    float sector = 6.283185307179586 / n;
    if (length(p.xy) < 1e-20 || length(q.xy) < 1e-20) return vec3(0.0);
    float k = floor((atan(p.y, p.x) - atan(q.y, q.x)) / sector + 0.5);
    return vec3(k - n * floor(k / n), 0.0, 0.0);
}

vec3 repLinearOwn(vec3 p, vec3 period, vec3 count) {
    vec3 cell, c;
    repLinearCell(p, period, count, cell, c);
    return c;
}

bool repLinearNext(vec3 p, vec3 period, vec3 count, vec3 lo, vec3 hi, vec3 wlo0, vec3 whi0,
                   vec3 wlo1, vec3 whi1, float cells, float best, inout vec2 last, out vec3 q) {
    vec3 cell, c, wlo, whi;
    repLinearCell(p, period, count, cell, c);
    repLinearWindow(c, cell, count, wlo0, whi0, wlo1, whi1, wlo, whi);
    vec3 size = whi - wlo + 1.0;
    float others = repLinearOthers(c, period, lo, hi, wlo, whi, max(size.x, max(size.y, size.z)));
    // No other candidate is nearer: done, the own cell's point and the best unchanged. Returned
    // early rather than by a loop of no trips: on llvmpipe the folded city's frame takes 0.84 of
    // the time this way (160x90, side by side), the same picture.
    if (others >= best) {
        q = c;
        last = vec2(best, -1.0);
        return false;
    }
    float nearest = best;
    float found = -1.0;
    vec3 pick = vec3(0.0);
    vec3 j = vec3(0.0);  // candidate i's place in the window
    for (int i = 0; i < int(cells); i++) {
        if (j.z >= size.z) break;
        vec3 o = wlo + j;
        // The own cell was taken first: pushed past any best.
        float b = length(repLinearGap(c, period, lo, hi, o)) + 1e20 * step(dot(abs(o), vec3(1.0)), 0.5);
        float fi = float(i);
        bool take = (b > last.x || (b == last.x && fi > last.y)) && b < nearest;
        nearest = take ? b : nearest;
        found = take ? fi : found;
        pick = take ? o : pick;
        j.x += 1.0;
        float wrapX = step(size.x, j.x);
        j = vec3(j.x * (1.0 - wrapX), j.y + wrapX, j.z);
        float wrapY = step(size.y, j.y);
        j = vec3(j.x, j.y * (1.0 - wrapY), j.z + wrapY);
    }
    q = c - period * pick;
    last = vec2(nearest, found);
    return found >= 0.0;
}

bool repLinearCopy(vec3 p, vec3 period, vec3 count, vec3 wlo0, vec3 whi0, vec3 wlo1, vec3 whi1,
                   int i, out vec3 q) {
    vec3 cell, c, wlo, whi;
    repLinearCell(p, period, count, cell, c);
    repLinearWindow(c, cell, count, wlo0, whi0, wlo1, whi1, wlo, whi);
    vec3 size = whi - wlo + 1.0;
    // i = x + size.x * (y + size.y * z); the halves keep floor() off the exact quotients.
    float fi = float(i);
    float row = floor((fi + 0.5) / size.x);
    vec3 j = vec3(fi - row * size.x, row - floor((row + 0.5) / size.y) * size.y,
                  floor((fi + 0.5) / (size.x * size.y)));
    q = c - period * (wlo + j);
    return j.z < size.z;
}

float repLinearBeyond(vec3 p, vec3 period, vec3 count, vec3 lo, vec3 hi, vec3 wlo0, vec3 whi0,
                      vec3 wlo1, vec3 whi1, vec3 open) {
    vec3 cell, c, wlo, whi;
    repLinearCell(p, period, count, cell, c);
    repLinearWindow(c, cell, count, wlo0, whi0, wlo1, whi1, wlo, whi);
    vec3 lim = vec3(greaterThan(count, vec3(0.0)));
    // The first copy past the window on either side, pushed out where a limited row has none.
    vec3 ahead = clamp(lo + (whi + 1.0) * period - c, -1e10, 1e10);
    vec3 behind = clamp(c - hi - (wlo - 1.0) * period, -1e10, 1e10);
    ahead += 2e10 * lim * vec3(greaterThan(cell + whi + 1.0, count - 1.0));
    behind += 2e10 * lim * vec3(lessThan(cell + wlo - 1.0, vec3(0.0)));
    vec3 gap = clamp(min(ahead, behind), 0.0, 1e10);
    // Every copy shares the box's extent along the axes that do not repeat.
    vec3 still = max(max(lo - p, p - hi), vec3(0.0)) * vec3(equal(period, vec3(0.0)));
    vec3 d = sqrt(gap * gap + dot(still, still)) + 1e10 * (1.0 - open);
    return min(d.x, min(d.y, d.z));
}

// p's angle within its own sector (|angle| <= sector / 2) and its distance from the Z axis.
vec2 repPolarSector(vec3 p, float sector) {
    float a = atan(p.y, p.x);
    return vec2(a - sector * floor(a / sector + 0.5), length(p.xy));
}

// The window on the side of s's angle: its first and last offsets.
vec2 repPolarWindow(vec2 s, vec3 win0, vec3 win1) {
    return win0.xy + float(s.x < 0.0) * (win1.xy - win0.xy);
}

// The distance from p (s: its angle in its sector and radius) to copies whose box lies at
// least `delta` round from it (polar: the box's angular extent; radial: its distance range
// from the axis): they lie in an annular sector.
float repPolarSectorBound(vec3 p, vec2 s, vec3 lo, vec3 hi, vec3 radial, float delta) {
    float cd = cos(clamp(delta, 0.0, 3.14159265));
    float rho = clamp(s.y * cd, radial.x, radial.y);
    float across = max(s.y * s.y + rho * rho - 2.0 * s.y * rho * cd, 0.0);
    float gz = max(max(lo.z - p.z, p.z - hi.z), 0.0);
    return sqrt(across + gz * gz);
}

vec3 repPolarOwn(vec3 p, float sector) {
    vec2 s = repPolarSector(p, sector);
    return vec3(s.y * cos(s.x), s.y * sin(s.x), p.z);
}

bool repPolarNext(vec3 p, float sector, vec3 lo, vec3 hi, vec3 win0, vec3 win1, vec3 polar,
                  vec3 radial, float cells, float best, inout vec2 last, out vec3 q) {
    vec2 s = repPolarSector(p, sector);
    vec2 w = repPolarWindow(s, win0, win1);
    // The others than the own sector: a sector bound from the nearest on either side, where
    // the shape's angular extent is known (0 otherwise: they are always searched).
    float delta = min(polar.x + sector - s.x + 1e10 * step(w.y, 0.5),
                      s.x - polar.y + sector + 1e10 * step(-0.5, w.x));
    float others = polar.z * repPolarSectorBound(p, s, lo, hi, radial, delta);
    float nearest = best;
    float found = -1.0;
    float pick = s.x;
    for (int i = 0; i < int(others < best ? cells : 0.0); i++) {
        float fi = float(i);
        if (fi > w.y - w.x + 0.5) break;
        float o = w.x + fi;
        float a = s.x - o * sector;
        vec3 c = vec3(s.y * cos(a), s.y * sin(a), p.z);
        float b = length(max(max(lo - c, c - hi), vec3(0.0))) + 1e20 * step(abs(o), 0.5);
        bool take = (b > last.x || (b == last.x && fi > last.y)) && b < nearest;
        nearest = take ? b : nearest;
        found = take ? fi : found;
        pick = take ? a : pick;
    }
    q = vec3(s.y * cos(pick), s.y * sin(pick), p.z);
    last = vec2(nearest, found);
    return found >= 0.0;
}

bool repPolarCopy(vec3 p, float sector, vec3 win0, vec3 win1, int i, out vec3 q) {
    vec2 s = repPolarSector(p, sector);
    vec2 w = repPolarWindow(s, win0, win1);
    float a = s.x - (w.x + float(i)) * sector;
    q = vec3(s.y * cos(a), s.y * sin(a), p.z);
    return float(i) < w.y - w.x + 0.5;
}

// polar: the shape's angular extent (from, to) and 1 where copies lie past the window;
// radial: its distance range from the Z axis (nearest, farthest).
float repPolarBeyond(vec3 p, float sector, vec3 lo, vec3 hi, vec3 win0, vec3 win1, vec3 polar,
                     vec3 radial) {
    vec2 s = repPolarSector(p, sector);
    vec2 w = repPolarWindow(s, win0, win1);
    float delta = min(polar.x + (w.y + 1.0) * sector - s.x, s.x - polar.y - (w.x - 1.0) * sector);
    return repPolarSectorBound(p, s, lo, hi, radial, delta) + 1e10 * (1.0 - polar.z);
}

// --- the previous repetition (the "previous" mode: benchmarks' baseline, tests' foil) ----------
// The own cell only (pRepeat, pRepeatLimited, pPolar), or it and the nearest neighbour cell on
// each axis (pRepeatNeighbor): not a bound for shapes off-centre in their cell.

vec3 pRepeat(vec3 p, vec3 period) {
    vec3 safe = mix(vec3(1.0), period, notEqual(period, vec3(0.0)));
    vec3 q = p - safe * floor(p / safe + 0.5);
    return mix(p, q, vec3(notEqual(period, vec3(0.0))));
}

// Cell i of the 2^k cells nearest to p (k repeated axes): bit j of i steps to the neighbour
// on the j-th repeated axis, so an axis left alone costs no evaluations.
vec3 pRepeatNeighbor(vec3 p, vec3 period, int i) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = mix(vec3(1.0), period, on);
    vec3 q = p - safe * floor(p / safe + 0.5);
    vec3 stepTo = mix(safe, -safe, vec3(greaterThanEqual(q, vec3(0.0))));
    vec3 bits = vec3(0.0);
    int b = i;
    if (on.x > 0.5) { bits.x = float(b & 1); b = b >> 1; }
    if (on.y > 0.5) { bits.y = float(b & 1); b = b >> 1; }
    if (on.z > 0.5) { bits.z = float(b & 1); }
    return mix(p, q + stepTo * bits, on);
}

vec3 pRepeatLimited(vec3 p, vec3 period, vec3 count) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = mix(vec3(1.0), period, on);
    vec3 n = max(count, vec3(1.0));
    vec3 o = -0.5 * (n - 1.0);
    vec3 cell = clamp(floor(p / safe - o + 0.5), vec3(0.0), n - 1.0);
    return mix(p, p - safe * (cell + o), on);
}

vec3 pPolar(vec3 p, float sector) {
    float r = length(p.xy);
    float a = atan(p.y, p.x);
    a -= sector * floor(a / sector + 0.5);
    return vec3(r * cos(a), r * sin(a), p.z);
}

vec3 pTwist(vec3 p, float rate) {
    float a = rate * p.z;
    float c = cos(a);
    float s = sin(a);
    return vec3(c * p.x + s * p.y, -s * p.x + c * p.y, p.z);
}

vec3 pBend(vec3 p, float rate) {
    float a = rate * p.x;
    float c = cos(a);
    float s = sin(a);
    return vec3(c * p.x + s * p.z, p.y, -s * p.x + c * p.z);
}

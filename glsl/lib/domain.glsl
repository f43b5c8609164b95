// Domain operations. p* returns the point moved into the child's space (hg_sdf's naming).
// Rounding uses floor(x + 0.5) rather than round(), whose choice at .5 GLSL leaves open.

// --- repetition (sdf_nodes/repetition.py has the reasoning and the CPU twin) ------------------
// A repetition is the union of copies of its shape. rep*Next picks, from a window of candidate
// copies around p's own cell, the one whose bounding box is nearest after `last` (ordered by box
// distance, then index), if that box is nearer than `best`: q is then p in that copy's frame and
// `last` moves on to it. Copies outside the window are no nearer than rep*Beyond. The layout's
// numbers (the box, the windows for either side of the cell's centre) come as uniforms.
// Per axis, period 0 leaves the axis alone and count 0 repeats without end. Selections use
// mix() with a bvec, which picks exactly: with a float weight a driver may compute
// x + a * (y - x), which loses y entirely next to the 1e10 that stands for "no copy".

// p's own cell (its index per axis) and p in that cell's frame.
void repLinearCell(vec3 p, vec3 period, vec3 count, out vec3 cell, out vec3 q) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = mix(vec3(1.0), period, on);
    vec3 top = max(count - 1.0, vec3(0.0));
    vec3 o = -0.5 * top;
    vec3 k = floor(p / safe - o + 0.5);
    k = mix(k, clamp(k, vec3(0.0), top), vec3(greaterThan(count, vec3(0.0)))) * on;
    cell = k;
    q = p - period * (k + o);
}

bool repLinearNext(vec3 p, vec3 period, vec3 count, vec3 lo, vec3 hi, vec3 wlo0, vec3 whi0,
                   vec3 wlo1, vec3 whi1, float cells, float best, inout vec2 last, out vec3 q) {
    vec3 cell, c;
    repLinearCell(p, period, count, cell, c);
    bvec3 neg = lessThan(c, vec3(0.0));
    vec3 wlo = mix(wlo0, wlo1, neg);
    ivec3 size = ivec3(mix(whi0, whi1, neg) - wlo + 1.5);
    int total = size.x * size.y * size.z;
    vec3 lim = vec3(greaterThan(count, vec3(0.0)));
    float nearest = best;
    float found = -1.0;
    vec3 pick = vec3(0.0);
    for (int i = 0; i < int(cells); i++) {
        if (i >= total) break;
        vec3 j = wlo + vec3(float(i % size.x), float((i / size.x) % size.y), float(i / (size.x * size.y)));
        vec3 k = cell + j;
        if (dot(lim, vec3(lessThan(k, vec3(0.0))) + vec3(greaterThan(k, count - 1.0))) > 0.0) continue;
        vec3 off = period * j;
        float b = length(max(max(lo + off - c, c - hi - off), vec3(0.0)));
        float fi = float(i);
        if ((b > last.x || (b == last.x && fi > last.y)) && b < nearest) {
            nearest = b;
            found = fi;
            pick = off;
        }
    }
    if (found < 0.0) return false;
    last = vec2(nearest, found);
    q = c - pick;
    return true;
}

float repLinearBeyond(vec3 p, vec3 period, vec3 count, vec3 lo, vec3 hi, vec3 wlo0, vec3 whi0,
                      vec3 wlo1, vec3 whi1, vec3 open) {
    vec3 cell, c;
    repLinearCell(p, period, count, cell, c);
    bvec3 neg = lessThan(c, vec3(0.0));
    vec3 wlo = mix(wlo0, wlo1, neg);
    vec3 whi = mix(whi0, whi1, neg);
    vec3 lim = vec3(greaterThan(count, vec3(0.0)));
    // The first copy past the window on either side; 1e10 where a limited row has none.
    vec3 ahead = clamp(lo + (whi + 1.0) * period - c, -1e10, 1e10);
    vec3 behind = clamp(c - hi - (wlo - 1.0) * period, -1e10, 1e10);
    vec3 noAhead = lim * vec3(greaterThan(cell + whi + 1.0, count - 1.0));
    vec3 noBehind = lim * vec3(lessThan(cell + wlo - 1.0, vec3(0.0)));
    ahead = mix(ahead, vec3(1e10), greaterThan(noAhead, vec3(0.5)));
    behind = mix(behind, vec3(1e10), greaterThan(noBehind, vec3(0.5)));
    vec3 gap = clamp(min(ahead, behind), 0.0, 1e10);
    // Every copy shares the box's extent along the axes that do not repeat.
    vec3 still = mix(vec3(0.0), max(max(lo - p, p - hi), vec3(0.0)), equal(period, vec3(0.0)));
    vec3 d = mix(vec3(1e10), sqrt(gap * gap + dot(still, still)), greaterThan(open, vec3(0.5)));
    return min(d.x, min(d.y, d.z));
}

// p's angle within its own sector (|angle| <= sector / 2) and its distance from the Z axis.
vec2 repPolarSector(vec3 p, float sector) {
    float a = atan(p.y, p.x);
    return vec2(a - sector * floor(a / sector + 0.5), length(p.xy));
}

bool repPolarNext(vec3 p, float sector, vec3 lo, vec3 hi, vec3 win0, vec3 win1, float cells,
                  float best, inout vec2 last, out vec3 q) {
    vec2 s = repPolarSector(p, sector);
    vec3 w = s.x < 0.0 ? win1 : win0;
    int total = int(w.y - w.x + 1.5);
    float nearest = best;
    float found = -1.0;
    float pick = 0.0;
    for (int i = 0; i < int(cells); i++) {
        if (i >= total) break;
        float a = s.x - (w.x + float(i)) * sector;
        vec3 c = vec3(s.y * cos(a), s.y * sin(a), p.z);
        float b = length(max(max(lo - c, c - hi), vec3(0.0)));
        float fi = float(i);
        if ((b > last.x || (b == last.x && fi > last.y)) && b < nearest) {
            nearest = b;
            found = fi;
            pick = a;
        }
    }
    if (found < 0.0) return false;
    last = vec2(nearest, found);
    q = vec3(s.y * cos(pick), s.y * sin(pick), p.z);
    return true;
}

// polar: the shape's angular extent (from, to) and 1 where copies lie past the window;
// radial: its distance range from the Z axis (nearest, farthest).
float repPolarBeyond(vec3 p, float sector, vec3 lo, vec3 hi, vec3 win0, vec3 win1, vec3 polar,
                     vec3 radial) {
    vec2 s = repPolarSector(p, sector);
    vec3 w = s.x < 0.0 ? win1 : win0;
    // They lie in an annular sector at least `delta` round from p.
    float delta = clamp(min(polar.x + (w.y + 1.0) * sector - s.x, s.x - polar.y - (w.x - 1.0) * sector),
                        0.0, 3.14159265);
    float cd = cos(delta);
    float rho = clamp(s.y * cd, radial.x, radial.y);
    float across = max(s.y * s.y + rho * rho - 2.0 * s.y * rho * cd, 0.0);
    float gz = max(max(lo.z - p.z, p.z - hi.z), 0.0);
    return polar.z > 0.5 ? sqrt(across + gz * gz) : 1e10;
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

// Heightfields (sdf_nodes/nodes/heightfield.py is the Python twin; docs/heightfield.md the
// design). A grid of values in an R32F texture; grid point (0, 0) on the (-X, -Y) corner of
// the extent, (n-1) on the (+X, +Y) corner, bilinear between. The packed arguments:
//   shape = (size.x, size.y, height, offset)   from the node's params (the uniform block)
//   info  = (1/sqrt(1+L^2) for the steepest slope L anywhere, min value, max value, cone
//            scale)   from the grid's content and the node's size and height
// Samplers: heights (R32F values), cones (RG32F cone ratio and value), reach (RGBA32F
// distances to steep cells, for the distance bound).
//   trace = (step_texels, refine_steps, max_steps, min_step)   the traversal's settings
// f* are distances for map(); hfTrace* search one ray for the surface (the marcher's ray
// hooks) and return a t before which the ray does not touch the heightfield: the hit, found
// from above, or 1e20 when the ray misses it.

// The grid cell of texel coordinates uv, clamped to an n-texel grid: its lower and upper
// corners (the same texel where the grid is one texel wide) and the fraction across it.
vec2 hfBilinearCell(ivec2 n, vec2 uv, out ivec2 i0, out ivec2 i1) {
    vec2 c = clamp(uv, vec2(0.0), vec2(n - 1));
    i0 = clamp(ivec2(floor(c)), ivec2(0), max(n - 2, ivec2(0)));
    i1 = min(i0 + 1, n - 1);
    return c - vec2(i0);
}

// Bilinear value at texel coordinates uv, clamped to the grid: four texelFetch and the same
// arithmetic as HeightGrid.sample in Python, so the CPU oracle and the GPU agree. Hardware
// filtering would do it in one fetch, but with the weights quantised (8 bits on most GPUs),
// which the Lipschitz bound and the oracle comparison cannot tolerate. A fetch counter for
// the benchmark (bench/heightfield_methods.py) counts one per lookup, as a filtered fetch would.
float hfValue(sampler2D tex, vec2 uv) {
// HF_TEXEL turns a fetched texel into its value: the R channel of the R32F grid. The Shadertoy
// export, whose channels are 8-bit images, defines it to decode a 16-bit code from R and G
// (lib/heightfield_shadertoy.glsl). Defined here, in the function, so the map passes that
// take hfValue alone (glsl/heightfield/textures.py) get it too.
#ifndef HF_TEXEL
#define HF_TEXEL(c) ((c).r)
#endif
#ifdef SDF_COUNT_FETCHES
    sdfFetches += 1;
#endif
    ivec2 i0, i1;
    vec2 f = hfBilinearCell(textureSize(tex, 0), uv, i0, i1);
    float a = HF_TEXEL(texelFetch(tex, i0, 0));
    float b = HF_TEXEL(texelFetch(tex, ivec2(i1.x, i0.y), 0));
    float d = HF_TEXEL(texelFetch(tex, ivec2(i0.x, i1.y), 0));
    float e = HF_TEXEL(texelFetch(tex, i1, 0));
    float lo = a + (b - a) * f.x;
    float hi = d + (e - d) * f.x;
    return lo + (hi - lo) * f.y;
}

vec2 hfTexelCoord(vec2 q, vec2 size, ivec2 n) {
    return (q / size + 0.5) * vec2(n - 1);
}

// World height of the surface above the point q.xy (node frame: centre at the origin).
float hfSurface(vec2 q, sampler2D heights, vec4 shape) {
    return shape.w + shape.z * hfValue(heights, hfTexelCoord(q, shape.xy, textureSize(heights, 0)));
}

// Vertical gap between a point and the surface below it: > 0 above, <= 0 in the solid. Only
// the traversals call it: one lookup of theirs each, counted for the `steps` view.
float hfGap(vec3 q, sampler2D heights, vec4 shape) {
#ifdef SDF_RAY_LOOKUPS
    sdfRayLookups += 1;
#endif
    return q.z - hfSurface(q.xy, heights, shape);
}

float hfTop(vec4 info, vec4 shape) {
    return shape.w + shape.z * info.z;
}

// A 1-Lipschitz lower bound of the distance to the surface from q, a vertical gap g above it
// (below: the same, negated). With L the steepest slope anywhere, g/sqrt(1+L^2) is one: a
// surface point y is reached from the point below q along a path no steeper than L, so
// |g| <= |dz| + L |dxy| <= sqrt(1+L^2) |q - y|. It is too cautious on gentle ground near
// steep ground, which AO and soft shadows, reading map() as a distance, show as darkening.
// So also, for k = L/2, L/4, L/8, L/16: where no cell steeper than k is nearer than D
// horizontally, surface points nearer than D are reached with slopes <= k, and farther ones
// are farther than D, so min(D, g/sqrt(1+k^2)) is a bound too, and 1-Lipschitz if D is (where
// its second part is the smaller, the ground within D is no steeper than k); the largest of
// them is the bound. D at q: the reach map (exact distances at grid points, in spacings)
// interpolated bilinearly, in metres, less a cell diagonal (so that it stays below the
// distance between grid points), over sqrt(2) (neighbouring grid points differ by at most a
// spacing, so the interpolation is at most sqrt(2)-Lipschitz). Outside the extent it is
// taken at the nearest point inside, which only shortens it, as clamping shortens paths.
// A nearest-grid-point lookup would jump at cell borders, and a jump (h growing faster than
// the step that got there) collapses the penumbra estimate of soft shadows into black specks.
// HeightGrid.bound is the Python twin.
float hfBound(vec3 q, sampler2D heights, sampler2D reach, vec4 info, vec4 shape) {
    ivec2 n = textureSize(heights, 0);
    vec2 uv = hfTexelCoord(q.xy, shape.xy, n);
    float gap = q.z - (shape.w + shape.z * hfValue(heights, uv));
    float a = abs(gap);
    float best = a * info.x;
#ifndef HF_PLAIN_BOUND
// The Shadertoy export has no reach map (its channels take images, not computed maps) and
// defines HF_PLAIN_BOUND: the bound is then a * info.x alone, still 1-Lipschitz.
#ifdef SDF_COUNT_FETCHES
    sdfFetches += 1;
#endif
    vec2 spacing = shape.xy / vec2(max(n - 1, ivec2(1)));
    vec2 c = clamp(uv, vec2(0.0), vec2(n - 1));
    ivec2 i0 = clamp(ivec2(floor(c)), ivec2(0), max(n - 2, ivec2(0)));
    ivec2 i1 = min(i0 + 1, n - 1);
    vec2 f = c - vec2(i0);
    vec4 r00 = texelFetch(reach, i0, 0);
    vec4 r10 = texelFetch(reach, ivec2(i1.x, i0.y), 0);
    vec4 r01 = texelFetch(reach, ivec2(i0.x, i1.y), 0);
    vec4 r11 = texelFetch(reach, i1, 0);
    vec4 lo = r00 + (r10 - r00) * f.x;
    vec4 hi = r01 + (r11 - r01) * f.x;
    vec4 near = ((lo + (hi - lo) * f.y) * min(spacing.x, spacing.y) - length(spacing)) * 0.7071067811865476;
    float k2 = 1.0 / (info.x * info.x) - 1.0;  // L^2
    for (int k = 0; k < 4; k++) {
        k2 *= 0.25;
        best = max(best, min(near[k], a / sqrt(1.0 + k2)));
    }
#endif
    return gap < 0.0 ? -best : best;
}

// Open extent: the larger of the distance to the box (extent x floor..highest point), which is
// exact, and the bound of the surface. The larger of two bounds of an intersection's parts
// bounds the intersection.
float fHeightfieldOpen(vec3 q, sampler2D heights, sampler2D reach, vec4 info, vec4 shape, float base) {
    float top = hfTop(info, shape);
    float bottom = min(shape.w - base, top);
    float box = fBox(q - vec3(0.0, 0.0, 0.5 * (top + bottom)), vec3(0.5 * shape.xy, 0.5 * (top - bottom)));
    return max(box, hfBound(q, heights, reach, info, shape));
}

// Clamped extent: the edge heights continue outward (no steeper than inside), no floor.
float fHeightfieldClamp(vec3 q, sampler2D heights, sampler2D reach, vec4 info, vec4 shape, float base) {
    return hfBound(q, heights, reach, info, shape);
}

// The part [t0, t1] of the ray (t in [0, tMax]) inside the axis box lo..hi; t0 > t1 if none.
vec2 hfSlab(vec3 ro, vec3 rd, float tMax, vec3 lo, vec3 hi) {
    float t0 = 0.0;
    float t1 = tMax;
    for (int i = 0; i < 3; i++) {
        if (abs(rd[i]) < 1e-12) {
            if (ro[i] < lo[i] || ro[i] > hi[i]) return vec2(1.0, 0.0);
        } else {
            float a = (lo[i] - ro[i]) / rd[i];
            float b = (hi[i] - ro[i]) / rd[i];
            t0 = max(t0, min(a, b));
            t1 = min(t1, max(a, b));
        }
    }
    return vec2(t0, t1);
}

vec2 hfSegmentOpen(vec3 ro, vec3 rd, float tMax, vec4 info, vec4 shape, float base) {
    float top = hfTop(info, shape);
    return hfSlab(ro, rd, tMax, vec3(-0.5 * shape.xy, min(shape.w - base, top)), vec3(0.5 * shape.xy, top));
}

// Clamped: the slab between the lowest and highest surface points; below it all is solid.
vec2 hfSegmentClamp(vec3 ro, vec3 rd, float tMax, vec4 info, vec4 shape, float base) {
    float bottom = shape.w + shape.z * info.y;
    if (ro.z < bottom) return vec2(0.0, tMax);  // starts in the solid: hit at once
    return hfSlab(ro, rd, tMax, vec3(-1e30, -1e30, bottom), vec3(1e30, 1e30, hfTop(info, shape)));
}

// Interval bisection: ta above the surface, tb in the solid; returns the end that stays above,
// so the result never lies inside the heightfield.
float hfRefine(vec3 ro, vec3 rd, float ta, float tb, float steps, sampler2D heights, vec4 shape) {
    for (int i = 0; i < int(steps); i++) {
        float tm = 0.5 * (ta + tb);
        if (hfGap(ro + rd * tm, heights, shape) > 0.0) ta = tm; else tb = tm;
    }
    return ta;
}

// Smallest grid spacing in metres.
float hfTexelSize(sampler2D heights, vec4 shape) {
    vec2 n = vec2(max(textureSize(heights, 0) - 1, ivec2(1)));
    return min(shape.x / n.x, shape.y / n.y);
}

// `sphere`: no search of its own; the marcher's sphere tracing on map()'s bound does the work.
// The benchmark defines SDF_TRACE_SPHERE to sphere-trace the bound of the heightfield alone
// here, so that its fetches can be counted like the other methods': until the bound is below
// a thousandth of a grid spacing.
float hfTraceSphere(vec3 ro, vec3 rd, vec2 seg, sampler2D heights, sampler2D cones, sampler2D reach, vec4 info, vec4 shape, vec4 trace) {
#ifdef SDF_TRACE_SPHERE
    if (seg.x > seg.y) return 1e20;
    float eps = 1e-3 * hfTexelSize(heights, shape);
    float t = seg.x;
    for (int i = 0; i < int(trace.z); i++) {
        float d = hfBound(ro + rd * t, heights, reach, info, shape);
        if (d <= eps) return t;
        t += d;
        if (t > seg.y) return 1e20;
    }
    return t;
#else
    return 0.0;
#endif
}

// `bisection`, the method of the heightfield lecture (docs/heightfield.md): small increments along the ray (step_texels grid spacings of
// horizontal travel; a near-vertical ray crosses its column in one step) until a point lies in
// the solid, then interval bisection between the last two points.
float hfTraceBisection(vec3 ro, vec3 rd, vec2 seg, sampler2D heights, sampler2D cones, sampler2D reach, vec4 info, vec4 shape, vec4 trace) {
    if (seg.x > seg.y) return 1e20;
    if (hfGap(ro + rd * seg.x, heights, shape) <= 0.0) return seg.x;  // entered through a wall
    float dt = trace.x * hfTexelSize(heights, shape) / max(length(rd.xy), 1e-6);
    float ta = seg.x;
    for (int i = 0; i < int(trace.z); i++) {
        float tb = min(ta + dt, seg.y);
        if (hfGap(ro + rd * tb, heights, shape) <= 0.0) return hfRefine(ro, rd, ta, tb, trace.y, heights, shape);
        if (tb >= seg.y) return 1e20;
        ta = tb;
    }
    return ta;
}

// The cone map holds (cone ratio, value) per texel, as Dummer's relief maps do, so one lookup
// gives a cone step both: the cone ratio (horizontal / vertical, world units after `scale`) at
// texel coordinates uv, the smallest of the four texels around uv since the map is only known
// at grid points, and the bilinear value there.
vec2 hfConeValue(sampler2D cones, vec2 uv, float scale) {
#ifdef SDF_COUNT_FETCHES
    sdfFetches += 1;
#endif
#ifdef SDF_RAY_LOOKUPS
    sdfRayLookups += 1;
#endif
    ivec2 i0, i1;
    vec2 f = hfBilinearCell(textureSize(cones, 0), uv, i0, i1);
    vec2 a = texelFetch(cones, i0, 0).rg;
    vec2 b = texelFetch(cones, ivec2(i1.x, i0.y), 0).rg;
    vec2 d = texelFetch(cones, ivec2(i0.x, i1.y), 0).rg;
    vec2 e = texelFetch(cones, i1, 0).rg;
    float lo = a.y + (b.y - a.y) * f.x;
    float hi = d.y + (e.y - d.y) * f.x;
    return vec2(min(min(a.x, b.x), min(d.x, e.x)) * scale, lo + (hi - lo) * f.y);
}

// Cone stepping (Dummer 2006; relaxed: Policarpo and Oliveira, GPU Gems 3 ch. 18). From a
// point a gap g above the surface, the cone of ratio c with its apex on the surface below
// holds no surface (a relaxed cone: none that a ray could cross twice), so the ray may go on
// until it leaves the cone: s = c g / (|rd.xy| - c rd.z). The relaxed map lets the ray pass
// the surface once, and bisection of the last step finds the crossing. The conservative map
// would only approach the surface from above, ever more slowly, and a ray grazing a crest
// would stop on it as if it hit; so every step is at least min_step grid spacings, which lets
// the ray pass grazed crests and cross the surface, and the crossing is bisected as well.
float hfConeMarch(vec3 ro, vec3 rd, vec2 seg, sampler2D heights, sampler2D cones, sampler2D reach, vec4 info, vec4 shape, vec4 trace) {
    if (seg.x > seg.y) return 1e20;
    ivec2 n = textureSize(cones, 0);
    float horizontal = length(rd.xy);
    float minStep = trace.w * hfTexelSize(heights, shape);
    float t = seg.x;
    vec3 q = ro + rd * t;
    vec2 cv = hfConeValue(cones, hfTexelCoord(q.xy, shape.xy, n), info.w);
    float gap = q.z - (shape.w + shape.z * cv.y);
    if (gap <= 0.0) return t;
    for (int i = 0; i < int(trace.z); i++) {
        float denom = horizontal - cv.x * rd.z;
        // A ray climbing at least as steeply as the cone's side never leaves it.
        if (denom <= 0.0) return 1e20;
        float tPrev = t;
        t = min(t + max(cv.x * gap / denom, minStep), seg.y);
        q = ro + rd * t;
        cv = hfConeValue(cones, hfTexelCoord(q.xy, shape.xy, n), info.w);
        gap = q.z - (shape.w + shape.z * cv.y);
        if (gap <= 0.0) return hfRefine(ro, rd, tPrev, t, trace.y, heights, shape);
        if (t >= seg.y) return 1e20;
    }
    return t;
}

float hfTraceCone(vec3 ro, vec3 rd, vec2 seg, sampler2D heights, sampler2D cones, sampler2D reach, vec4 info, vec4 shape, vec4 trace) {
    return hfConeMarch(ro, rd, seg, heights, cones, reach, info, shape, trace);
}

float hfTraceRelaxedCone(vec3 ro, vec3 rd, vec2 seg, sampler2D heights, sampler2D cones, sampler2D reach, vec4 info, vec4 shape, vec4 trace) {
    return hfConeMarch(ro, rd, seg, heights, cones, reach, info, shape, trace);
}

// The sphere tracer and its shading, shared by every view: the renderer (GLSL 330 core) and
// the exports (WebGL 2 and Shadertoy, GLSL ES 3.00). Kept to what both languages accept: no
// declarations of its own beyond types and functions, explicit int/float conversions, no
// recursion, no layout qualifiers. What differs lives around it:
//   before it: the scene's map() and mapMaterial() (glsl/scene/codegen.py) and the settings it reads
//              (render_settings.glsl, as uniforms or as constants);
//   after it:  an entry point (main_renderer.glsl, main_webgl.glsl, main_shadertoy.glsl) that
//              defines the two prototypes below and calls shade() per sample.

struct Ray {
    vec3 origin;
    vec3 dir;
    float tMax;
};

// The camera's ray through a pixel position (in pixels from the image's lower-left corner),
// and the planar depth of a world point in front of that camera: defined by the entry point.
Ray cameraRay(vec2 pixel);
float viewDepth(vec3 p);

// Where the relative epsilon counts from along the camera ray: its start, except where the ray
// starts behind the eye. Blender's orthographic viewport puts the near plane clip_end / 2 behind
// the view (so everything around it shows); counted from there, the epsilon would be that of a
// surface 500 m away. cameraRay() sets it, shade() sets it back to 0 for shadow and AO rays.
float rayEpsilonOrigin = 0.0;

// Nor can the march get closer to a surface than the precision of the point it samples,
// r.origin + r.dir * t, about an ulp of t (float: 2^-23 of it) for each term: where the
// epsilon asked is smaller (in Blender's orthographic viewport, whose eye sits at the view's
// centre, every surface near that centre is met ~500 m along its ray with an epsilon of ~0),
// the distance never falls below it and the ray misses. Eight ulps of t is the floor.
float hitEpsilon(float t) {
    float eps = uEpsilonRelative != 0 ? uEpsilon * max(t - rayEpsilonOrigin, 1e-3) : uEpsilon;
    return max(eps, t * 1e-6);
}

// A line above hitEpsilon: hitEpsilon(t) <= near + slope t for every t >= 0, as (near, slope).
vec2 hitEpsilonLine() {
    bool relative = uEpsilonRelative != 0;
    float near = relative ? uEpsilon * (1e-3 + max(-rayEpsilonOrigin, 0.0)) : uEpsilon;
    return vec2(near, (relative ? uEpsilon : 0.0) + 1e-6);
}

// Whether a ray, at t along dir from o, can still come near the scene, from the boxes that
// hold its surfaces (uOccluderLo/Hi). Outside a box the distance f to it is convex along
// the ray (the distance to a convex set is), so past t it never falls below the tangent
// f + g (t' - t), g its slope now: a ray moving away from the box (g >= 0) gets no nearer,
// and at every t' >= t it stays at least t' min(f / t, g) away. What map() reports for the
// box's part is at least uOccluderScale times that (a field's step factor shortens it), or
// uOccluderFloor (a repetition's bound of its far copies), the smaller, so with no sample
// past tEnd it bounds the penumbra ratio map() / t' a shadow feeler would read on. Returns
// the least that ratio can be over every box, where the ray moves away from each faster than
// `line` (near, slope) grows and is farther than it now, and each floor is above the line at
// tEnd, so that no later sample can come within the line; else -1 (something may be ahead).
float clearance(vec3 o, vec3 dir, float t, float tEnd, vec2 line) {
    if (uOccluders == 0) return -1.0;
    vec3 p = o + dir * t;
    float least = 1e30;
    for (int i = 0; i < uOccluders; i++) {
        vec3 below = uOccluderLo[i] - p;
        vec3 above = p - uOccluderHi[i];
        vec3 gap = max(max(below, above), 0.0);   // per axis, how far outside the box p is
        float f = length(gap);
        // f's gradient is gap / f, each axis signed by the side of the box p is on
        float g = dot(dir, sign(above - below) * gap) / max(f, 1e-30);
        f *= uOccluderScale[i];
        g *= uOccluderScale[i];
        float floorHere = uOccluderFloor[i];
        if (f <= line.x + line.y * t || g < line.y || floorHere <= line.x + line.y * tEnd) return -1.0;
        least = min(least, min(min(f / max(t, 1e-30), g), floorHere / max(tEnd, 1e-30)));
    }
    return least;
}

// The march stops within the hit epsilon of a surface: short of it by up to epsilon times the
// distance (0.05 % by default), more on a slanted surface. Enough for shading, not for a Depth
// pass or a world position that is Z-combined with another renderer's. Secant steps on
// f(t) = fsign * map() along the ray, from the stop and one sphere step on (which cannot
// cross the surface), find f's zero: exact for a plane, a few ulps for smooth surfaces. The
// sample with the smallest |f| is kept, so a ray that grazes a rim closer than epsilon
// without crossing it (f has no zero there and the secant runs off) stays where it stopped.
// Runs after the ray hooks have ended: the plain distance, whose zero is the surface itself.
// The loop's start is a uniform that is always 0 so the compiler keeps one map() call site.
float refineHit(Ray r, float t, float f, float fsign) {
    float best = t;
    float bestF = abs(f);
    float ta = t;
    float fa = f;
    float tb = t + f;
    for (int i = min(uMaxSteps, 0); i < 4; i++) {
        float fb = fsign * map(r.origin + r.dir * tb);
        if (abs(fb) < bestF) {
            best = tb;
            bestF = abs(fb);
        }
        if (fb == fa || bestF == 0.0) break;
        float tn = max(tb - fb * (tb - ta) / (fb - fa), 0.0);
        ta = tb;
        fa = fb;
        tb = tn;
    }
    return best;
}

// Sphere tracing, with over-relaxation as an option. A step of omega times the distance is
// tried; if its sphere does not overlap the sphere around the point it came from
// (d > r_here + r_there), the step overshot and is redone as a plain step of r_here.
//   RENDER_RELAXATION_FIXED: Keinert et al. 2014, "Enhanced Sphere Tracing": a fixed omega,
//                         and after the first overshoot the ray goes on with omega = 1.
//   RENDER_RELAXATION_AUTO:  Balint and Valasek 2018, "Accelerating Sphere Tracing": omega from
//                         the running slope m of the distance along the ray, 2 / (1 - m)
//                         capped at uOverRelax, re-estimated after an overshoot.
// omega = 1 is plain sphere tracing. One map() call per iteration keeps the compiled code
// small (drivers inline every call site). Returns (t, steps, hit).
vec3 march(Ray r) {
#ifdef SDF_RAY_HOOKS
    // Shapes that search a ray themselves (heightfields) do it once here; map() then steps
    // straight to what they found unless something else is nearer (glsl/scene/codegen.py).
    sdfRayBegin(r.origin, r.dir, r.tMax);
#endif
    float t = 0.0;
    float d = 0.0;          // the step being tried from t
    float here = 0.0;       // |distance| at t
    float fsign = 1.0;      // rays that start inside a shape march on -map()
    float slope = -1.0;
    float omega = 1.0;
    bool relax = uOverRelax > 1.0;
    int steps = 0;
    bool hit = false;
    vec2 line = hitEpsilonLine();
    for (int i = 0; i < uMaxSteps; i++) {
        steps = i + 1;
        float raw = map(r.origin + r.dir * (t + d));
        if (i == 0) fsign = raw < 0.0 ? -1.0 : 1.0;
        float there = fsign * raw;
        if (omega > 1.0 && d > here + abs(there)) {
            omega = 1.0;
            slope = -1.0;
            if (uRelaxation == RENDER_RELAXATION_FIXED) relax = false;
            d = here;
            continue;
        }
        if (i > 0) slope = mix(slope, (there - here) / max(d, 1e-9), 0.3);
        t += d;
        here = there;
        // The far limit first: a step that crosses it and lands on a surface beyond it is no
        // hit (clip_end cuts there), nor is a jump far past it (a ray hook that found nothing
        // ahead steps 1e20, where the relative epsilon would accept any distance).
        if (t > r.tMax) break;
        if (abs(here) < hitEpsilon(t)) {
            hit = true;
            break;
        }
        // Past every box that holds the scene and leaving them all: the sky, at once.
        if (clearance(r.origin, r.dir, t, r.tMax, line) >= 0.0) break;
        if (relax) omega = uRelaxation == RENDER_RELAXATION_FIXED ? uOverRelax : clamp(2.0 / (1.0 - slope), 1.0, uOverRelax);
        d = here * omega;
    }
#ifdef SDF_RAY_HOOKS
    sdfRayEnd();
#endif
#ifdef SDF_RAY_LOOKUPS
    // The hooks' own search costs lookups that are not march steps: count them as steps.
    steps += sdfRayLookups;
#endif
    if (hit) {
        t = refineHit(r, t, here, fsign);
        hit = t <= r.tMax;
    }
    return vec3(t, float(steps), hit ? 1.0 : 0.0);
}

// Tetrahedral central differences (Quilez): four samples at the corners of a tetrahedron, no
// bias toward an axis. Written as a loop the compiler cannot unroll (its start is a uniform
// that is always 0) so the scene's code is inlined once here, not four times.
// On a crease of the field (a surface met from both sides, |d|: an onion of thickness 0, or
// copies meeting at a cell boundary) the four samples can be equal and the gradient zero:
// normalize() would give NaN, which spreads into the colour. Wider samples are tried, then up.
vec3 sceneNormal(vec3 p, float h) {
    for (int k = min(uMaxSteps, 0); k < 3; k++) {
        vec3 n = vec3(0.0);
        for (int i = min(uMaxSteps, 0); i < 4; i++) {
            vec3 e = 0.5773 * (2.0 * vec3(float(((i + 3) >> 1) & 1), float((i >> 1) & 1), float(i & 1)) - 1.0);
            n += e * map(p + e * h);
        }
        float len2 = dot(n, n);
        if (len2 > 1e-30 && !isinf(len2)) return n * inversesqrt(len2);
        h *= 8.0;
    }
    return vec3(0.0, 0.0, 1.0);
}

// Ambient occlusion: sample the field along the normal; where dist(P + t n) < t something is in
// the way, occluding in proportion to t - dist. Samples nearer the surface weigh more; the
// sum is normalised by its largest possible value so ao_strength 1 can reach black.
float ambientOcclusion(vec3 p, vec3 n) {
    float occlusion = 0.0;
    float most = 0.0;
    float weight = 1.0;
    for (int i = 1; i <= uAoSamples; i++) {
        float t = uAoStep * float(i);
        occlusion += weight * max(t - map(p + n * t), 0.0);
        most += weight * t;
        weight *= 0.6;
    }
    return clamp(1.0 - uAoStrength * occlusion / most, 0.0, 1.0);
}

// Shadow feeler toward the sun. Hard: blocked or not. Soft: the penumbra estimate
// min(k d / t) of the closest miss (Quilez), d the distance h at the sample. Quilez's
// refinement looks between two samples: the spheres of the previous sample (radius
// `previous`) and this one meet on a circle y = h^2 / (2 previous) before this sample, and
// the surface can come as close as that circle's radius. It holds for a step equal to the
// previous distance; the steps here are capped (dense samples) and floored (grazing rays),
// and where they were the circle is not that one, nor is there one where the spheres do not
// meet (h more than twice `previous`: a field that is not an exact distance, as a mesh grid
// near its surface): there the sample's own h is the estimate.
// (Taking the refinement after a capped step made the lower bound outside a mesh grid, a box,
// look like an occluder: black speckles on the lit top of the bust demo's head.)
float shadow(vec3 p, vec3 l, float tStart) {
    float res = 1.0;
    float t = tStart;
    float previous = -1.0;   // the step before was not the previous distance (or no sample yet)
    int steps = min(uMaxSteps, 256);
    // clearance() below must see no sample ahead come within half the epsilon (a hit), and,
    // for the soft penumbra, none within the longest step either: a sample that near the
    // scene steps by its own distance, and the refinement after it can estimate a nearer
    // miss than either distance shows, which no box can bound.
    vec2 line = 0.5 * hitEpsilonLine();
    if (uShadows == RENDER_SHADOWS_SOFT) line.x = max(line.x, uShadowMaxStep);
    for (int i = 0; i < steps; i++) {
        float h = map(p + l * t);
        if (h < hitEpsilon(t) * 0.5) return 0.0;
        if (uShadows == RENDER_SHADOWS_SOFT) {
            float y = 0.0;
            float d = h;
            if (previous > 0.0 && abs(previous - h) < previous) {  // the spheres meet
                y = h * h / (2.0 * previous);
                d = sqrt(max(h * h - y * y, 0.0));
            }
            res = min(res, uShadowSoftness * d / max(t - y, 1e-6));
        }
        // Once the feeler leaves the boxes that hold the scene nothing later can block it,
        // nor darken the penumbra below k times the least ratio clearance() gives: most
        // feelers end here, just above the roofs, instead of running their capped steps on
        // (the same shadow: every later sample would have given a larger ratio). No later
        // sample lies past the far limit, nor past the capped steps left.
        float tEnd = min(uMaxDistance, t + float(steps - i) * uShadowMaxStep);
        float clear = clearance(p, l, t, tEnd, line);
        if (clear >= 0.0 && (uShadows != RENDER_SHADOWS_SOFT || uShadowSoftness * clear >= res)) break;
        // The penumbra is the closest miss along the ray, found only where the ray samples:
        // capping the step keeps the samples dense enough that the minimum does not band;
        // the floor keeps grazing rays from spending every step in one place.
        float step = clamp(h, 0.002 * (1.0 + t), uShadowMaxStep);
        previous = step == h ? h : -1.0;
        // Far from everything the steps are capped, and the samples they take next, at
        // t + j step, each read at least h - j step where the scene's distance is 1-Lipschitz
        // (below uLipschitzBelow; a repetition's may jump above it). While that stays above a
        // step (so their steps stay capped, none hits, none refines) and their penumbra ratio
        // no lower than res, they cannot change the result: they are passed over, and counted
        // as the steps they are.
        float reach = min(h, uLipschitzBelow);
        if (step == uShadowMaxStep && reach > 2.0 * step) {
            float skip = floor(reach / step) - 1.0;
            if (uShadows == RENDER_SHADOWS_SOFT)
                skip = min(skip, floor((uShadowSoftness * reach - res * t) / (step * (uShadowSoftness + res))));
            skip = min(skip, float(steps - 1 - i));
            if (skip >= 1.0) {
                t += skip * step;
                i += int(skip);
            }
        }
        t += step;
        if (t > uMaxDistance) break;
    }
    return clamp(res, 0.0, 1.0);
}

// Blue (few steps) through cyan, green and yellow to red (the ray ran out of steps).
vec3 heat(float x) {
    x = clamp(x, 0.0, 1.0);
    return clamp(vec3(4.0 * x - 2.0, 2.0 - abs(4.0 * x - 2.0), 2.0 - 4.0 * x), 0.0, 1.0);
}

struct Sample {
    vec3 color;
    vec3 normal;
    float depth;
    float steps;
    float t;
    float hit;
    float ao;
};

Sample shade(vec2 pixel) {
    Ray r = cameraRay(pixel);
    vec3 m = march(r);
    float eps = hitEpsilon(m.x);
    rayEpsilonOrigin = 0.0;  // shadow and AO rays start at the surface
    Sample s;
    s.steps = m.y;
    s.t = m.x;
    s.hit = m.z;
    s.normal = vec3(0.0);
    s.depth = 1e10;
    s.ao = 1.0;
    s.color = uBackground;
    if (m.z > 0.5) {
        vec3 p = r.origin + r.dir * m.x;
        vec3 n = sceneNormal(p, max(eps, 1e-4));
        s.normal = n;
        s.depth = viewDepth(p);
        s.ao = uAo != 0 ? ambientOcclusion(p, n) : 1.0;
        vec3 albedo = mapMaterial(p).yzw;
        float sun = max(dot(n, uSunDirection), 0.0);
        if (sun > 0.0 && uShadows != RENDER_SHADOWS_OFF) sun *= shadow(p + n * eps * 4.0, uSunDirection, 10.0 * eps);
        vec3 sky = uSkyColor * (0.6 + 0.4 * n.z) * s.ao;
        s.color = albedo * (uSunColor * sun + sky);
    }
    if (uDebugView == RENDER_VIEW_STEPS) s.color = heat(s.steps / float(uMaxSteps));
    else if (uDebugView == RENDER_VIEW_DEPTH) s.color = vec3(m.z > 0.5 ? clamp(1.0 - s.depth / uDepthRange, 0.0, 1.0) : 0.0);
    else if (uDebugView == RENDER_VIEW_NORMAL) s.color = m.z > 0.5 ? s.normal * 0.5 + 0.5 : vec3(0.0);
    else if (uDebugView == RENDER_VIEW_AO) s.color = vec3(m.z > 0.5 ? s.ao : 0.0);
    return s;
}

// Sample k of n inside the pixel: the centre first, then the R2 low-discrepancy sequence.
vec2 sampleOffset(int k) {
    if (k == 0) return vec2(0.5);
    return fract(vec2(0.5) + float(k) * vec2(0.7548776662466927, 0.5698402909980532));
}

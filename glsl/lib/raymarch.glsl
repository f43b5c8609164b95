// The sphere tracer and its shading: the fragment shader every view renders with.
// The generated scene code (map, mapMaterial) is inserted before this file; the renderer
// prepends the #version line. Camera rays come from the inverse view-projection matrix, so
// Blender cameras (perspective, orthographic, shift), the viewport and tiles all share one path.

uniform mat4 uInvViewProj;     // clip space -> world
uniform mat4 uView;            // world -> camera (planar depth)
uniform vec2 uResolution;      // the whole image, in pixels
uniform vec2 uTileOffset;      // this tile's lower-left pixel within the image
uniform int uMaxSteps;
uniform float uMaxDistance;
uniform float uEpsilon;
uniform int uEpsilonRelative;
uniform float uNear;
uniform float uOverRelax;      // omega of Keinert et al. 2014; 1.0 is the seed's plain loop
uniform int uAo;
uniform int uAoSamples;
uniform float uAoStep;
uniform float uAoStrength;
uniform int uShadows;          // 0 off, 1 hard, 2 soft
uniform float uShadowSoftness;
uniform int uSamples;
uniform int uDebugView;        // 0 beauty, 1 steps, 2 depth, 3 normal, 4 ao
uniform vec3 uBackground;
uniform vec3 uSunDirection;    // toward the sun, normalised
uniform vec3 uSunColor;        // colour times strength
uniform vec3 uSkyColor;        // colour times strength
uniform float uDepthRange;     // depth view: the depth shown black

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormalDepth;  // world normal, planar depth (1e10 on a miss)
layout(location = 2) out vec4 outStats;        // steps, ray distance, hit, ambient occlusion

struct Ray {
    vec3 origin;
    vec3 dir;
    float tMax;
};

Ray cameraRay(vec2 pixel) {
    vec2 ndc = pixel / uResolution * 2.0 - 1.0;
    vec4 nearH = uInvViewProj * vec4(ndc, -1.0, 1.0);
    vec4 farH = uInvViewProj * vec4(ndc, 1.0, 1.0);
    vec3 nearP = nearH.xyz / nearH.w;
    vec3 farP = farH.xyz / farH.w;
    Ray r;
    r.dir = normalize(farP - nearP);
    r.origin = nearP + r.dir * uNear;
    r.tMax = min(length(farP - nearP) - uNear, uMaxDistance);
    return r;
}

float hitEpsilon(float t) {
    return uEpsilonRelative != 0 ? uEpsilon * max(t, 1e-3) : uEpsilon;
}

// The seed's loop, over-relaxed as in Keinert et al. 2014 "Enhanced Sphere Tracing": each
// step is omega times the distance; when the unbounding spheres of two steps no longer
// overlap the step overshot, so it is taken back and the ray goes on with omega = 1.
// Returns (t, steps, hit).
vec3 march(Ray r) {
#ifdef SDF_RAY_HOOKS
    // Shapes that search a ray themselves (heightfields) do it once here; map() then steps
    // straight to what they found unless something else is nearer (glsl/codegen.py).
    sdfRayBegin(r.origin, r.dir, r.tMax);
#endif
    float omega = uOverRelax;
    float t = 0.0;
    float stepLength = 0.0;
    float previousRadius = 0.0;
    float fsign = map(r.origin) < 0.0 ? -1.0 : 1.0;
    int steps = 0;
    bool hit = false;
    for (int i = 0; i < uMaxSteps; i++) {
        steps = i + 1;
        float signedRadius = fsign * map(r.origin + r.dir * t);
        float radius = abs(signedRadius);
        bool overshot = omega > 1.0 && (radius + previousRadius) < stepLength;
        if (overshot) {
            stepLength -= omega * stepLength;
            omega = 1.0;
        } else {
            stepLength = signedRadius * omega;
            if (radius < hitEpsilon(t)) {
                hit = true;
                break;
            }
        }
        previousRadius = radius;
        t += stepLength;
        if (t > r.tMax) break;
    }
#ifdef SDF_RAY_HOOKS
    sdfRayEnd();
#endif
    return vec3(t, float(steps), hit ? 1.0 : 0.0);
}

// Tetrahedral central differences: four map() calls, no bias toward an axis.
vec3 sceneNormal(vec3 p, float h) {
    const vec2 k = vec2(1.0, -1.0);
    return normalize(k.xyy * map(p + k.xyy * h) + k.yyx * map(p + k.yyx * h) +
                     k.yxy * map(p + k.yxy * h) + k.xxx * map(p + k.xxx * h));
}

// The seed's AO: sample the field along the normal; where dist(P + t n) < t something is in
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
// min(k h / t) of the closest miss (Quilez), refined with the previous step's distance.
float shadow(vec3 p, vec3 l, float tStart) {
    float res = 1.0;
    float t = tStart;
    float previous = 1e20;
    int steps = min(uMaxSteps, 256);
    for (int i = 0; i < steps; i++) {
        float h = map(p + l * t);
        if (h < hitEpsilon(t) * 0.5) return 0.0;
        if (uShadows == 2) {
            float y = h * h / (2.0 * previous);
            float d = sqrt(max(h * h - y * y, 0.0));
            res = min(res, uShadowSoftness * d / max(t - y, 1e-6));
            previous = h;
        }
        t += h;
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
        float eps = hitEpsilon(m.x);
        vec3 n = sceneNormal(p, max(eps, 1e-4));
        s.normal = n;
        s.depth = -(uView * vec4(p, 1.0)).z;
        s.ao = uAo != 0 ? ambientOcclusion(p, n) : 1.0;
        vec3 albedo = mapMaterial(p).yzw;
        float sun = max(dot(n, uSunDirection), 0.0);
        if (sun > 0.0 && uShadows != 0) sun *= shadow(p + n * eps * 4.0, uSunDirection, 10.0 * eps);
        vec3 sky = uSkyColor * (0.6 + 0.4 * n.z) * s.ao;
        s.color = albedo * (uSunColor * sun + sky);
    }
    if (uDebugView == 1) s.color = heat(s.steps / float(uMaxSteps));
    else if (uDebugView == 2) s.color = vec3(m.z > 0.5 ? clamp(1.0 - s.depth / uDepthRange, 0.0, 1.0) : 0.0);
    else if (uDebugView == 3) s.color = m.z > 0.5 ? s.normal * 0.5 + 0.5 : vec3(0.0);
    else if (uDebugView == 4) s.color = vec3(m.z > 0.5 ? s.ao : 0.0);
    return s;
}

// Sample k of n inside the pixel: the centre first, then the R2 low-discrepancy sequence.
vec2 sampleOffset(int k) {
    if (k == 0) return vec2(0.5);
    return fract(vec2(0.5) + float(k) * vec2(0.7548776662466927, 0.5698402909980532));
}

void main() {
    vec2 base = floor(gl_FragCoord.xy) + uTileOffset;
    Sample first = shade(base + sampleOffset(0));
    vec3 color = first.color;
    for (int k = 1; k < uSamples; k++) color += shade(base + sampleOffset(k)).color;
    outColor = vec4(color / float(max(uSamples, 1)), 1.0);
    // Depth, normal and statistics are those of the pixel centre: averaging them across an
    // edge would describe no surface at all.
    outNormalDepth = vec4(first.normal, first.depth);
    outStats = vec4(first.steps, first.t, first.hit, first.ao);
}

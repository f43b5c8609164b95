// What a projection matrix cannot hold, as Cycles does it (intern/cycles/kernel/camera/*.h):
// the thin lens of depth of field and the panoramic projections. The renderer's entry point
// (main_renderer.glsl) builds its rays from these; glsl/render/camera.py's Panorama and Aperture give
// the parameters. Directions are in Blender's camera space (x right, y up, looking down -Z);
// Cycles' panoramas look down +X with +Z up, which blender_camera_matrix turns into this.

const float CAM_PI = 3.141592653589793;

// Cycles' sample_uniform_disk: Shirley and Chiu's concentric map of the unit square onto the
// unit disk (area-preserving, so uniform samples stay uniform).
vec2 concentricDisk(vec2 u) {
    vec2 a = 2.0 * u - 1.0;
    if (a.x == 0.0 && a.y == 0.0) return vec2(0.0);
    float r;
    float phi;
    if (a.x * a.x > a.y * a.y) {
        r = a.x;
        phi = 0.25 * CAM_PI * (a.y / a.x);
    } else {
        r = a.y;
        phi = 0.5 * CAM_PI - 0.25 * CAM_PI * (a.x / a.y);
    }
    return r * vec2(cos(phi), sin(phi));
}

// Cycles' regular_polygon_sample: a corner's triangle chosen by u.x, a uniform point in it,
// the polygon (corners on the unit circle, the first at `rotation`) turned into place.
vec2 regularPolygon(float corners, float rotation, vec2 u) {
    float corner = floor(u.x * corners);
    float s = sqrt(u.x * corners - corner);
    float t = u.y * s;
    s = 1.0 - s;
    float angle = CAM_PI / corners;
    vec2 p = vec2((s + t) * cos(angle), (s - t) * sin(angle));
    float rot = rotation + corner * 2.0 * CAM_PI / corners;
    float c = cos(rot);
    float sn = sin(rot);
    return vec2(c * p.x - sn * p.y, sn * p.x + c * p.y);
}

// Cycles' camera_sample_aperture, scaled to the lens: a point on the aperture in metres.
// dof = (radius, focus distance, blades (< 3: round), rotation); invRatio squeezes x.
vec2 apertureSample(vec2 u, vec4 dof, float invRatio) {
    vec2 b = dof.z < 3.0 ? concentricDisk(u) : regularPolygon(dof.z, dof.w, u);
    b.x *= invRatio;
    return b * dof.x;
}

// The direction through image position uv (0..1 across the image, plus the camera's shift) of
// a panoramic camera, or vec3(0) where the projection shows nothing (outside a fisheye's
// circle). kind: CAMERA_PANORAMA_TYPE_*; params as glsl/render/camera.py's Panorama.
vec3 panoramaDirection(int kind, vec4 params, vec2 uv) {
    if (kind == CAMERA_PANORAMA_TYPE_EQUIRECTANGULAR) {
        float phi = params.x * uv.x + params.y;
        float theta = params.z * uv.y + params.w;
        // Cycles' (sin t cos p, sin t sin p, cos t) looking down +X, in Blender's camera axes
        return vec3(-sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi));
    }
    vec2 q;
    float theta;
    if (kind == CAMERA_PANORAMA_TYPE_FISHEYE_EQUIDISTANT) {
        q = (uv - 0.5) * 2.0;
        if (length(q) > 1.0) return vec3(0.0);
        theta = length(q) * params.x * 0.5;
    } else {
        q = (uv - 0.5) * params.zw;
        if (length(q) > 2.0 * params.x * sin(params.y * 0.25)) return vec3(0.0);
        theta = 2.0 * asin(length(q) / (2.0 * params.x));
    }
    // Cycles' fisheye_to_direction: the angle theta off the axis, toward q on the image
    float r = length(q);
    vec2 side = r > 0.0 ? q / r : vec2(0.0);
    return vec3(side * sin(theta), -cos(theta));
}

// Radical inverse of k in base b (van der Corput), for the Halton lens samples.
float radicalInverse(int k, int b) {
    float inv = 1.0 / float(b);
    float f = inv;
    float v = 0.0;
    for (int i = 0; i < 12 && k > 0; i++) {
        v += f * float(k - (k / b) * b);
        k /= b;
        f *= inv;
    }
    return v;
}

// A hash of the pixel to [0, 1)^2 (Jarzynski and Olano's PCG 2D), so that each pixel's lens
// samples are the same low-discrepancy set shifted by its own offset (Cranley-Patterson
// rotation): neighbouring pixels do not repeat one pattern, and the blur's noise is noise.
vec2 pixelHash(vec2 pixel) {
    uvec2 v = uvec2(ivec2(pixel) + 65536);
    v = v * 1664525u + 1013904223u;
    v.x += v.y * 1664525u;
    v.y += v.x * 1664525u;
    v = v ^ (v >> 16u);
    v.x += v.y * 1664525u;
    v.y += v.x * 1664525u;
    v = v ^ (v >> 16u);
    return vec2(v & 0xffffffu) / 16777216.0;
}

// The lens position of sample k in a pixel, in [0, 1)^2: Halton (2, 3), which the pixel
// positions' R2 sequence (raymarch.glsl) does not correlate with, rotated per pixel.
vec2 lensSample(int k, vec2 pixel) {
    return fract(vec2(radicalInverse(k, 2), radicalInverse(k, 3)) + pixelHash(pixel));
}

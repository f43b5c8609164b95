// The renderer's entry point: camera rays from the inverse projection matrix, so Blender
// cameras (perspective, orthographic, shift), the viewport and tiles all share one path; three
// outputs (colour, normal and depth, statistics) that the renderer reads back.
// Comes after raymarch.glsl, whose prototypes cameraRay() and viewDepth() it defines.

uniform mat4 uInvProj;         // clip space -> camera
uniform mat4 uCamToWorld;      // camera -> world (orthonormal)
uniform mat4 uView;            // world -> camera (planar depth)
uniform int uOrtho;            // 1: orthographic projection (parallel rays along -Z)
uniform vec2 uClip;            // clip start and end: planar distances along the view axis
uniform vec2 uResolution;      // the whole image, in pixels
uniform vec2 uTileOffset;      // this tile's lower-left pixel within the image

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormalDepth;  // world normal, planar depth (1e10 on a miss)
layout(location = 2) out vec4 outStats;        // steps, ray distance, hit, ambient occlusion

// The ray starts on the near plane and ends on the far one, both planes perpendicular to the
// view axis as Cycles clips (tmax = clip length / cos of the ray's angle to the axis). Built in
// camera space from the near point alone: the far point of a whole inverse view-projection
// loses its precision in float when clip_end / clip_start is large (0.01 to 1000 missed a
// wall a metre inside the far plane).
Ray cameraRay(vec2 pixel) {
    vec2 ndc = pixel / uResolution * 2.0 - 1.0;
    vec4 nearH = uInvProj * vec4(ndc, -1.0, 1.0);
    vec3 nearC = nearH.xyz / nearH.w;
    vec3 dirC = uOrtho != 0 ? vec3(0.0, 0.0, -1.0) : normalize(nearC);
    Ray r;
    r.dir = normalize(mat3(uCamToWorld) * dirC);
    r.origin = (uCamToWorld * vec4(nearC, 1.0)).xyz + r.dir * uNear;
    r.tMax = min((uClip.y - uClip.x) / -dirC.z - uNear, uMaxDistance);
    return r;
}

float viewDepth(vec3 p) {
    return -(uView * vec4(p, 1.0)).z;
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

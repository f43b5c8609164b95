// The renderer's entry point: camera rays from the inverse view-projection matrix, so Blender
// cameras (perspective, orthographic, shift), the viewport and tiles all share one path; three
// outputs (colour, normal and depth, statistics) that the renderer reads back.
// Comes after raymarch.glsl, whose prototypes cameraRay() and viewDepth() it defines.

uniform mat4 uInvViewProj;     // clip space -> world
uniform mat4 uView;            // world -> camera (planar depth)
uniform vec2 uResolution;      // the whole image, in pixels
uniform vec2 uTileOffset;      // this tile's lower-left pixel within the image
// Progressive frames (glsl/render/progressive.py) draw a lattice of every uPixelStride-th pixel
// (in x and in y) into a compact tile, and anti-aliasing samples one at a time: uFirstSample is
// the first sample's index, and with uAccumWeight < 1 the colour becomes the running mean
// mix(previous mean, this sample, uAccumWeight), the previous mean read from uAccum. A whole
// image at once is stride 1, first sample 0, weight 1.
uniform vec2 uPixelStride;
uniform int uFirstSample;
uniform float uAccumWeight;
uniform sampler2D uAccum;

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormalDepth;  // world normal, planar depth (1e10 on a miss)
layout(location = 2) out vec4 outStats;        // steps, ray distance, hit, ambient occlusion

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

float viewDepth(vec3 p) {
    return -(uView * vec4(p, 1.0)).z;
}

void main() {
    vec2 base = floor(gl_FragCoord.xy) * uPixelStride + uTileOffset;
    Sample first = shade(base + sampleOffset(uFirstSample));
    vec3 color = first.color;
    for (int k = 1; k < uSamples; k++) color += shade(base + sampleOffset(uFirstSample + k)).color;
    color /= float(max(uSamples, 1));
    if (uAccumWeight < 1.0) color = mix(texelFetch(uAccum, ivec2(base), 0).rgb, color, uAccumWeight);
    outColor = vec4(color, 1.0);
    // Depth, normal and statistics are those of the pixel centre: averaging them across an
    // edge would describe no surface at all.
    outNormalDepth = vec4(first.normal, first.depth);
    outStats = vec4(first.steps, first.t, first.hit, first.ao);
}

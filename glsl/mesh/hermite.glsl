// Bake pass for dual contouring: hermite data at each crossed grid edge, the root of map() along
// the edge and map()'s unit gradient there. The generated scene code (map) is inserted before
// this file. Edges come in an RGBA float texture, one per texel: the world position of the
// edge's first end and its axis (0, 1, 2); out goes (t, normal), t the root as a fraction of
// the edge.

uniform sampler2D uEdges;
uniform vec3 uGridStep;   // voxel size per axis: the edge's length along its axis
uniform float uGradStep;  // central-difference step of the gradient, a small fraction of a voxel

layout(location = 0) out vec4 outHermite;

void main() {
    vec4 e = texelFetch(uEdges, ivec2(gl_FragCoord.xy), 0);
    int axis = int(e.w + 0.5);
    vec3 dir = vec3(equal(ivec3(axis), ivec3(0, 1, 2))) * uGridStep;
    vec3 a = e.xyz;
    float fa = map(a);
    float fb = map(a + dir);
    // False position with the Illinois change (halve the value kept at the end that stays),
    // which converges in one or two steps where map() is linear along the edge (a flat face of
    // an exact distance) and superlinearly elsewhere, and always keeps the root bracketed.
    float t0 = 0.0, t1 = 1.0;
    float t = (fa != fb) ? fa / (fa - fb) : 0.5;
    if ((fa < 0.0) != (fb < 0.0)) {
        int side = 0;
        for (int n = 0; n < 24; n++) {
            t = clamp(t0 + (t1 - t0) * fa / (fa - fb), t0, t1);
            float ft = map(a + t * dir);
            if (abs(ft) < 1e-6 * uGridStep[axis] || t1 - t0 < 1e-6) break;
            if ((ft < 0.0) == (fa < 0.0)) {
                t0 = t; fa = ft;
                if (side == -1) fb *= 0.5;
                side = -1;
            } else {
                t1 = t; fb = ft;
                if (side == 1) fa *= 0.5;
                side = 1;
            }
        }
    }
    t = clamp(t, 0.0, 1.0);
    vec3 p = a + t * dir;
    float h = uGradStep;
    vec3 n = vec3(map(p + vec3(h, 0.0, 0.0)) - map(p - vec3(h, 0.0, 0.0)),
                  map(p + vec3(0.0, h, 0.0)) - map(p - vec3(0.0, h, 0.0)),
                  map(p + vec3(0.0, 0.0, h)) - map(p - vec3(0.0, 0.0, h)));
    float len = length(n);
    outHermite = vec4(t, len > 0.0 ? n / len : vec3(0.0));
}

// A standalone heightfield path for tests and the benchmark (bench/heightfield_methods.py): each
// fragment reads one ray and runs the scene's ray hooks, which search the ray with the
// heightfield's method exactly as march() does, and writes what they found. Prepended:
// #version, SDF_COUNT_FETCHES and SDF_TRACE_SPHERE, `int sdfFetches`, the generated scene.

uniform sampler2D uRayOrigins;
uniform sampler2D uRayDirections;
uniform float uTMax;
layout(location = 0) out vec4 outTrace;  // t (-1: missed), height lookups, 0, 1

void main() {
    ivec2 ij = ivec2(gl_FragCoord.xy);
    vec3 ro = texelFetch(uRayOrigins, ij, 0).xyz;
    vec3 rd = texelFetch(uRayDirections, ij, 0).xyz;
    sdfFetches = 0;
    sdfRayBegin(ro, rd, uTMax);
    sdfRayEnd();
    outTrace = vec4(sdfRayHit0 < 1e19 ? sdfRayHit0 : -1.0, float(sdfFetches), 0.0, 1.0);
}

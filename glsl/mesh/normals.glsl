// Bake pass 3: smooth vertex normals, the scene's gradient at each mesh vertex. The generated
// scene code (map) is inserted before this file. Points come in an RGB float texture, one per
// texel; normals go out the same way.

uniform sampler2D uPoints;
uniform float uNormalStep;  // finite-difference step: a fraction of a voxel

layout(location = 0) out vec4 outNormal;

void main() {
    vec3 p = texelFetch(uPoints, ivec2(gl_FragCoord.xy), 0).xyz;
    // Four evaluations on a tetrahedron (Quilez) instead of six central differences.
    const vec2 k = vec2(1.0, -1.0);
    float h = uNormalStep;
    vec3 n = k.xyy * map(p + k.xyy * h) + k.yyx * map(p + k.yyx * h)
           + k.yxy * map(p + k.yxy * h) + k.xxx * map(p + k.xxx * h);
    float len = length(n);
    outNormal = vec4(len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0), 1.0);
}

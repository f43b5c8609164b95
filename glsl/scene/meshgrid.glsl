// Mesh grids (sdf_nodes/nodes/meshgrid.py and sdf_nodes/mesh_grid.py are the Python twins;
// docs/mesh-object.md the design). Signed distances of a mesh on a lattice in an R32F 3D
// texture, grid point (0, 0, 0) at lo, spacing 1/lo.w along every axis:
//   lo = (lo.xyz, 1 / voxel size)   hi = (hi.xyz, smallest value on the grid's boundary)
// both taken from the grid's content (glsl/meshfield/textures.py sets them).

// Trilinear value at grid coordinates c, clamped to the grid: eight texelFetch and the
// arithmetic of MeshGrid.sample, so the CPU oracle and the GPU agree (hardware filtering
// quantises its weights).
float mgValue(sampler3D grid, vec3 c) {
    ivec3 n = textureSize(grid, 0);
    c = clamp(c, vec3(0.0), vec3(n - 1));
    ivec3 i = clamp(ivec3(floor(c)), ivec3(0), max(n - 2, ivec3(0)));
    vec3 f = c - vec3(i);
    float c000 = texelFetch(grid, i, 0).r;
    float c100 = texelFetch(grid, i + ivec3(1, 0, 0), 0).r;
    float c010 = texelFetch(grid, i + ivec3(0, 1, 0), 0).r;
    float c110 = texelFetch(grid, i + ivec3(1, 1, 0), 0).r;
    float c001 = texelFetch(grid, i + ivec3(0, 0, 1), 0).r;
    float c101 = texelFetch(grid, i + ivec3(1, 0, 1), 0).r;
    float c011 = texelFetch(grid, i + ivec3(0, 1, 1), 0).r;
    float c111 = texelFetch(grid, i + ivec3(1, 1, 1), 0).r;
    float x00 = c000 + (c100 - c000) * f.x;
    float x10 = c010 + (c110 - c010) * f.x;
    float x01 = c001 + (c101 - c001) * f.x;
    float x11 = c011 + (c111 - c011) * f.x;
    float y0 = x00 + (x10 - x00) * f.y;
    float y1 = x01 + (x11 - x01) * f.y;
    return y0 + (y1 - y0) * f.z;
}

// The node's distance at q (local space): the value inside the box; outside, the larger of
// two lower bounds, the box's distance plus the boundary's smallest value, and the value at
// the nearest box point less the box's distance (1-Lipschitz).
float fMeshGrid(vec3 q, sampler3D grid, vec4 lo, vec4 hi) {
    vec3 c = clamp(q, lo.xyz, hi.xyz);
    float b = length(q - c);
    float v = mgValue(grid, (c - lo.xyz) * lo.w);
    return b > 0.0 ? max(b + hi.w, v - b) : v;
}

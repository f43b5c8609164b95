// Bake pass 2: the marching-cubes key of every cell of a slab, from the samples of pass 1.
// Python twin: glsl/mesh/marching_cubes.py classify(), whose conventions this follows: corner c at
// (c & 1, c >> 1 & 1, c >> 2 & 1), inside when its value < 0; face f = 2 * axis + side.
// Output: an RG8 texture, R = case (0 for cells the surface misses, so that the extractor can
// skip runs of empty cells with a byte search), G = the ambiguous faces whose inside corners
// are joined (asymptotic decider).

uniform sampler2D uSamples;
uniform ivec3 uGridCells;

layout(location = 0) out vec2 outCell;

float sampleAt(ivec3 g) {
    return texelFetch(uSamples, ivec2(g.x, g.z * (uGridCells.y + 1) + g.y), 0).x;
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    ivec3 cell = ivec3(pixel.x, pixel.y % uGridCells.y, pixel.y / uGridCells.y);
    float v[8];
    int cubeCase = 0;
    for (int c = 0; c < 8; c++) {
        v[c] = sampleAt(cell + ivec3(c & 1, (c >> 1) & 1, c >> 2));
        if (v[c] < 0.0) cubeCase |= 1 << c;
    }
    if (cubeCase == 0 || cubeCase == 255) {
        outCell = vec2(0.0);
        return;
    }
    int faces = 0;
    for (int f = 0; f < 6; f++) {
        int axis = f >> 1;
        int u = (axis + 1) % 3;
        int w = (axis + 2) % 3;
        int c00 = (f & 1) << axis;
        int c10 = c00 | (1 << u);
        int c11 = c10 | (1 << w);
        int c01 = c00 | (1 << w);
        bool in00 = v[c00] < 0.0;
        bool in10 = v[c10] < 0.0;
        if (in00 == (v[c11] < 0.0) && in10 == (v[c01] < 0.0) && in00 != in10) {
            // Products only, compared: no sum a compiler could fuse into an FMA, so the two
            // cells that share this face reach the same decision bit for bit.
            float diag0 = v[c00] * v[c11];
            float diag1 = v[c10] * v[c01];
            float inside = in00 ? diag0 : diag1;
            float outside = in00 ? diag1 : diag0;
            if (inside > outside) faces |= 1 << f;
        }
    }
    outCell = vec2(float(cubeCase), float(faces)) / 255.0;
}

// Bake pass 1: the scene's distance at the points of a regular grid, one slab of z layers per
// draw. The generated scene code (map) is inserted before this file and the #version line
// before that. The target is a one-channel float texture (grid x across, then y rows of layer 0,
// y rows of layer 1, ... up the texture), read back as it is.

uniform vec3 uGridOrigin;   // world position of grid point (0, 0, 0)
uniform vec3 uGridStep;     // voxel size per axis
uniform ivec3 uGridCells;   // cells per axis; points run 0..cells
uniform int uLayer0;        // grid z of the slab's first layer
uniform float uForced;      // what a boundary point that is not outside reads as

layout(location = 0) out float outDistance;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    int rows = uGridCells.y + 1;
    ivec3 g = ivec3(pixel.x, pixel.y % rows, uLayer0 + pixel.y / rows);
    float d = map(uGridOrigin + vec3(g) * uGridStep);
    // The outermost layer of points is always outside, so the surface closes where the box cuts
    // the shape. A tiny positive value, not the distance: the cap then sits at the box face, and
    // the extractor knows these crossings by the exact value. `!(d > 0.0)` also catches NaN.
    bool boundary = any(equal(g, ivec3(0))) || any(equal(g, uGridCells));
    if (boundary && !(d > 0.0)) d = uForced;
    outDistance = d;
}

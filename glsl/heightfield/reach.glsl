// The reach map for the heightfield's distance bound (hfBound in heightfield.glsl): per grid
// point and level k = 1..4, the distance in grid spacings, capped at uCap, to the nearest
// corner of a cell steeper than 2^-k of the steepest. Two passes, chosen by a #define that
// glsl/heightfield/textures.py puts after the #version line. HeightGrid.corner_steepness and
// HeightGrid.reach in sdf_nodes/height_grid.py compute the same on the CPU.

#ifdef HF_CORNERS
// Per grid point, the steepest of the cells around it, as a fraction of the steepest.
uniform sampler2D uHeights;
uniform float uRho;        // dx / dy
uniform float uInvNorm;    // 1 / sqrt(sx^2 + (rho sy)^2), sx, sy the largest edge differences
out vec4 outCorner;

float value(ivec2 i) {
    return texelFetch(uHeights, i, 0).r;
}

float cellSteepness(ivec2 c, ivec2 n) {
    ivec2 c1 = min(c + 1, n - 1);
    float a = value(c);
    float b = value(ivec2(c1.x, c.y));
    float d = value(ivec2(c.x, c1.y));
    float e = value(c1);
    float ax = n.x > 1 ? max(abs(b - a), abs(e - d)) : 0.0;
    float ay = max(abs(d - a), abs(e - b));
    return sqrt(ax * ax + uRho * uRho * ay * ay) * uInvNorm;
}

void main() {
    ivec2 n = textureSize(uHeights, 0);
    ivec2 cells = max(n - 1, ivec2(1));
    ivec2 t = ivec2(gl_FragCoord.xy);
    float steepest = 0.0;
    for (int y = t.y - 1; y <= t.y; y++) {
        for (int x = t.x - 1; x <= t.x; x++) {
            if (x >= 0 && y >= 0 && x < cells.x && y < cells.y) steepest = max(steepest, cellSteepness(ivec2(x, y), n));
        }
    }
    outCorner = vec4(steepest, 0.0, 0.0, 1.0);
}
#endif

#ifdef HF_REACH
// Exact within the cap: the window holds every point nearer than the cap.
uniform sampler2D uCorners;
uniform int uCap;
out vec4 outReach;

void main() {
    ivec2 n = textureSize(uCorners, 0);
    ivec2 t = ivec2(gl_FragCoord.xy);
    float cap2 = float(uCap * uCap);
    vec4 best = vec4(cap2);
    for (int y = max(t.y - uCap, 0); y <= min(t.y + uCap, n.y - 1); y++) {
        for (int x = max(t.x - uCap, 0); x <= min(t.x + uCap, n.x - 1); x++) {
            float s = texelFetch(uCorners, ivec2(x, y), 0).r;
            if (s > 0.0625) {
                vec2 d = vec2(x - t.x, y - t.y);
                float d2 = dot(d, d);
                if (s > 0.5) best.x = min(best.x, d2);
                if (s > 0.25) best.y = min(best.y, d2);
                if (s > 0.125) best.z = min(best.z, d2);
                best.w = min(best.w, d2);
            }
        }
    }
    outReach = sqrt(best);
}
#endif

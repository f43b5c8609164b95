// Cone maps of a height grid: one fragment per texel writes the ratio c = horizontal/vertical
// of the widest cone with its apex on that texel's height that holds no higher texel (the
// lecture's "help texture", docs/heightfield.md: only the opening angle, a 2D texture). Units: grid spacings per
// value; glsl/heightfield/textures.py scales them to the world (info.w). The texel's value goes in the
// second channel, so a cone step reads both with one lookup. glsl/heightfield/textures.py prepends
// the #version line and hfValue from heightfield.glsl.
//
// Exact search over every texel costs (W*H)^2; here the texels within uRadius are searched one
// by one, and farther ones by blocks of 2^l texels through a max pyramid: a block constrains
// the cone by its highest value at its nearest point, which no texel in it can beat, so the
// map stays conservative (never wider than the exact one) at (2R+1)^2 (1 + log2 n) fetches.
// For grids no larger than the radius the search is exact.
//
// Relaxed cones (Policarpo and Oliveira, GPU Gems 3 ch. 18): a texel's cone may hold surface as
// long as a ray that enters the cone can cross the surface only once inside it. For each
// higher texel j, the ray from the top of the grid above the texel through j's surface point
// is followed past j to where it comes out of the solid; that exit point must lie outside the
// cone. The far field (blocks) keeps the conservative constraint, which is also a relaxed one.

uniform sampler2D uHeights;   // the grid, level 0
uniform sampler2D uPyramid;   // block maxima of levels 1..uLevels side by side along x
uniform int uLevels;
uniform int uRadius;
uniform int uRelaxed;
uniform int uExitSteps;
uniform float uTop;           // the grid's largest value
out vec4 outCone;

// Nothing higher anywhere: a ray from above may come straight down. Large but finite, so that
// scaling to the world stays finite.
const float NO_CONE = 1e6;

float height0(ivec2 j) {
    return texelFetch(uHeights, j, 0).r;
}

int levelOffset(int l, int width) {
    int off = 0;
    for (int k = 1; k < l; k++) off += (width + (1 << k) - 1) >> k;
    return off;
}

float relaxedRatio(ivec2 i, float h, ivec2 j, float hj) {
    vec2 src = vec2(i);
    vec2 dst = vec2(j);
    float strict = length(dst - src) / (hj - h);
    if (hj >= uTop) return strict;  // the ray from the top runs level: it leaves at j itself
    vec3 dir = vec3(dst - src, hj - uTop);
    dir /= length(dir.xy);  // one grid spacing of horizontal travel per step
    vec3 p = vec3(dst, hj);
    for (int k = 0; k < uExitSteps; k++) {
        vec3 next = p + dir;
        // Below the texel's own height the ray can only come out lower: no constraint.
        if (next.z <= h) return NO_CONE;
        if (next.z > hfValue(uHeights, next.xy)) {
            // Out between p and next: halve toward it, keeping the end still inside. The ratio
            // grows along the ray (farther out, lower), so the inside end is the safe side.
            vec3 a = p;
            vec3 b = next;
            for (int m = 0; m < 4; m++) {
                vec3 mid = 0.5 * (a + b);
                if (mid.z > hfValue(uHeights, mid.xy)) b = mid; else a = mid;
            }
            return length(a.xy - src) / (a.z - h);
        }
        p = next;
    }
    return strict;  // still inside after the search: fall back to the conservative constraint
}

void main() {
    ivec2 n = textureSize(uHeights, 0);
    ivec2 i = ivec2(gl_FragCoord.xy);
    float h = height0(i);
    float best = NO_CONE;
    int R = uRadius;
    for (int y = max(i.y - R, 0); y <= min(i.y + R, n.y - 1); y++) {
        for (int x = max(i.x - R, 0); x <= min(i.x + R, n.x - 1); x++) {
            ivec2 j = ivec2(x, y);
            float hj = height0(j);
            if (hj > h) {
                float c = uRelaxed != 0 ? relaxedRatio(i, h, j, hj) : length(vec2(j - i)) / (hj - h);
                best = min(best, c);
            }
        }
    }
    for (int l = 1; l <= uLevels; l++) {
        int b = 1 << l;
        ivec2 nl = (n + b - 1) >> l;
        ivec2 ib = i >> l;
        // The finer level's window, already searched: blocks wholly inside it are skipped.
        ivec2 doneLo = ((i >> (l - 1)) - R) * (b / 2);
        ivec2 doneHi = ((i >> (l - 1)) + R + 1) * (b / 2) - 1;
        int off = levelOffset(l, n.x);
        for (int by = max(ib.y - R, 0); by <= min(ib.y + R, nl.y - 1); by++) {
            for (int bx = max(ib.x - R, 0); bx <= min(ib.x + R, nl.x - 1); bx++) {
                ivec2 lo = ivec2(bx, by) * b;
                ivec2 hi = min(lo + b, n) - 1;
                if (all(greaterThanEqual(lo, doneLo)) && all(lessThanEqual(hi, doneHi))) continue;
                float m = texelFetch(uPyramid, ivec2(off + bx, by), 0).r;
                if (m > h) {
                    vec2 d = max(max(vec2(lo - i), vec2(i - hi)), vec2(0.0));
                    best = min(best, length(d) / (m - h));
                }
            }
        }
    }
    outCone = vec4(best, h, 0.0, 1.0);
}

// The mesh grid sampler's passes (glsl/meshfield/sampler.py runs them; docs/mesh-object.md).
// Triangles: uTris, 3 texels (the vertices, local space) per triangle, TEXW texels a row.
// MG_CORNERS: the winding number at the corners of the bricks (B x B x B grid points), one
// fragment per corner, hierarchically: each cluster of triangles (those whose centroid lies in
// one brick), and each group of the clusters of 2 x 2 x 2 bricks, counts as its dipole when the
// corner is farther than BETA times its radius from its centre, else cluster by cluster and
// triangle by triangle (Barill et al. 2018, first order); and the exact distance there, with
// the triangle it is to, groups and clusters culled by their bounding spheres.
// MG_VOXELS: one fragment per grid point of a 2D atlas of z slices: the exact unsigned
// distance to the triangles near its brick, the winding number (those triangles exactly, the
// rest trilinear from the brick's corners), and past the band a bound.
#define TEXW 4096
#define PI4 12.566370614359172

uniform sampler2D uTris;

ivec2 at(int i) { return ivec2(i % TEXW, i / TEXW); }

vec3 vertex(int t, int k) { return texelFetch(uTris, at(3 * t + k), 0).xyz; }

float dot2(vec3 v) { return dot(v, v); }

// Unsigned distance from p to triangle (a, b, c) (Inigo Quilez's udTriangle).
float triDistance(vec3 p, vec3 a, vec3 b, vec3 c) {
    vec3 ba = b - a, pa = p - a, cb = c - b, pb = p - b, ac = a - c, pc = p - c;
    vec3 nor = cross(ba, ac);
    float s = sign(dot(cross(ba, nor), pa)) + sign(dot(cross(cb, nor), pb)) + sign(dot(cross(ac, nor), pc));
    float d2 = s < 2.0
        ? min(min(dot2(ba * clamp(dot(ba, pa) / dot2(ba), 0.0, 1.0) - pa),
                  dot2(cb * clamp(dot(cb, pb) / dot2(cb), 0.0, 1.0) - pb)),
              dot2(ac * clamp(dot(ac, pc) / dot2(ac), 0.0, 1.0) - pc))
        : dot(nor, pa) * dot(nor, pa) / dot2(nor);
    return sqrt(max(d2, 0.0));
}

// The solid angle of triangle (a, b, c) seen from p, over 4 pi (Van Oosterom and Strackee).
float triWinding(vec3 p, vec3 a, vec3 b, vec3 c) {
    vec3 x = a - p, y = b - p, z = c - p;
    float lx = length(x), ly = length(y), lz = length(z);
    float num = dot(x, cross(y, z));
    float den = lx * ly * lz + dot(x, y) * lz + dot(x, z) * ly + dot(y, z) * lx;
    return 2.0 * atan(num, den) / PI4;
}

out vec4 fragColor;

#ifdef MG_CORNERS
uniform sampler2D uClusters;      // 2 texels per cluster: (centre, radius), (area normal, 0)
uniform isampler2D uClusterSpan;  // per cluster (first, count) into uClusterTris
uniform isampler2D uClusterTris;
uniform sampler2D uSupers;        // 2 texels per group of clusters (2^3 bricks): as a cluster's
uniform isampler2D uSuperSpan;    // per group (first, count) of its clusters (in group order)
uniform int uSuperCount;
uniform ivec3 uCorners;           // corners per axis
uniform vec3 uLo;
uniform float uBrick;             // brick edge length
uniform float uBeta;
uniform float uBetaGroup;         // the same for the groups (larger: their dipoles are coarser)

// Distance search in cluster k: nearer triangles than best update best and nearest.
void clusterDistance(int k, vec3 p, inout float best, inout int nearest) {
    vec4 cr = texelFetch(uClusters, at(2 * k), 0);
    if (length(cr.xyz - p) - cr.w >= best) return;
    ivec2 span = texelFetch(uClusterSpan, at(k), 0).xy;
    for (int j = 0; j < span.y; j++) {
        int t = texelFetch(uClusterTris, at(span.x + j), 0).x;
        float e = triDistance(p, vertex(t, 0), vertex(t, 1), vertex(t, 2));
        if (e < best) { best = e; nearest = t; }
    }
}

void main() {
    int id = int(gl_FragCoord.y) * TEXW + int(gl_FragCoord.x);
    if (id >= uCorners.x * uCorners.y * uCorners.z) { fragColor = vec4(0.0); return; }
    ivec3 g = ivec3(id % uCorners.x, (id / uCorners.x) % uCorners.y, id / (uCorners.x * uCorners.y));
    vec3 p = uLo + vec3(g) * uBrick;
    // The winding number, two levels: a far group as its dipole, else its clusters, a far
    // cluster as its dipole, else its triangles.
    float w = 0.0;
    int first = 0;        // the group whose bounding sphere comes nearest, searched first
    float firstGap = 1e30;
    for (int s = 0; s < uSuperCount; s++) {
        vec4 sr = texelFetch(uSupers, at(2 * s), 0);
        vec3 d = sr.xyz - p;
        float r = length(d);
        if (r - sr.w < firstGap) { firstGap = r - sr.w; first = s; }
        if (r > uBetaGroup * sr.w) {
            w += dot(texelFetch(uSupers, at(2 * s + 1), 0).xyz, d) / (PI4 * r * r * r);
            continue;
        }
        ivec2 kids = texelFetch(uSuperSpan, at(s), 0).xy;
        for (int i = 0; i < kids.y; i++) {
            int k = kids.x + i;
            vec4 cr = texelFetch(uClusters, at(2 * k), 0);
            vec3 dk = cr.xyz - p;
            float rk = length(dk);
            if (rk > uBeta * cr.w) {
                w += dot(texelFetch(uClusters, at(2 * k + 1), 0).xyz, dk) / (PI4 * rk * rk * rk);
            } else {
                ivec2 span = texelFetch(uClusterSpan, at(k), 0).xy;
                for (int j = 0; j < span.y; j++) {
                    int t = texelFetch(uClusterTris, at(span.x + j), 0).x;
                    w += triWinding(p, vertex(t, 0), vertex(t, 1), vertex(t, 2));
                }
            }
        }
    }
    // The exact unsigned distance and its triangle: the nearest group first, then every group
    // whose bounding sphere comes nearer than the best so far.
    float best = 1e30;
    int nearest = 0;
    ivec2 kids = texelFetch(uSuperSpan, at(first), 0).xy;
    for (int i = 0; i < kids.y; i++) clusterDistance(kids.x + i, p, best, nearest);
    for (int s = 0; s < uSuperCount; s++) {
        vec4 sr = texelFetch(uSupers, at(2 * s), 0);
        if (s == first || length(sr.xyz - p) - sr.w >= best) continue;
        kids = texelFetch(uSuperSpan, at(s), 0).xy;
        for (int i = 0; i < kids.y; i++) clusterDistance(kids.x + i, p, best, nearest);
    }
    fragColor = vec4(w, best, float(nearest), 0.0);
}
#endif

// The bricks' lists: per brick (first, count) into uBrickTris, the triangles whose box grown
// by the band touches the brick.
uniform isampler2D uBrickSpan;
uniform isampler2D uBrickTris;
uniform ivec3 uBricks;          // bricks per axis
uniform int uB;                 // grid points per brick edge

int brickIndex(ivec3 bc) { return (bc.z * uBricks.y + bc.y) * uBricks.x + bc.x; }

#ifdef MG_FAR
// The rest of the winding number at a brick's corners: the corner's value less its brick's
// own triangles' share. Two fragments per brick, corners dz = 0 and dz = 1, four each
// (dx, dy) = 00, 10, 01, 11, as the voxel pass reads them.
uniform sampler2D uCornerValues;  // the corner pass's (w, distance)
uniform ivec3 uCorners;
uniform vec3 uLo;
uniform float uBrick;

void main() {
    int id = int(gl_FragCoord.y) * TEXW + int(gl_FragCoord.x);
    int b = id / 2;
    if (b >= uBricks.x * uBricks.y * uBricks.z) { fragColor = vec4(0.0); return; }
    int dz = id - 2 * b;
    ivec3 bc = ivec3(b % uBricks.x, (b / uBricks.x) % uBricks.y, b / (uBricks.x * uBricks.y));
    ivec2 span = texelFetch(uBrickSpan, at(b), 0).xy;
    vec4 outv;
    for (int k = 0; k < 4; k++) {
        ivec3 c = bc + ivec3(k & 1, k >> 1, dz);
        vec3 p = uLo + vec3(c) * uBrick;
        float w = texelFetch(uCornerValues, at((c.z * uCorners.y + c.y) * uCorners.x + c.x), 0).x;
        for (int j = 0; j < span.y; j++) {
            int t = texelFetch(uBrickTris, at(span.x + j), 0).x;
            w -= triWinding(p, vertex(t, 0), vertex(t, 1), vertex(t, 2));
        }
        outv[k] = w;
    }
    fragColor = outv;
}
#endif

#ifdef MG_VOXELS
uniform sampler2D uBrickFar;      // the far pass's two texels per brick
uniform sampler2D uCornerValues;  // the corner pass's (w, distance)
uniform ivec3 uCorners;
uniform ivec3 uSize;              // grid points per axis
uniform int uTilesX;              // atlas: z slices per row
uniform vec3 uLo;
uniform float uVoxel;
uniform float uBand;              // exact within this distance
uniform int uSigned;              // 0: unsigned (interior none)

vec4 corner(ivec3 c) {
    return texelFetch(uCornerValues, at((c.z * uCorners.y + c.y) * uCorners.x + c.x), 0);
}

void main() {
    ivec2 f = ivec2(gl_FragCoord.xy);
    int slice = (f.y / uSize.y) * uTilesX + f.x / uSize.x;
    ivec3 g = ivec3(f.x % uSize.x, f.y % uSize.y, slice);
    if (slice >= uSize.z || f.x >= uTilesX * uSize.x) { fragColor = vec4(0.0); return; }
    vec3 p = uLo + vec3(g) * uVoxel;
    ivec3 bc = g / uB;
    int b = brickIndex(bc);
    ivec2 span = texelFetch(uBrickSpan, at(b), 0).xy;
    float best = 1e30;
    float w = 0.0;
    for (int j = 0; j < span.y; j++) {
        int t = texelFetch(uBrickTris, at(span.x + j), 0).x;
        vec3 a = vertex(t, 0), bb = vertex(t, 1), c = vertex(t, 2);
        best = min(best, triDistance(p, a, bb, c));
        w += triWinding(p, a, bb, c);
    }
    vec4 f0 = texelFetch(uBrickFar, at(2 * b), 0);      // corners 000 100 010 110
    vec4 f1 = texelFetch(uBrickFar, at(2 * b + 1), 0);  // corners 001 101 011 111
    vec3 u = vec3(g - bc * uB) / float(uB);
    vec4 z = mix(f0, f1, u.z);
    vec2 y = mix(z.xy, z.zw, u.y);
    w += mix(y.x, y.y, u.x);
    float d = best;
    if (best > uBand) {
        // Past the band: the distance to the nearest of the triangles nearest the brick's eight
        // corners (closest-point propagation, as jump flooding does: exact where one of them is
        // the nearest, more near a medial axis), never below the lower bound that the corners'
        // exact distances less the way to them give (1-Lipschitz), nor the band. Outside, less
        // up to a voxel: there an overestimate would let a ray overstep (a union's min), while
        // inside a larger magnitude only lowers what subtraction and intersection make of it.
        // The voxel is taken off gradually over the two voxels past the band, where the
        // candidates are still exact, so the field has no step at the band's edge (ambient
        // occlusion and smooth unions read it there).
        vec3 o = uLo + vec3(bc * uB) * uVoxel;
        float e = float(uB) * uVoxel;
        float lb = uBand;
        float ub = best;
        for (int k = 0; k < 8; k++) {
            ivec3 dc = ivec3(k & 1, (k >> 1) & 1, k >> 2);
            vec4 cv = corner(bc + dc);
            lb = max(lb, cv.y - length(p - o - vec3(dc) * e));
            int t = int(cv.z);
            ub = min(ub, triDistance(p, vertex(t, 0), vertex(t, 1), vertex(t, 2)));
        }
        bool inside = uSigned != 0 && w > 0.5;
        float slack = inside ? 0.0 : uVoxel * clamp((ub - uBand) / (2.0 * uVoxel), 0.0, 1.0);
        d = max(min(best, lb), ub - slack);
    }
    fragColor = vec4(uSigned != 0 && w > 0.5 ? -d : d, 0.0, 0.0, 0.0);
}
#endif

// Naming, for every GLSL file of the project (after hg_sdf's conventions, with one change):
//   fName     returns a distance: fSphere, fBox, fBuilding, fHeightfieldOpen
//   fOpName   combines distances: fOpSmoothUnion(a, b, k)
//   mName     a distance with its material, vec4(distance, rgb colour): mBuilding
//   mOpName   combines materials: mOpUnion(vec4 a, vec4 b)
//   pName     a domain map: takes a point and RETURNS the point in the child's space
//             (pRepeat, pTwist). hg_sdf's p* change p in place (inout) and return the cell;
//             the generated map() assigns every value once (p0, p1, d0, ...), so returning
//             the new point keeps it a chain of plain expressions.
//   hfName    heightfield helpers: sampling, bounds, the traversal methods (hfTraceCone)
//   camelCase without underscores for every hand-written function; plain helpers
//   (maxComp, smoothMin, blendWeight) and the renderer's stages (march, shadow,
//   sceneNormal) carry no prefix. Uniforms are uName; what the code generator writes is
//   uN_param (node N's catalogue parameter), p/d/m with a number for its locals.
//   Macros: SDF_* switch features (SDF_RAY_HOOKS), HF_* are heightfield hooks, and
//   SECTION_SETTING_CHOICE (RENDER_VIEW_STEPS) are the enum codes the settings declare.
//
// Primitive distances. Every function takes the point already moved into the shape's frame
// (centre at the origin, axis along Z). Formulas after Inigo Quilez's distance-function
// articles; each is exact unless marked.

float maxComp(vec3 v) {
    return max(v.x, max(v.y, v.z));
}

float fSphere(vec3 p, float r) {
    return length(p) - r;
}

float fBox(vec3 p, vec3 b) {
    vec3 d = abs(p) - b;
    return length(max(d, vec3(0.0))) + min(maxComp(d), 0.0);
}

float fRoundBox(vec3 p, vec3 b, float r) {
    r = min(r, min(b.x, min(b.y, b.z)));
    vec3 q = abs(p) - b + r;
    return length(max(q, vec3(0.0))) + min(maxComp(q), 0.0) - r;
}

float fCylinder(vec3 p, float r, float h) {
    vec2 d = vec2(length(p.xy) - r, abs(p.z) - h);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2(0.0)));
}

float fCapsule(vec3 p, vec3 a, vec3 b, float r) {
    vec3 pa = p - a;
    vec3 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-12), 0.0, 1.0);
    return length(pa - ba * h) - r;
}

float fTorus(vec3 p, float R, float r) {
    return length(vec2(length(p.xy) - R, p.z)) - r;
}

float fPlane(vec3 p, vec3 n, float offset) {
    return dot(p, n) - offset;
}

float fCappedCone(vec3 p, float h, float r1, float r2) {
    vec2 q = vec2(length(p.xy), p.z);
    vec2 k1 = vec2(r2, h);
    vec2 k2 = vec2(r2 - r1, 2.0 * h);
    vec2 ca = vec2(q.x - min(q.x, (q.y < 0.0) ? r1 : r2), abs(q.y) - h);
    vec2 cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / max(dot(k2, k2), 1e-12), 0.0, 1.0);
    float s = (cb.x < 0.0 && ca.y < 0.0) ? -1.0 : 1.0;
    return s * sqrt(min(dot(ca, ca), dot(cb, cb)));
}

// Approximation, not a bound: Quilez's k0 (k0 - 1) / k1.
float fEllipsoid(vec3 p, vec3 r) {
    r = max(r, vec3(1e-9));
    float k0 = length(p / r);
    float k1 = length(p / (r * r));
    return k1 == 0.0 ? -min(r.x, min(r.y, r.z)) : k0 * (k0 - 1.0) / k1;
}

// radius is the apothem: flat sides at y = +-radius.
float fHexPrism(vec3 p, float radius, float halfHeight) {
    const vec3 k = vec3(-0.8660254037844386, 0.5, 0.5773502691896258);
    p = abs(p);
    p.xy -= 2.0 * min(dot(k.xy, p.xy), 0.0) * k.xy;
    vec2 d = vec2(length(p.xy - vec2(clamp(p.x, -k.z * radius, k.z * radius), radius)) * sign(p.y - radius),
                  p.z - halfHeight);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2(0.0)));
}

// Bound.
float fTriPrism(vec3 p, float radius, float halfHeight) {
    vec3 q = abs(p);
    return max(q.z - halfHeight, max(q.x * 0.8660254037844386 + p.y * 0.5, -p.y) - radius * 0.5);
}

float fBoxFrame(vec3 p, vec3 b, float e) {
    p = abs(p) - b;
    vec3 q = abs(p + e) - e;
    return min(min(
        length(max(vec3(p.x, q.y, q.z), 0.0)) + min(max(p.x, max(q.y, q.z)), 0.0),
        length(max(vec3(q.x, p.y, q.z), 0.0)) + min(max(q.x, max(p.y, q.z)), 0.0)),
        length(max(vec3(q.x, q.y, p.z), 0.0)) + min(max(q.x, max(q.y, p.z)), 0.0));
}

float fOctahedron(vec3 p, float s) {
    p = abs(p);
    float m = p.x + p.y + p.z - s;
    vec3 q;
    if (3.0 * p.x < m) q = p.xyz;
    else if (3.0 * p.y < m) q = p.yzx;
    else if (3.0 * p.z < m) q = p.zxy;
    else return m * 0.57735027;
    float k = clamp(0.5 * (q.z - q.y + s), 0.0, s);
    return length(vec3(q.x, q.y - s + k, q.z - k));
}

// Unit square base in the XY plane, apex at z = h. Quilez's formula measures to the four
// sloping faces only; below and inside, the base face is added.
float fPyramidUnit(vec3 p, float h) {
    if (p.z <= 0.0) return length(vec3(max(abs(p.xy) - 0.5, vec2(0.0)), p.z));
    float m2 = h * h + 0.25;
    p.xy = abs(p.xy);
    p.xy = (p.y > p.x) ? p.yx : p.xy;
    p.xy -= 0.5;
    vec3 q = vec3(p.y, h * p.z - 0.5 * p.x, h * p.x + 0.5 * p.z);
    float s = max(-q.x, 0.0);
    float t = clamp((q.y - 0.5 * p.y) / (m2 + 0.25), 0.0, 1.0);
    float a = m2 * (q.x + s) * (q.x + s) + q.y * q.y;
    float b = m2 * (q.x + 0.5 * t) * (q.x + 0.5 * t) + (q.y - m2 * t) * (q.y - m2 * t);
    float d2 = min(q.y, -q.x * m2 - q.y * 0.5) > 0.0 ? 0.0 : min(a, b);
    float d = sqrt((d2 + q.z * q.z) / m2) * sign(max(q.z, -p.z));
    return d > 0.0 ? d : max(d, -p.z);
}

float fPyramid(vec3 p, float halfSize, float height) {
    float w = max(2.0 * halfSize, 1e-9);
    return fPyramidUnit(p / w, height / w) * w;
}

float fRoundedCylinder(vec3 p, float r, float h, float rounding) {
    float rb = min(rounding, min(r, h));
    vec2 d = vec2(length(p.xy) - r + rb, abs(p.z) - h + rb);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2(0.0))) - rb;
}

// sc = (sin, cos) of the half aperture, measured from +Y.
float fCappedTorus(vec3 p, vec2 sc, float ra, float rb) {
    p.x = abs(p.x);
    float k = (sc.y * p.x > sc.x * p.y) ? dot(p.xy, sc) : length(p.xy);
    return sqrt(max(dot(p, p) + ra * ra - 2.0 * ra * k, 0.0)) - rb;
}

float fLink(vec3 p, float halfLength, float R, float r) {
    vec3 q = vec3(p.x, max(abs(p.y) - halfLength, 0.0), p.z);
    return length(vec2(length(q.xy) - R, q.z)) - r;
}

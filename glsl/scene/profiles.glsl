// 2D profiles: distances in the XY plane (the callers pass p.xy), and the maps that turn a
// profile into a shape. Python twins, with why each is exact or a bound, in
// sdf_nodes/nodes/profiles.py. Formulas after Inigo Quilez's 2D distance-function articles.

float fCircle(vec2 p, float r) {
    return length(p) - r;
}

float fRectangle(vec2 p, vec2 b) {
    vec2 q = abs(p) - b;
    return length(max(q, vec2(0.0))) + min(max(q.x, q.y), 0.0);
}

float fRoundedRectangle(vec2 p, vec2 b, float r) {
    r = min(r, min(b.x, b.y));
    return fRectangle(p, b - r) - r;
}

// Unsigned distance to the segment a-b.
float fSegment(vec2 p, vec2 a, vec2 b) {
    vec2 pa = p - a;
    vec2 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-30), 0.0, 1.0);
    return length(pa - ba * h);
}

float fPolygon(vec2 p, float r, float n) {
    // fold into one edge's sector (|angle| <= pi/n about +X): its edge is the nearest
    float sector = 6.28318530718 / n;
    float a = atan(p.y, p.x);
    float b = a - sector * floor((a + 0.5 * sector) / sector);
    vec2 q = length(p) * vec2(cos(b), sin(b));
    float dx = q.x - r * cos(3.14159265359 / n);
    float dy = abs(q.y) - r * sin(3.14159265359 / n);
    return dy > 0.0 ? length(vec2(dx, dy)) : dx;
}

float fStar(vec2 p, float r, float inner, float n) {
    // fold into the half-sector between a tip (r, 0) and the next inner corner
    float halfAngle = 3.14159265359 / n;
    float a = atan(p.y, p.x);
    float b = abs(a - 2.0 * halfAngle * floor((a + halfAngle) / (2.0 * halfAngle)));
    vec2 q = length(p) * vec2(cos(b), sin(b));
    vec2 tip = vec2(r, 0.0);
    vec2 corner = inner * vec2(cos(halfAngle), sin(halfAngle));
    float d = fSegment(q, tip, corner);
    vec2 e = corner - tip;
    vec2 w = q - tip;
    return e.x * w.y - e.y * w.x > 0.0 ? -d : d;
}

float fArc(vec2 p, float r, float aperture, float thickness) {
    // symmetric about +Y: past the aperture the nearest point is the arc's end
    p.x = abs(p.x);
    vec2 sc = vec2(sin(aperture), cos(aperture));
    float d = sc.y * p.x > sc.x * p.y ? length(p - r * sc) : abs(length(p) - r);
    return d - thickness;
}

// The profile's scale at height z: 1 at the bottom, 1 - taper at the top, constant past the caps.
float extrudeScale(float z, float h, float taper) {
    h = max(h, 1e-30);
    return 1.0 - taper * (clamp(z, -h, h) + h) / (2.0 * h);
}

vec3 pExtrude(vec3 p, float h, float taper) {
    return vec3(p.xy / extrudeScale(p.z, h, taper), 0.0);
}

// d: the profile's distance at pExtrude(p); the profile inset and the height shortened by the
// rounding, then all grown back by it: the top and bottom edges rounded, the plan kept.
float fOpExtrude(float d, vec3 p, float h, float rounding, float taper) {
    vec2 w = vec2(d * extrudeScale(p.z, h, taper) + rounding, abs(p.z) - h + rounding);
    return min(max(w.x, w.y), 0.0) + length(max(w, vec2(0.0))) - rounding;
}

vec3 pRevolve(vec3 p, float offset) {
    return vec3(length(p.xy) - offset, p.z, 0.0);
}

// A partial turn: the full one cut by the wedge of angles 0..angle from +X towards +Y.
float fOpRevolve(float d, vec3 p, float angle) {
    if (angle >= 6.28308530718) return d;  // a full turn, less the same 1e-4 as the Python
    float h1 = -p.y;
    float h2 = p.y * cos(angle) - p.x * sin(angle);
    return max(d, angle <= 3.14159265359 ? max(h1, h2) : min(h1, h2));
}

// A profile turned by angle, then moved by offset: the point in the profile's own frame.
vec3 pProfileTransform(vec3 p, vec2 offset, float angle) {
    vec2 q = p.xy - offset;
    float c = cos(angle);
    float s = sin(angle);
    return vec3(c * q.x + s * q.y, -s * q.x + c * q.y, 0.0);
}

// The Curve profile's pieces (sdf_nodes/polylines.py): the code generator writes, per Curve
// node, a loop over its array: each piece's box (xmin, ymin, xmax, ymax), then (segments,
// closed, 0, 0), then its segments (ax, ay, bx, by). These are the loop's steps.

// Squared distance from p to a box (0 inside it).
float curveBoxDistance2(vec2 p, vec4 box) {
    vec2 q = max(max(box.xy - p, p - box.zw), vec2(0.0));
    return dot(q, q);
}

// Squared distance from p to the segment s.
float curveSegmentDistance2(vec2 p, vec4 s) {
    vec2 e = s.zw - s.xy;
    vec2 w = p - s.xy;
    vec2 q = w - e * clamp(dot(w, e) / max(dot(e, e), 1e-30), 0.0, 1.0);
    return dot(q, q);
}

// Whether the ray from p towards +X crosses the segment s (the even-odd rule's count).
bool curveCrosses(vec2 p, vec4 s) {
    return (s.y > p.y) != (s.w > p.y) && p.x < s.x + (p.y - s.y) * (s.z - s.x) / (s.w - s.y);
}

// d: (signed distance to the closed polylines' region, distance to the open ones), 1e20 for none.
float fCurve(vec2 d, float thickness, float fill) {
    return fill > 0.5 ? min(d.x, d.y - thickness) : min(abs(d.x), d.y) - thickness;
}

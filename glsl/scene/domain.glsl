// Domain operations. p* returns the point moved into the child's space (hg_sdf's naming).
// Rounding uses floor(x + 0.5) rather than round(), whose choice at .5 GLSL leaves open.

vec3 pRepeat(vec3 p, vec3 period) {
    vec3 safe = mix(vec3(1.0), period, notEqual(period, vec3(0.0)));
    vec3 q = p - safe * floor(p / safe + 0.5);
    return mix(p, q, vec3(notEqual(period, vec3(0.0))));
}

// Cell i of the 2^k cells nearest to p (k repeated axes): bit j of i steps to the neighbour
// on the j-th repeated axis, so an axis left alone costs no evaluations.
vec3 pRepeatNeighbor(vec3 p, vec3 period, int i) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = mix(vec3(1.0), period, on);
    vec3 q = p - safe * floor(p / safe + 0.5);
    vec3 stepTo = mix(safe, -safe, vec3(greaterThanEqual(q, vec3(0.0))));
    vec3 bits = vec3(0.0);
    int b = i;
    if (on.x > 0.5) { bits.x = float(b & 1); b = b >> 1; }
    if (on.y > 0.5) { bits.y = float(b & 1); b = b >> 1; }
    if (on.z > 0.5) { bits.z = float(b & 1); }
    return mix(p, q + stepTo * bits, on);
}

vec3 pRepeatLimited(vec3 p, vec3 period, vec3 count) {
    vec3 on = vec3(notEqual(period, vec3(0.0)));
    vec3 safe = mix(vec3(1.0), period, on);
    vec3 n = max(count, vec3(1.0));
    vec3 o = -0.5 * (n - 1.0);
    vec3 cell = clamp(floor(p / safe - o + 0.5), vec3(0.0), n - 1.0);
    return mix(p, p - safe * (cell + o), on);
}

vec3 pPolar(vec3 p, float sector) {
    float r = length(p.xy);
    float a = atan(p.y, p.x);
    a -= sector * floor(a / sector + 0.5);
    return vec3(r * cos(a), r * sin(a), p.z);
}

vec3 pTwist(vec3 p, float rate) {
    float a = rate * p.z;
    float c = cos(a);
    float s = sin(a);
    return vec3(c * p.x + s * p.y, -s * p.x + c * p.y, p.z);
}

vec3 pBend(vec3 p, float rate) {
    float a = rate * p.x;
    float c = cos(a);
    float s = sin(a);
    return vec3(c * p.x + s * p.z, p.y, -s * p.x + c * p.z);
}

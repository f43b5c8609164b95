// demos/seed/10-repeating-two-axes.json written by hand, for the benchmark "seed-style city
// against its hand-written twin" (bench/seed_city.py). It is the lecture's last picture, "Repeating
// the Space in Two Axes", typed out as the seed shader writes it: pos.xy = frac(pos.xy), then one
// building (d = Box(pos), the windows subD, the floors floorD with their holes), the demo's numbers
// as constants, no code for cases this building does not have.
//
// Only the own cell is measured, as the seed does. That is exact here: the building is mirror
// symmetric about its cell's centre lines and lies inside its cell, so the copy across a cell
// border is the own copy's reflection in that border, and never nearer. The generator proves the
// same from the node's declared symmetry where the numbers are folded in (glsl/scene/codegen.py
// _own_copy_nearest); reading them from the uniform block, it searches the neighbours' boxes
// (sdf_nodes/repetition.py), since an edit could move the building off-centre.
//
// It must render the same picture as the generated shader: bench/seed_city.py and
// tests/test_bench.py compare the two. Edit the demo and this file together.
//
// Z is up, metres. Walls and slabs are 0.3 m thick.

const vec2 PERIOD = vec2(14.0, 10.0);       // pos.xy = frac(pos.xy): a 14 x 10 m lot per building
const vec3 CENTRE = vec3(0.0, 0.0, 6.15);   // the box's centre: half its height above the ground
const vec3 HALF = vec3(3.9, 2.65, 6.15);    // 7.8 x 5.3 m; 4 storeys of 3 m and a 0.3 m roof slab
const vec3 ROOM = vec3(3.6, 2.35, 1.35);    // one storey's hollow, 0.3 m inside walls and slabs
const float STOREY = 3.0;                   // floor to floor: the pitch of window rows and rooms
const float STOREYS = 4.0;
const vec2 COLUMNS = vec2(3.0, 2.0);        // windows per storey on the +-Y facades, the +-X ones
const vec2 PITCH = vec2(2.5, 2.5);          // (facade - wall) / windows, both facade pairs
const vec2 WINDOW = vec2(0.5, 0.8);         // half width, half height of the 1 x 1.6 m openings
const float SPRING = 0.3;                   // their semicircular tops (radius the half width)
                                            // spring from here, half height less the radius
const float CUT = 0.6;                      // a window reaches this far either side of the facade
                                            // plane: through the wall and as far into the room
const float HOLE = 0.9;                     // the stairwell's radius
const float SHAFT = 5.85;                   // it runs from the lowest floor to the top ceiling
const vec3 WALL_COLOR = vec3(0.55, 0.75, 0.95);
const vec3 CUT_COLOR = vec3(0.22, 0.2, 0.19);  // window reveals, rooms, slab edges
const vec3 GROUND_COLOR = vec3(0.35, 0.36, 0.38);

// Box(pos, size), centred, exact outside the edges.
float box(vec3 p, vec3 size) {
    vec3 a = abs(p) - size;
    return length(max(a, vec3(0.0))) + min(max(a.x, max(a.y, a.z)), 0.0);
}

// fmod(pos * A, B) as one cell of n, spaced `pitch`, centred on 0, clamped to the n cells.
float clampedCell(float x, float pitch, float n) {
    float first = 0.5 * (n - 1.0);
    return x - pitch * (clamp(floor(x / pitch + first + 0.5), 0.0, n - 1.0) - first);
}

// One opening in the facade plane, q = (across, up), centred: max(c.y, c.x) of the row and
// column slabs, with its round top, min(subD, cylinder(c)).
float opening(vec2 q) {
    vec2 a = abs(q) - WINDOW;
    float d = length(max(a, vec2(0.0))) + min(max(a.x, a.y), 0.0);
    return max(d, min(q.y - SPRING, length(vec2(q.x, q.y - SPRING)) - WINDOW.x));
}

// The windows of one pair of opposite facades (subD for them), limited to CUT either side of the
// facade planes (Windows()). The arch makes a window unsymmetric top to bottom, so the row across
// the nearer border is measured too.
float windows(float u, float v, float n, float facade, float pitch, float columns) {
    float cu = clampedCell(u, pitch, columns);
    float row = clamp(floor(v / STOREY + 2.0), 0.0, 3.0);  // 2.0: (STOREYS - 1) / 2 + 0.5
    float cv = v - STOREY * (row - 1.5);
    float other = clamp(row + (cv >= 0.0 ? 1.0 : -1.0), 0.0, 3.0);
    float cvOther = v - STOREY * (other - 1.5);
    vec2 e = vec2(min(opening(vec2(cu, cv)), opening(vec2(cu, cvOther))), abs(abs(n) - facade) - CUT);
    return min(max(e.x, e.y), 0.0) + length(max(e, vec2(0.0)));
}

// The cuts of the combined result: the windows (subD) and the floors with the stairwell (floorD).
float cuts(vec3 p) {
    float subD = min(windows(p.x, p.z, p.y, HALF.y, PITCH.x, COLUMNS.x),
                     windows(p.y, p.z, p.x, HALF.x, PITCH.y, COLUMNS.y));
    float floorD = box(vec3(p.xy, clampedCell(p.z, STOREY, STOREYS)), ROOM);  // e = fmod(pos + N, M)
    floorD = min(floorD, max(length(p.xy) - HOLE, abs(p.z) - SHAFT));         // holes()
    return min(subD, floorD);
}

// pos.xy = frac(pos.xy), centred on the lot; then the building's frame.
vec3 lot(vec3 p) {
    return vec3(p.xy - PERIOD * floor(p.xy / PERIOD + 0.5), p.z) - CENTRE;
}

float map(vec3 p) {
    vec3 q = lot(p);
    float d = max(box(q, HALF), -cuts(q));  // d = max(d, -subD); d = max(d, -floorD)
    return min(d, p.z);                     // the ground: the plane z = 0
}

vec4 mapMaterial(vec3 p) {
    vec3 q = lot(p);
    float d = box(q, HALF);
    float cut = -cuts(q);
    vec4 m = cut > d ? vec4(cut, CUT_COLOR) : vec4(d, WALL_COLOR);
    return m.x <= p.z ? m : vec4(p.z, GROUND_COLOR);
}

// demos/city.json written by hand, for the benchmark "generated code against hand-written
// code" (bench/handwritten.py). It is the lecture's building pseudo-code ("Cutting with Booleans"
// to "Repeating the Space", walked through in docs/building.md) typed out the way
// a graphics programmer would for this one scene: the city's numbers as constants, one
// function per step of the lecture, no uniform block, no code for cases the city does not have.
// The slips in that pseudo-code are read as docs/building.md reads them (exact box,
// centred clamped cells, windows on all four facades), since the picture must be the demo's.
//
// It must render the same image as the generated shader: bench/handwritten.py and
// tests/test_bench.py compare the two. Edit demos/city.json and this file together.
//
// Z is up, metres. Every house has walls and slabs 0.3 m thick.

// The neighbour cells measured per point. The city repeats along X and Y only, so the cells
// that can hold the nearest house are the point's own and its neighbours across the nearer
// cell border on X and on Y: 2 x 2 = 4. The generated code loops over 2 x 2 x 2 = 8 (the
// repeat_neighbors node does not know that Z is not repeated); bench/handwritten.py builds a
// second variant with `#define CITY_CELLS 8` to separate that from everything else.
#ifndef CITY_CELLS
#define CITY_CELLS 4
#endif

const float BLOCK = 34.0;      // pos.xy = frac(pos.xy): one block every 34 m, 10 m streets
const float CUT = 0.6;         // a window reaches this far either side of the facade plane:
                               // through the 0.3 m wall and as far again into the room

// One house: Box(pos) and the numbers its cuts need, worked out from the demo's
// artist parameters (sdf_nodes/nodes/building.py does the same sums on the CPU).
struct House {
    vec3 centre;    // the box's centre: footprint centre, half the height above the pavement
    vec3 halfSize;  // width/2, depth/2, (storeys x storey height + 0.3 m roof slab)/2
    vec3 room;      // one storey's hollow: 0.3 m inside the walls, between 0.3 m slabs
    float storey;   // floor to floor: the pitch of the window rows and of the rooms
    float storeys;
    vec2 columns;   // windows per storey on the facades facing +-Y (along X), +-X (along Y)
    vec2 pitch;     // their spacing: (facade - wall) / windows
    vec3 window;    // the opening: half width, half height, rise of the arch (0: square top)
    float hole;     // radius of the stairwell through the floors; 0 for none
    vec3 wallColor;
    vec3 cutColor;  // window reveals, rooms, slab edges
};

// Brick, 6 storeys of 3.2 m, 10 x 10 m, 3 x 3 semicircular-topped windows of 1.2 x 1.9 m.
const House BRICK = House(vec3(-6.0, -6.0, 9.9), vec3(5.0, 5.0, 9.75), vec3(4.7, 4.7, 1.45),
    3.2, 6.0, vec2(3.0, 3.0), vec2(9.7 / 3.0, 9.7 / 3.0), vec3(0.6, 0.95, 0.6), 0.0,
    vec3(0.62, 0.33, 0.25), vec3(0.16, 0.14, 0.13));
// Stone, 3 storeys of 3.6 m, 10 x 9 m, 4 x 3 segmental arches (rise half the half width).
const House STONE = House(vec3(6.0, -6.5, 5.7), vec3(5.0, 4.5, 5.55), vec3(4.7, 4.2, 1.65),
    3.6, 3.0, vec2(4.0, 3.0), vec2(9.7 / 4.0, 8.7 / 3.0), vec3(0.55, 1.1, 0.275), 0.0,
    vec3(0.78, 0.72, 0.6), vec3(0.18, 0.16, 0.14));
// Concrete, 10 storeys of 3 m, 9 x 10 m, 3 x 4 square-topped windows of 1.4 x 1.7 m.
const House CONCRETE = House(vec3(-6.5, 6.0, 15.3), vec3(4.5, 5.0, 15.15), vec3(4.2, 4.7, 1.35),
    3.0, 10.0, vec2(3.0, 4.0), vec2(8.7 / 3.0, 9.7 / 4.0), vec3(0.7, 0.85, 0.0), 0.0,
    vec3(0.6, 0.62, 0.65), vec3(0.12, 0.14, 0.17));
// Ochre, 4 storeys of 3.3 m, 10 x 10 m, 4 x 4 semicircular tops, a 1 m stairwell.
const House OCHRE = House(vec3(6.0, 6.0, 6.9), vec3(5.0, 5.0, 6.75), vec3(4.7, 4.7, 1.5),
    3.3, 4.0, vec2(4.0, 4.0), vec2(9.7 / 4.0, 9.7 / 4.0), vec3(0.5, 0.9, 0.5), 1.0,
    vec3(0.8, 0.6, 0.35), vec3(0.2, 0.16, 0.12));

const vec3 PAVEMENT_CENTRE = vec3(0.0, 0.0, 0.075);
const vec3 PAVEMENT_HALF = vec3(12.0, 12.0, 0.075);
const vec3 PAVEMENT_COLOR = vec3(0.55, 0.55, 0.53);
const vec3 STREET_COLOR = vec3(0.16, 0.16, 0.17);

// Box(pos, size), mended: centred on the origin, and exact outside the edges (the lecture's
// max(a.x, a.y, a.z) is only a bound there, and steps slowly past them).
float box(vec3 p, vec3 size) {
    vec3 a = abs(p) - size;
    return length(max(a, vec3(0.0))) + min(max(a.x, max(a.y, a.z)), 0.0);
}

// fmod(pos * A, B) as one cell of n, spaced `pitch`, centred on 0, the cell index
// clamped so that nothing repeats past the last window or room.
float clampedCell(float x, float pitch, float n) {
    float first = 0.5 * (n - 1.0);
    return x - pitch * (clamp(floor(x / pitch + first + 0.5), 0.0, n - 1.0) - first);
}

// One opening in the facade plane (q across, up), centred. subD = max(c.y, c.x) is
// the row slab intersected with the column slab: the rectangle, measured exactly. Its arched
// top, min(subD, cylinder(c)), is the circle through both springing points and the crown; above
// the springing line only what is inside that circle is open.
float opening(vec2 q, vec3 w) {
    vec2 a = abs(q) - w.xy;
    float d = length(max(a, vec2(0.0))) + min(max(a.x, a.y), 0.0);
    if (w.z == 0.0) return d;                               // square top
    float r = (w.x * w.x + w.z * w.z) / (2.0 * w.z);        // radius from half width and rise
    float spring = w.y - w.z;                               // height of the springing line
    return max(d, min(q.y - spring, length(vec2(q.x, q.y - (w.y - r))) - r));
}

// The windows of one pair of opposite facades (subD for them): u along the facade, v up, n
// along its normal, the facade planes at n = +-facade. Windows() limits the cut to CUT either
// side of the facade. An arched window is not symmetric top to bottom, so the sill of the row
// above can be nearer than this row's arch: measure the row across the nearer border too.
float windows(float u, float v, float n, float facade, float pitch, float columns, House h) {
    float cu = clampedCell(u, pitch, columns);
    float first = 0.5 * (h.storeys - 1.0);
    float row = clamp(floor(v / h.storey + first + 0.5), 0.0, h.storeys - 1.0);
    float cv = v - h.storey * (row - first);
    float other = clamp(row + (cv >= 0.0 ? 1.0 : -1.0), 0.0, h.storeys - 1.0);
    float cvOther = v - h.storey * (other - first);
    float profile = min(opening(vec2(cu, cv), h.window), opening(vec2(cu, cvOther), h.window));
    vec2 e = vec2(profile, abs(abs(n) - facade) - CUT);    // the opening, pushed through the wall
    return min(max(e.x, e.y), 0.0) + length(max(e, vec2(0.0)));
}

// "Combined Result" for one house, p relative to the house's centre. Returns the
// distance, and in y 1.0 where the nearest surface is one the cuts made (reveals, rooms).
vec2 house(vec3 p, House h) {
    float d = box(p, h.halfSize);                                          // d = Box(pos)
    float subD = min(windows(p.x, p.z, p.y, h.halfSize.y, h.pitch.x, h.columns.x, h),
                     windows(p.y, p.z, p.x, h.halfSize.x, h.pitch.y, h.columns.y, h));
    vec3 e = vec3(p.xy, clampedCell(p.z, h.storey, h.storeys));            // e = fmod(pos + N, M)
    float floorD = box(e, h.room);                                         // floorD = Box(e)
    if (h.hole > 0.0) {                                                    // floorD = min(floorD, holes())
        // the stairwell: from the lowest floor to the highest ceiling, so the ground slab
        // and the roof stay whole
        float top = 0.5 * (h.storeys - 1.0) * h.storey + h.room.z;
        floorD = min(floorD, max(length(p.xy) - h.hole, abs(p.z) - top));
    }
    float cut = -min(subD, floorD);
    return vec2(max(d, cut), cut > d ? 1.0 : 0.0);  // d = max(d, -subD); d = max(d, -floorD)
}

vec4 houseMaterial(vec3 p, House h) {
    vec2 d = house(p - h.centre, h);
    return vec4(d.x, d.y > 0.5 ? h.cutColor : h.wallColor);
}

// The nearer of two (distance, colour); the first on a tie.
vec4 nearer(vec4 a, vec4 b) {
    return a.x <= b.x ? a : b;
}

// pos.xy = frac(pos.xy), centred: the point in its own block (q), and the step to the
// neighbouring block across the nearer border on X and on Y.
vec2 blockPoint(vec2 p) {
    return p - BLOCK * floor(p / BLOCK + 0.5);
}

vec2 toNeighbour(vec2 q) {
    return vec2(q.x >= 0.0 ? -BLOCK : BLOCK, q.y >= 0.0 ? -BLOCK : BLOCK);
}

vec2 cellOffset(int i, vec2 step) {
    return step * vec2(float(i & 1), float((i >> 1) & 1));
}

float block(vec3 p) {
    float d = min(min(house(p - BRICK.centre, BRICK).x, house(p - STONE.centre, STONE).x),
                  min(house(p - CONCRETE.centre, CONCRETE).x, house(p - OCHRE.centre, OCHRE).x));
    return min(d, box(p - PAVEMENT_CENTRE, PAVEMENT_HALF));
}

vec4 blockMaterial(vec3 p) {
    vec4 m = nearer(nearer(houseMaterial(p, BRICK), houseMaterial(p, STONE)),
                    nearer(houseMaterial(p, CONCRETE), houseMaterial(p, OCHRE)));
    return nearer(m, vec4(box(p - PAVEMENT_CENTRE, PAVEMENT_HALF), PAVEMENT_COLOR));
}

float map(vec3 p) {
    vec2 q = blockPoint(p.xy);
    vec2 step = toNeighbour(q);
    float d = 1e20;
    for (int i = 0; i < CITY_CELLS; i++) d = min(d, block(vec3(q + cellOffset(i, step), p.z)));
    return min(d, p.z);                                    // the streets: the plane z = 0
}

vec4 mapMaterial(vec3 p) {
    vec2 q = blockPoint(p.xy);
    vec2 step = toNeighbour(q);
    vec4 m = vec4(1e20, 0.0, 0.0, 0.0);
    for (int i = 0; i < CITY_CELLS; i++) m = nearer(m, blockMaterial(vec3(q + cellOffset(i, step), p.z)));
    return nearer(m, vec4(p.z, STREET_COLOR));
}

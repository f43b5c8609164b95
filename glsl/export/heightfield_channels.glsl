// Heightfields in the Shadertoy export (glsl/export/exporters.py puts this before the scene code when the
// scene has a heightfield). A channel can only hold an image, and Shadertoy loads images as
// 8-bit textures: a 16-bit grid in one 8-bit channel would lose its low byte (terraces in the
// shading), so the export writes each grid as a PNG of 16-bit codes, the high byte in R and the
// low byte in G, over the values 0..1 (the export rescales the node's height and offset for
// grids outside that range). HF_TEXEL is what hfValue (heightfield.glsl) applies to a fetched
// texel. Rounding makes the bytes exact whatever the texture's float conversion, and the
// parameter is highp (Shadertoy's default float precision) because the texel is not: samplers
// default to lowp in GLSL ES, and a lowp product (fp16 on phones) would not hold 65535.
float hfDecodeTexel(vec4 c) {
    vec2 bytes = floor(c.rg * 255.0 + 0.5);
    return (bytes.x * 256.0 + bytes.y) / 65535.0;
}
#define HF_TEXEL(c) hfDecodeTexel(c)

// The cone and reach maps are computed from the grid (on the GPU, by the add-on), so they
// cannot be a Shadertoy input: the distance is the plain bound |gap| / sqrt(1 + L^2), and the
// export sets cone methods to `sphere` (plain sphere tracing of that bound).
#define HF_PLAIN_BOUND 1

// GLSL ES has no default float precision in fragment shaders, and mediump (as low as 16 bits)
// cannot march a ray: everything runs in highp, as the desktop renderer does in 32-bit floats.
// Samplers default to lowp, and a lookup returns the sampler's precision: heightfield grids
// and maps and mesh grids are 32-bit float textures, which lowp (8 to 10 bits on phones)
// would ruin. sampler3D has no default precision at all in GLSL ES 3.00.
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler3D;

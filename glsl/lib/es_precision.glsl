// GLSL ES has no default float precision in fragment shaders, and mediump (as low as 16 bits)
// cannot march a ray: everything runs in highp, as the desktop renderer does in 32-bit floats.
precision highp float;
precision highp int;

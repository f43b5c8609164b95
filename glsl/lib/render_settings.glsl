// The render settings that the shared sphere tracer (raymarch.glsl) reads, one line each.
// The renderer and the WebGL export set them as uniforms; the Shadertoy export, which has no
// custom uniforms, turns each `uniform TYPE NAME;` line into `const TYPE NAME = value;` with
// the scene's values (glsl/export.py), so keep them one declaration per line.

uniform int uMaxSteps;
uniform float uMaxDistance;
uniform float uEpsilon;
uniform int uEpsilonRelative;
uniform float uNear;
uniform float uOverRelax;      // omega (fixed) or its cap (auto); 1.0 is the seed's plain loop
uniform int uRelaxation;       // 0 fixed (Keinert et al. 2014), 1 auto (Balint and Valasek 2018)
uniform int uAo;
uniform int uAoSamples;
uniform float uAoStep;
uniform float uAoStrength;
uniform int uShadows;          // 0 off, 1 hard, 2 soft
uniform float uShadowSoftness;
uniform float uShadowMaxStep;   // longest step of a shadow feeler
uniform int uSamples;
uniform int uDebugView;        // 0 beauty, 1 steps, 2 depth, 3 normal, 4 ao
uniform vec3 uBackground;
uniform vec3 uSunDirection;    // toward the sun, normalised
uniform vec3 uSunColor;        // colour times strength
uniform vec3 uSkyColor;        // colour times strength
uniform float uDepthRange;     // depth view: the depth shown black

// The render settings that the shared sphere tracer (raymarch.glsl) reads, one line each.
// The renderer and the WebGL export set them as uniforms; the Shadertoy export, which has no
// custom uniforms, turns each `uniform TYPE NAME;` line into `const TYPE NAME = value;` with
// the scene's values (glsl/export/exporters.py), so keep them one declaration per line.

uniform int uMaxSteps;
uniform float uMaxDistance;
uniform float uEpsilon;
uniform int uEpsilonRelative;
uniform float uNear;
uniform float uOverRelax;      // omega (fixed) or its cap (auto); 1.0 is plain sphere tracing
uniform int uRelaxation;       // RENDER_RELAXATION_*: the settings' choices, defined before this file
uniform int uAo;
uniform int uAoSamples;
uniform float uAoStep;
uniform float uAoStrength;
uniform int uShadows;          // RENDER_SHADOWS_*
uniform float uShadowSoftness;
uniform float uShadowMaxStep;   // longest step of a shadow feeler
uniform int uSamples;
uniform int uDebugView;        // RENDER_VIEW_*
uniform vec3 uBackground;
uniform vec3 uSunDirection;    // toward the sun, normalised
uniform vec3 uSunColor;        // colour times strength
uniform vec3 uSkyColor;        // colour times strength
uniform float uDepthRange;     // depth view: the depth shown black
uniform float uLipschitzBelow; // below this the scene's distance is 1-Lipschitz: a sample bounds its neighbours (0: nowhere known)
uniform int uOccluders;        // how many boxes below hold every surface of the scene (0: not known)
uniform vec3 uOccluderLo[OCCLUDER_BOXES];  // their lower corners (+-1e30 where unbounded)
uniform vec3 uOccluderHi[OCCLUDER_BOXES];  // and upper corners
uniform float uOccluderScale[OCCLUDER_BOXES];  // outside its box, a part's distance is at least this times the box's,
uniform float uOccluderFloor[OCCLUDER_BOXES];  // or this (a repetition's bound of its far copies), the smaller

// Bake pass for colours: the scene's colour (mapMaterial().yzw, the rule the renderer shades
// with) at each point, here the centre of each baked triangle. The generated scene code (map and
// mapMaterial) is inserted before this file. Points come in an RGB float texture, one per texel.

uniform sampler2D uPoints;

layout(location = 0) out vec4 outColor;

void main() {
    vec3 p = texelFetch(uPoints, ivec2(gl_FragCoord.xy), 0).xyz;
    outColor = vec4(mapMaterial(p).yzw, 1.0);
}

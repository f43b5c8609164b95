// Shadertoy's entry point. Shadertoy supplies iResolution and iMouse (and declares the output
// and main() itself). Dragging orbits: iMouse.xy is the mouse while a button is down and
// abs(iMouse.zw) where the drag began; iMouse.z goes negative on release, and the view
// returns to the scene's camera.

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 orbit = vec2(0.0);
    if (iMouse.z > 0.0) orbit = orbitAngles((iMouse.xy - abs(iMouse.zw)) / iResolution.xy);
    setupCamera(iResolution.xy, orbit);
    fragColor = vec4(renderPixel(fragCoord), 1.0);
}

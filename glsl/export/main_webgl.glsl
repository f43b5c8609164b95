// The WebGL 2 entry point: the page sets uResolution to the canvas size and uDrag to the
// mouse drags so far, as fractions of the canvas (x right, y up); (0, 0) is the scene's camera.

uniform vec2 uResolution;
uniform vec2 uDrag;

out vec4 fragColor;

void main() {
    setupCamera(uResolution, orbitAngles(uDrag));
    fragColor = vec4(renderPixel(gl_FragCoord.xy), 1.0);
}

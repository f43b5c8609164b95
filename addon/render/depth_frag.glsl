// Writes the raymarched surface's depth so Blender's overlays (grid, gizmos, outlines) sit in
// front of or behind it. The renderer stores planar camera depth; projection holds the rows of
// the view's window matrix that map eye-space z to clip z and w: (P22, P23, P32, P33).
void main() {
    float d = texture(depthTexture, uv).r;
    if (d > 1e9) {
        gl_FragDepth = 1.0;
    } else {
        float ze = -d;
        float zc = projection.x * ze + projection.y;
        float wc = projection.z * ze + projection.w;
        gl_FragDepth = clamp(0.5 * (zc / wc) + 0.5, 0.0, 1.0);
    }
    fragColor = vec4(0.0);
}

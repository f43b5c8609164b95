// Blender's selection outline around the selected SDF objects' silhouettes: a pixel their rays
// missed that lies within `reach` texture pixels of one they hit takes the outline colour, at the depth
// of the nearest hit (so what stands in front of the object hides its outline too).
void main() {
    vec2 texel = 1.0 / vec2(textureSize(depthTexture, 0));
    if (texture(depthTexture, uv).r < 1e9) {
        discard;  // inside the silhouette
    }
    float nearest = 1e10;
    int r = int(reach);
    for (int dy = -r; dy <= r; dy++) {
        for (int dx = -r; dx <= r; dx++) {
            if (dx * dx + dy * dy > r * r) continue;
            float d = texture(depthTexture, uv + vec2(dx, dy) * texel).r;
            nearest = min(nearest, d);
        }
    }
    if (nearest > 1e9) {
        discard;
    }
    float ze = -nearest;
    float zc = projection.x * ze + projection.y;
    float wc = projection.z * ze + projection.w;
    gl_FragDepth = clamp(0.5 * (zc / wc) + 0.5, 0.0, 1.0);
    fragColor = outlineColor;
}

// Full-region triangle; uv covers the raymarched depth texture (uvScale: the part of a packed
// coarse picture that covers the region).
void main() {
    uv = (pos * 0.5 + 0.5) * uvScale;
    gl_Position = vec4(pos, 0.0, 1.0);
}

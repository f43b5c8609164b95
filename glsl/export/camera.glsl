// The exports' camera (WebGL 2 and Shadertoy): Blender's camera model evaluated per pixel from
// its parameters, so the view fits whatever canvas the browser gives it, as Blender fits a
// camera to any render resolution. glsl/render/camera.py computes the same camera as matrices for
// the renderer (main_renderer.glsl); for a canvas of the same size the rays are the same.
// Mouse orbits turn the camera about uCamPivot. Defines raymarch.glsl's cameraRay() and
// viewDepth(), and renderPixel() for the entry points. The uniforms below become constants in
// the Shadertoy export, like render_settings.glsl's: one declaration per line.

uniform vec3 uCamLocation;
uniform mat3 uCamRotation;     // camera -> world; columns: right, up, back (looks down -Z)
uniform vec3 uCamPivot;        // what mouse orbits turn around (the look-at point)
uniform int uCamOrtho;         // 0 perspective, 1 orthographic
uniform float uCamScale;       // sensor / lens, or ortho_scale: the extent of the fitted side
uniform int uCamFit;           // CAMERA_SENSOR_FIT_*: AUTO (the larger side), HORIZONTAL, VERTICAL
uniform vec2 uCamShift;        // shift_x, shift_y, in units of the fitted side
uniform vec2 uCamClip;         // clip_start, clip_end

// The camera of this frame: the scene's, turned by the orbit. Globals set once per pixel by
// setupCamera(), because cameraRay()'s signature is shared with the renderer.
vec2 camResolution;
vec3 camLocation;
mat3 camRotation;

// Rotation by angle (radians) about a unit axis (Rodrigues).
mat3 axisAngle(vec3 axis, float angle) {
    float c = cos(angle);
    float s = sin(angle);
    vec3 a = axis * (1.0 - c);
    return mat3(a.x * axis + vec3(c, s * axis.z, -s * axis.y),
                a.y * axis + vec3(-s * axis.z, c, s * axis.x),
                a.z * axis + vec3(s * axis.y, -s * axis.x, c));
}

// A mouse drag, as a fraction of the canvas (x right, y up), to orbit angles: a drag across
// the whole width turns the scene once around, one across the height half a turn. The scene
// follows the mouse as if grabbed: dragging right turns it right, dragging up tilts it up.
vec2 orbitAngles(vec2 drag) {
    return vec2(-6.283185307179586 * drag.x, 3.141592653589793 * drag.y);
}

// Yaw turns about the world's Z axis through the pivot; pitch about the camera's right axis,
// limited so the camera stops short of the poles instead of flipping over them.
void setupCamera(vec2 resolution, vec2 orbit) {
    camResolution = resolution;
    vec3 offset = uCamLocation - uCamPivot;
    float len = length(offset);
    float elevation = len > 0.0 ? asin(clamp(offset.z / len, -1.0, 1.0)) : 0.0;
    float pitch = clamp(orbit.y, elevation - 1.55, elevation + 1.55);
    mat3 yaw = axisAngle(vec3(0.0, 0.0, 1.0), orbit.x);
    vec3 right = yaw * uCamRotation[0];
    mat3 turn = axisAngle(normalize(right), pitch) * yaw;
    if (orbit == vec2(0.0)) turn = mat3(1.0);  // exactly the scene's camera
    camLocation = uCamPivot + turn * offset;
    camRotation = turn * uCamRotation;
}

// Blender's viewplane (BKE_camera_params_compute_viewplane): a pixel position to a point on
// the image plane at distance 1 (perspective) or to camera-space x, y (orthographic).
vec2 imagePlane(vec2 pixel) {
    bool horizontal = uCamFit == CAMERA_SENSOR_FIT_HORIZONTAL
        || (uCamFit == CAMERA_SENSOR_FIT_AUTO && camResolution.x >= camResolution.y);
    float viewfac = horizontal ? camResolution.x : camResolution.y;
    return ((pixel - 0.5 * camResolution) / viewfac + uCamShift) * uCamScale;
}

// Rays start on the near clipping plane and end on the far one, as the renderer's do.
Ray cameraRay(vec2 pixel) {
    vec2 q = imagePlane(pixel);
    Ray r;
    float span;
    if (uCamOrtho != 0) {
        r.dir = camRotation * vec3(0.0, 0.0, -1.0);
        r.origin = camLocation + camRotation * vec3(q, -uCamClip.x);
        span = uCamClip.y - uCamClip.x;
    } else {
        vec3 v = vec3(q, -1.0);
        r.dir = camRotation * normalize(v);
        r.origin = camLocation + camRotation * (v * uCamClip.x);
        span = (uCamClip.y - uCamClip.x) * length(v);
    }
    r.origin += r.dir * uNear;
    r.tMax = min(span - uNear, uMaxDistance);
    return r;
}

float viewDepth(vec3 p) {
    return dot(p - camLocation, -camRotation[2]);
}

// The sRGB transfer function: browsers and Shadertoy show the values written as sRGB.
vec3 linearToSrgb(vec3 c) {
    c = max(c, vec3(0.0));
    vec3 low = c * 12.92;
    vec3 high = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(high, low, lessThanEqual(c, vec3(0.0031308)));  // a select: no NaN from pow leaks
}

// The display colour of the pixel at fragCoord: the renderer's samples averaged, then
// sRGB-encoded for the beauty view (debug views are display values already).
vec3 renderPixel(vec2 fragCoord) {
    vec2 base = floor(fragCoord);
    vec3 color = vec3(0.0);
    for (int k = 0; k < uSamples; k++) color += shade(base + sampleOffset(k)).color;
    color /= float(max(uSamples, 1));
    return uDebugView == RENDER_VIEW_BEAUTY ? linearToSrgb(color) : color;
}

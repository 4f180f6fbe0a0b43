// From a view-space ray to the screen-space ray of trace.glsl. Needs u_proj, u_near, u_size.
// Near-plane clipping happens in view space, BEFORE projection: a ray towards the camera is cut
// where it would reach the near plane, so nothing behind the eye is ever projected.
#ifndef SSR_SETUP_GLSL
#define SSR_SETUP_GLSL

vec3 to_screen(vec3 p) {  // view-space point (in front of the camera) -> (x_px, y_px, 1/depth)
    vec4 c = u_proj * vec4(p, 1.0);
    float w = max(c.w, 1e-30);
    return vec3((c.xy / w * 0.5 + 0.5) * vec2(u_size), 1.0 / w);
}

// The part of the screen segment a -> b inside the screen rectangle [0, W] x [0, H] (slab
// clipping; 1/depth interpolates linearly, so a and b keep their depths). An origin off the
// screen (the start offset can push an edge pixel's just past the frame) moves to where the
// segment enters it, into the pixel there: that pixel counts as the origin's and is never
// tested, and the walk starts on the screen instead of ending at once in the first pixel
// after the origin's. False, a and b as they were: the segment never enters the screen.
// An origin on the screen is left bit for bit as it was; only the end is cut.
bool clip_to_screen(inout vec3 a, inout vec3 b) {
    vec2 d = b.xy - a.xy;
    vec2 lim = vec2(u_size);
    float t0 = 0.0, t1 = 1.0;
    for (int i = 0; i < 2; i++) {
        if (d[i] > 1e-12) {
            t0 = max(t0, -a[i] / d[i]);
            t1 = min(t1, (lim[i] - a[i]) / d[i]);
        } else if (d[i] < -1e-12) {
            t0 = max(t0, (lim[i] - a[i]) / d[i]);
            t1 = min(t1, -a[i] / d[i]);
        } else if (a[i] < 0.0 || a[i] > lim[i]) {
            return false;  // parallel to this side and outside it
        }
    }
    vec3 end = a + clamp(t1, 0.0, 1.0) * (b - a);
    if (t0 > 0.0) {
        if (!(t0 < t1)) return false;
        vec3 entry = a + t0 * (b - a);
        // on the side it entered through, in the pixel inside it (the largest float below W
        // is in column W - 1), whatever the rounding of the entry point
        vec2 last = uintBitsToFloat(floatBitsToUint(lim) - 1u);
        entry.xy = clamp(entry.xy, vec2(0.0), last);
        a = entry;
    }
    b = end;
    return true;
}

// False when nothing of the ray lies in front of the near plane.
bool view_ray(vec3 origin, vec3 dir, float max_distance, out SRay r) {
    float zlim = -u_near * 1.001;
    float len = max_distance;
    r = make_ray(vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0));
    if (!(origin.z < zlim)) return false;
    if (dir.z > 1e-12) len = min(len, (zlim - origin.z) / dir.z);
    if (!(len > 0.0)) return false;
    vec3 a = to_screen(origin), b = to_screen(origin + len * dir);
    if (!clip_to_screen(a, b)) b = a;  // never on the screen: a miss that visits no pixel
    r = make_ray(a, b);
    return true;
}

#endif

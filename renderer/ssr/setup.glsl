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

// Cut the screen segment a -> b at the screen rectangle (1/depth interpolates linearly).
vec3 clip_to_screen(vec3 a, vec3 b) {
    vec2 d = b.xy - a.xy;
    float t = 1.0;
    vec2 lim = vec2(u_size);
    for (int i = 0; i < 2; i++) {
        if (d[i] > 1e-12) t = min(t, (lim[i] - a[i]) / d[i]);
        else if (d[i] < -1e-12) t = min(t, -a[i] / d[i]);
    }
    return a + clamp(t, 0.0, 1.0) * (b - a);
}

// False when nothing of the ray lies in front of the near plane.
bool view_ray(vec3 origin, vec3 dir, float max_distance, out SRay r) {
    float zlim = -u_near * 1.001;
    float len = max_distance;
    r = make_ray(vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0));
    if (!(origin.z < zlim)) return false;
    if (dir.z > 1e-12) len = min(len, (zlim - origin.z) / dir.z);
    if (!(len > 0.0)) return false;
    vec3 a = to_screen(origin);
    r = make_ray(a, clip_to_screen(a, to_screen(origin + len * dir)));
    return true;
}

#endif

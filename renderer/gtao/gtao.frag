// GTAO (Jimenez et al. 2016): per pixel, `u_slices` planes through the view vector; in each, the
// highest horizon on either side among depth-buffer points within r, then the cosine-weighted
// visibility between the two horizons in closed form. The quantity is the ground truth's `ao`
// (the cosine-weighted fraction of directions with no hit within r) under the height-field
// assumption (everything behind the depth buffer is solid, unless the thickness heuristic
// lowers a horizon again).
#include "common/bsdf.glsl"
#include "common/screen.glsl"

uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform int u_slices;
uniform float u_falloff;          // fade-out width at r, fraction of r (0: hard cut at r)
uniform float u_thickness_blend;  // 0: horizons only rise; > 0: a lower sample pulls it back
uniform int u_bent_normals;
layout(location = 0) out vec4 o_ao;
layout(location = 1) out vec4 o_bent;

// The surface point seen through screen point x (pixels, continuous), false over the
// background. Inside a surface, the view ray through x meets the tangent plane of the pixel x
// falls in: taking that pixel's centre instead would put the sample off the slice plane, and a
// plane's own points would then raise its horizon. At an edge (the neighbour towards x is not
// on the same plane) the plane may not reach x, and extending it, on a grazing face a long way,
// would invent an occluder: there the pixel's centre is used.
bool fetch(vec2 x, out vec3 s) {
    ivec2 q = ivec2(floor(x));
    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, ivec2(u_size)))) return false;
    vec4 nq = texelFetch(u_normal, q, 0);
    if (nq.w < 0.5) return false;
    vec3 c = texelFetch(u_position, q, 0).xyz;
    s = c;
    ivec2 q2 = q + ivec2(round(2.0 * (x - vec2(q) - 0.5)));
    if (q2 != q) {
        if (any(lessThan(q2, ivec2(0))) || any(greaterThanEqual(q2, ivec2(u_size)))) return true;
        vec4 n2 = texelFetch(u_normal, q2, 0);
        vec3 c2 = texelFetch(u_position, q2, 0).xyz;
        bool same = n2.w > 0.5 && dot(nq.xyz, n2.xyz) > GTAO_SAME_NORMAL_COS
                    && abs(dot(nq.xyz, c2 - c)) < GTAO_SAME_PLANE * (-c.z);
        if (!same) return true;
    }
    vec2 ndc = x / u_size * 2.0 - 1.0;
    vec3 ray = vec3(ndc.x / u_proj[0][0], ndc.y / u_proj[1][1], -1.0);
    float den = dot(nq.xyz, ray);
    if (abs(den) > 1e-3 * length(ray)) s = ray * (dot(nq.xyz, c) / den);
    return true;
}

float acos_safe(float x) { return acos(clamp(x, -1.0, 1.0)); }

// A sample's horizon cosine about the view vector v, faded to the side's lowest horizon `low`
// by its falloff weight w (0 beyond r: it does not count).
float horizon(vec3 d, vec3 v, float depth, float low, out float w) {
    float len = length(d);
    if (len <= 1e-6 * depth) { w = 0.0; return low; }
    w = u_falloff > 0.0 ? clamp((u_radius - len) / (u_falloff * u_radius), 0.0, 1.0)
                        : float(len <= u_radius);
    return mix(low, dot(d / len, v), w);
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 nrm = texelFetch(u_normal, px, 0);
    if (nrm.w < 0.5) { o_ao = vec4(0.0); o_bent = vec4(0.0); return; }
    vec3 p = texelFetch(u_position, px, 0).xyz;
    vec3 n = normalize(nrm.xyz);
    vec3 v = normalize(-p);
    if (dot(n, v) < 0.0) n = -n;   // the side the camera sees (the ground truth does the same)
    float depth = -p.z;
    // Every point within r of p is at depth >= depth - r: its screen offset is at most this.
    float f = u_proj[1][1] * 0.5 * u_size.y;
    float reach_px = u_radius * f / max(depth - u_radius, 1e-4 * depth);
    reach_px = min(reach_px, length(u_size));
    uint pix = uint(px.y) * uint(u_size.x) + uint(px.x);
    float slice_jitter = hash01(pix * 3u + u_seed * 7919u);
    float step_jitter = hash01(pix * 3u + 1u + u_seed * 7919u);
    float visibility = 0.0;
    vec3 bent = vec3(0.0);
    vec3 e1 = normalize(cross(v, abs(v.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
    vec3 e2 = cross(v, e1);
    for (int k = 0; k < u_slices; ++k) {
        // Slices uniform in angle about v (the measure the inner integral assumes), not in
        // screen angle: off the image centre the two differ, and an open plane would then not
        // integrate to 1. The slice's screen line is where its plane (through the eye) projects.
        float psi = M_PI * (float(k) + slice_jitter) / float(u_slices);
        vec3 ortho = cos(psi) * e1 + sin(psi) * e2;
        vec2 line = vec2(-ortho.x * p.z + p.x * ortho.z, -ortho.y * p.z + p.y * ortho.z);
        if (dot(line, line) < 1e-24) continue;
        vec3 dir = vec3(normalize(line), 0.0);
        vec3 axis = normalize(cross(ortho, v));
        vec3 np = n - axis * dot(n, axis);
        float np_len = length(np);
        if (np_len < 1e-6) continue;   // the normal is the slice's axis: no visible arc
        float cos_n = clamp(dot(np, v) / np_len, 0.0, 1.0);
        float gamma = sign(dot(ortho, np)) * acos_safe(cos_n);
        // horizon cosines on the +dir side (0) and the -dir side (1), starting at the hemisphere
        float low0 = cos(gamma + 0.5 * M_PI), low1 = cos(gamma - 0.5 * M_PI);
        float h0 = low0, h1 = low1;
        for (int side = 0; side < 2; ++side) {
            float sgn = side == 0 ? 1.0 : -1.0;
            float low = side == 0 ? low0 : low1;
            float h = low;
            float t_in = -1.0;   // the last step whose point was within r
            for (int j = 0; j < u_steps; ++j) {
                float t = max(reach_px * (float(j) + step_jitter) / float(u_steps), 1.0);
                vec2 x = gl_FragCoord.xy + sgn * dir.xy * t;
                if (ivec2(floor(x)) == px) continue;
                vec3 s;
                if (!fetch(x, s)) { t_in = -1.0; continue; }
                float w;
                float c = horizon(s - p, v, depth, low, w);
                if (w > 0.0) {
                    h = c > h ? c : mix(h, c, u_thickness_blend);
                    t_in = t;
                    continue;
                }
                // Leaving r between two steps: on a surface the highest point within r is on
                // that boundary, which the steps straddle; bisect for it.
                if (t_in > 0.0) {
                    float lo = t_in, hi = t;
                    for (int b = 0; b < GTAO_BISECT; ++b) {
                        float mid = 0.5 * (lo + hi);
                        vec3 sm;
                        if (!fetch(gl_FragCoord.xy + sgn * dir.xy * mid, sm)) { hi = mid; continue; }
                        float cm = horizon(sm - p, v, depth, low, w);
                        if (w > 0.0) { h = max(h, cm); lo = mid; } else { hi = mid; }
                    }
                }
                t_in = -1.0;
            }
            if (side == 0) h0 = h; else h1 = h;
        }
        // angles from the view vector: side 1 negative, side 0 positive, clamped to the
        // hemisphere about the projected normal
        float a0 = -acos_safe(h1), a1 = acos_safe(h0);
        a0 = gamma + max(a0 - gamma, -0.5 * M_PI);
        a1 = gamma + min(a1 - gamma, 0.5 * M_PI);
        float sin_g = sin(gamma);
        float arc0 = (cos_n + 2.0 * a0 * sin_g - cos(2.0 * a0 - gamma)) * 0.25;
        float arc1 = (cos_n + 2.0 * a1 * sin_g - cos(2.0 * a1 - gamma)) * 0.25;
        visibility += np_len * (arc0 + arc1);
        if (u_bent_normals != 0) {
            // the mean unoccluded direction within the slice, cosine-weighted (Jimenez 2016):
            // in the slice's own frame (ortho, v), then back to view space
            float t0 = (6.0 * sin(a0 - gamma) - sin(3.0 * a0 - gamma) + 6.0 * sin(a1 - gamma)
                        - sin(3.0 * a1 - gamma) + 16.0 * sin(gamma)
                        - 3.0 * (sin(a0 + gamma) + sin(a1 + gamma))) / 12.0;
            float t1 = (-cos(3.0 * a0 - gamma) - cos(3.0 * a1 - gamma) + 8.0 * cos(gamma)
                        - 3.0 * (cos(a0 + gamma) + cos(a1 + gamma))) / 12.0;
            bent += np_len * (ortho * t0 + v * t1);
        }
    }
    float ao = clamp(visibility / float(max(u_slices, 1)), 0.0, 1.0);
    o_ao = vec4(ao, ao, ao, 1.0);
    vec3 b = length(bent) > 1e-12 ? normalize(bent) : n;
    o_bent = vec4(u_bent_normals != 0 ? b : vec3(0.0), 1.0);
}

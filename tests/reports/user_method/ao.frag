// A user's AO written only against the documented interface (tests/reports/test_user_method.py):
// cosine-weighted directions marched in view space within r, depth-compared on screen.
#include "common/ssgi_method.glsl"
uniform int u_samples;
uniform float u_radius;

// A seeded integer hash (PCG) to [0, 1).
float hash(uint v) {
    v = v * 747796405u + 2891336453u;
    v = ((v >> ((v >> 28u) + 4u)) ^ v) * 277803737u;
    return float((v >> 22u) ^ v) / 4294967296.0;
}

void main() {
    ivec2 px = ssgi_pixel();
    vec4 n4 = texelFetch(u_normal, px, 0);
    if (n4.w < 0.5) { o_output = vec4(0.0); return; }
    vec3 p = texelFetch(u_position, px, 0).xyz;
    vec3 n = normalize(n4.xyz);
    if (dot(n, -p) < 0.0) n = -n;
    vec3 t = normalize(abs(n.x) > 0.5 ? cross(n, vec3(0, 1, 0)) : cross(n, vec3(1, 0, 0)));
    vec3 b = cross(n, t);
    uint seed = uint(px.y * u_size.x + px.x) * 9781u;
    float open = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        float u1 = hash(seed + uint(i) * 2u), u2 = hash(seed + uint(i) * 2u + 1u);
        float r = sqrt(u1), phi = 2.0 * SSGI_PI * u2;
        vec3 d = t * r * cos(phi) + b * r * sin(phi) + n * sqrt(1.0 - u1);
        bool hit = false;
        for (int s = 1; s <= 8 && !hit; ++s) {
            vec3 q = p + d * (u_radius * float(s) / 8.0);
            ivec2 qp = ssgi_project(q);
            if (qp.x < 0) break;
            float depth = texelFetch(u_position, qp, 0).w;
            hit = -q.z > depth + 1e-3 * depth && -q.z < depth + u_radius;
        }
        open += hit ? 0.0 : 1.0;
    }
    float ao = open / float(u_samples);
    o_output = vec4(ao, ao, ao, 1.0);
}

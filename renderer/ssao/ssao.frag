// SSAO: the cosine-weighted fraction of hemisphere directions not occluded within the radius,
// the quantity the ground truth's `ao` component estimates.
#include "common/bsdf.glsl"
#include "common/screen.glsl"

uniform sampler2D u_position;
uniform sampler2D u_normal;
layout(location = 0) out vec4 o_ao;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 nrm = texelFetch(u_normal, px, 0);
    if (nrm.w < 0.5) { o_ao = vec4(0.0); return; }  // background: 0, like the ground truth
    vec3 p = texelFetch(u_position, px, 0).xyz;
    vec3 n = normalize(nrm.xyz);
    if (dot(n, -p) < 0.0) n = -n;   // the side the camera sees (the ground truth does the same)
    mat3 frame = basis_from_normal(n);
    uint pix = uint(px.y) * uint(u_size.x) + uint(px.x);
    vec2 shift = vec2(hash01(pix * 3u + u_seed * 7919u), hash01(pix * 3u + 1u + u_seed * 7919u));
    float open = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        vec2 u = fract(u_sequence[i] + shift);
        vec3 d = frame * cosine_hemisphere(u);
        float jitter = 1.0 - hash01(pix * 131u + uint(i) * 977u + u_seed * 15485863u);
        ivec2 hit;
        open += 1.0 - float(march(u_position, u_normal, p, n, d, jitter, hit));
    }
    float ao = open / float(max(u_samples, 1));
    o_ao = vec4(ao, ao, ao, 1.0);
}

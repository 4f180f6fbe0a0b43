// Edge-aware box blur of 1 or 2 screen-space estimates (SSAO's ao, SSDO's two terms): a tap
// counts only if it is covered, on the same surface (normals within BLUR_NORMAL_COS) and near the
// centre pixel's tangent plane (within BLUR_PLANE of its depth). Averaging the (2r+1)^2 pixels'
// independent rotations divides the per-pixel Monte-Carlo variance, without mixing surfaces.
uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_src0;
uniform sampler2D u_src1;
uniform int u_radius;
layout(location = 0) out vec4 o_dst0;
#if BLUR_TEXTURES > 1
layout(location = 1) out vec4 o_dst1;
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_position, 0);
    vec4 c0 = texelFetch(u_src0, px, 0);
#if BLUR_TEXTURES > 1
    vec4 c1 = texelFetch(u_src1, px, 0);
#endif
    vec4 nrm = texelFetch(u_normal, px, 0);
    if (nrm.w < 0.5 || u_radius <= 0) {
        o_dst0 = c0;
#if BLUR_TEXTURES > 1
        o_dst1 = c1;
#endif
        return;
    }
    vec4 p = texelFetch(u_position, px, 0);
    vec4 s0 = vec4(0.0);
#if BLUR_TEXTURES > 1
    vec4 s1 = vec4(0.0);
#endif
    float wsum = 0.0;
    for (int dy = -u_radius; dy <= u_radius; ++dy)
        for (int dx = -u_radius; dx <= u_radius; ++dx) {
            ivec2 q = px + ivec2(dx, dy);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
            vec4 nq = texelFetch(u_normal, q, 0);
            if (nq.w < 0.5 || dot(nq.xyz, nrm.xyz) < BLUR_NORMAL_COS) continue;
            vec3 pq = texelFetch(u_position, q, 0).xyz;
            if (abs(dot(pq - p.xyz, nrm.xyz)) > BLUR_PLANE * p.w) continue;
            s0 += texelFetch(u_src0, q, 0);
#if BLUR_TEXTURES > 1
            s1 += texelFetch(u_src1, q, 0);
#endif
            wsum += 1.0;
        }
    o_dst0 = wsum > 0.0 ? s0 / wsum : c0;
#if BLUR_TEXTURES > 1
    o_dst1 = wsum > 0.0 ? s1 / wsum : c1;
#endif
}

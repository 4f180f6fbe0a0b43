// Screen-space hemisphere sampling shared by SSAO and SSDO: seeded sample sets, per-pixel
// Cranley-Patterson rotation from an integer hash, and the occlusion march.
#ifndef SCREEN_GLSL
#define SCREEN_GLSL

uniform mat4 u_proj;
uniform vec2 u_size;
uniform float u_radius;
uniform float u_thickness;   // in units of the radius
uniform float u_bias;        // relative to the occluder's depth
uniform int u_samples;
uniform int u_steps;
uniform uint u_seed;
uniform vec2 u_sequence[MAX_SAMPLES];   // seeded (u1, u2) in [0, 1)^2, stratified

#include "common/random.glsl"

// The pixel a view-space point projects to, or (-1, -1) when it is off screen / behind.
ivec2 project_to_pixel(vec3 s) {
    vec4 c = u_proj * vec4(s, 1.0);
    if (c.w <= 1e-8) return ivec2(-1);
    vec2 ndc = c.xy / c.w;
    vec2 px = (ndc * 0.5 + 0.5) * u_size;
    if (any(lessThan(px, vec2(0.0))) || any(greaterThanEqual(px, u_size))) return ivec2(-1);
    return ivec2(px);
}

// March from p along unit direction d up to the radius. Returns 1 and the occluder's pixel when
// a sample point lies behind the visible surface (behind the tangent plane of the surface seen at
// its pixel, by less than the thickness); 0 when every sample is in front, off screen or over the
// background (unknown is treated as unoccluded). A caller that needs the occluder's texels reads
// them at the pixel: carrying them out of the loop cost SSDO more (a select per step) than
// reading them once per hit.
int march(sampler2D positions, sampler2D normals, vec3 p, vec3 n, vec3 d, float jitter,
          out ivec2 hit) {
    hit = ivec2(-1);
    for (int k = 0; k < u_steps; ++k) {
        float t = u_radius * (float(k) + jitter) / float(u_steps);
        vec3 s = p + d * t;
        ivec2 px = project_to_pixel(s);
        if (px.x < 0) return 0;
        vec4 nq = texelFetch(normals, px, 0);
        if (nq.w < 0.5) continue;
        vec4 q = texelFetch(positions, px, 0);
        // Behind means on the far side of the surface from the camera: a one-sided surface
        // seen from its back keeps a normal facing away (the G-buffer's `back`), and every
        // point in front of it had read as behind it (AO 0 before a wall seen from behind).
        vec3 nv = dot(nq.xyz, q.xyz) > 0.0 ? -nq.xyz : nq.xyz;
        float behind = -dot(s - q.xyz, nv);            // > 0: s is behind q's surface
        float depth_gap = -s.z - q.w;
        if (behind > u_bias * q.w && depth_gap < u_thickness * u_radius) {
            hit = px;
            return 1;
        }
    }
    return 0;
}

#endif

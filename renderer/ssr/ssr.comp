// Screen-space reflections: per pixel, `u_rays` BSDF samples of the glossy lobe (mirror: one
// delta ray; rough: GGX visible normals), each traced in screen space by the march or the
// min-Z walk (trace.glsl) and shaded with the hit pixel's diffuse direct light.
// Out: specular_indirect (radiance towards the camera), hit_mask (fraction of traced rays that
// hit), iterations (depth fetches summed over the pixel's rays: an exact integer).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
#include "common/bsdf.glsl"
#include "common/random.glsl"

// Units: renderer/ssr/pass_.py (u_hiz: trace.glsl, at SSR_HIZ_UNIT).
layout(binding = SSR_POSITION_UNIT) uniform sampler2D u_position;
layout(binding = SSR_NORMAL_UNIT) uniform sampler2D u_normal;
layout(binding = SSR_ALBEDO_UNIT) uniform sampler2D u_albedo;
layout(binding = SSR_MATERIAL_UNIT) uniform sampler2D u_material;
layout(binding = SSR_DIRECT_DIFFUSE_UNIT) uniform sampler2D u_direct_diffuse;
layout(rgba32f, binding = SSR_SPECULAR_IMAGE) writeonly uniform image2D o_specular;
layout(r32f, binding = SSR_HIT_IMAGE) writeonly uniform image2D o_hit;
layout(r32f, binding = SSR_ITERATIONS_IMAGE) writeonly uniform image2D o_iterations;
layout(rgba32f, binding = SSR_FIRST_HIT_IMAGE) writeonly uniform image2D o_first_hit;  // debug: ray 0 hit x, y, flag

uniform ivec2 u_size;
uniform int u_top;
uniform float u_thickness;
uniform float u_max_hit;       // depths beyond this are background: never hit
uniform mat4 u_proj;
uniform float u_near;
uniform float u_footprint;     // view-space size of one pixel at unit depth
uniform int u_rays;
uniform float u_max_distance;
uniform float u_start_offset;  // in pixel footprints at the origin's depth
uniform int u_stride;
uniform float u_jitter;
uniform int u_max_steps;
uniform int u_start_level;
uniform int u_max_iterations;
uniform float u_edge_fade;
uniform float u_distance_fade;
uniform int u_backface;
uniform uint u_seed;
#include "ssr/trace.glsl"
#include "ssr/setup.glsl"


float fade(float x, float width) {  // 0 at x <= 0, 1 at x >= width (smooth)
    return width > 0.0 ? smoothstep(0.0, 1.0, clamp(x / width, 0.0, 1.0)) : 1.0;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= u_size.x || px.y >= u_size.y) return;
    vec3 sum = vec3(0.0);
    float hits = 0.0, traced = 0.0, fetches = 0.0;
    vec4 first = vec4(-1.0, -1.0, 0.0, 0.0);

    vec4 pos = texelFetch(u_position, px, 0);
    vec4 nrm = texelFetch(u_normal, px, 0);
    vec4 mat = texelFetch(u_material, px, 0);
    int lobes = int(mat.y + 0.5);
    // The pixels traced (renderer/ssr/pass_.py's traced_pixels is the same test).
    bool glossy = nrm.w > 0.5 && (lobes & LOBE_GLOSSY) != 0 && mat.z < 0.5;
    vec3 p = pos.xyz, n = nrm.xyz;
    vec3 wo = normalize(-p + vec3(0.0, 0.0, 1e-30));
    mat3 B = basis_from_normal(n);
    vec3 wo_l = transpose(B) * wo;
    if (glossy && wo_l.z > 0.0) {
        Material m = materials[int(texelFetch(u_albedo, px, 0).w + 0.5)];
        int kind = material_kind(m);
        float alpha = mat.x;
        // Mitsuba raises a GGX alpha to MICROFACET_MIN_ALPHA, a lobe 0.006 degrees wide: at
        // any screen's footprint its rays all leave along the mirror direction, one ray's worth
        bool delta = alpha <= MICROFACET_MIN_ALPHA;
        int count = delta ? 1 : u_rays;
        uint seed = pcg_hash(uint(px.x) + pcg_hash(uint(px.y) + pcg_hash(u_seed)));
        vec3 origin = p + n * (u_start_offset * u_footprint * pos.w);
        for (int s = 0; s < count; s++) {
            vec2 u = vec2(u01(seed), u01(seed));
            float jitter = u01(seed) * u_jitter;
            vec3 mh = delta ? vec3(0.0, 0.0, 1.0) : ggx_sample_visible(wo_l, alpha, u);
            float cos_om = dot(wo_l, mh);
            vec3 wi_l = 2.0 * cos_om * mh - wo_l;
            if (wi_l.z <= 0.0 || cos_om <= 0.0) continue;  // sample below the surface: weight 0
            vec3 F = (kind == KIND_CONDUCTOR || kind == KIND_ROUGHCONDUCTOR)
                ? fresnel_conductor(cos_om, m.eta_kind.rgb, m.k_alpha.rgb)
                : vec3(fresnel_dielectric(cos_om, m.dielectric.x));
            vec3 weight = m.specular_flags.rgb * F * (delta ? 1.0 : ggx_g1(wi_l, mh, alpha));
            vec3 dir = B * wi_l;
            SRay r;
            if (!view_ray(origin, dir, u_max_distance, r)) continue;
#if SSR_TRACER == TRACER_HIZ
            Hit h = trace_hiz(r, u_start_level, u_max_iterations);
#else
            Hit h = trace_linear(r, u_stride, jitter, u_max_steps);
#endif
            if (traced == 0.0) first = vec4(vec2(h.cell), h.hit ? 1.0 : 0.0, 0.0);
            traced += 1.0;
            fetches += float(h.fetches);
            if (!h.hit) continue;
            vec3 nq = texelFetch(u_normal, h.cell, 0).xyz;
            if (u_backface != 0 && dot(nq, dir) > 0.0) continue;  // hit a back face
            vec3 q = texelFetch(u_position, h.cell, 0).xyz;
            vec2 e = (vec2(h.cell) + 0.5) / vec2(u_size);
            float edge = fade(min(min(e.x, 1.0 - e.x), min(e.y, 1.0 - e.y)), u_edge_fade);
            float dist = fade(u_max_distance - length(q - origin), u_distance_fade * u_max_distance);
            hits += 1.0;
            sum += weight * texelFetch(u_direct_diffuse, h.cell, 0).rgb * (edge * dist);
        }
        sum /= float(count);
        hits /= max(traced, 1.0);
    }
    imageStore(o_specular, px, vec4(sum, 1.0));
    imageStore(o_hit, px, vec4(hits));
    imageStore(o_iterations, px, vec4(fetches));
#if SSR_DEBUG
    imageStore(o_first_hit, px, first);
#endif
}

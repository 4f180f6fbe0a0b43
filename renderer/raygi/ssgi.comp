// Screen-space ray-traced diffuse GI: per diffuse pixel, `u_rays` cosine-distributed directions
// traced through the min-Z pyramid with SSR's walk (ssr/trace.glsl, shared), each hit shaded
// with the hit pixel's diffuse direct light: the sender model of the screen-bound layer.
// Each ray weighs its sender's light by the diffuse lobe's f_r cos / pdf for that direction (a
// miss contributes 0): what the ground truth's indirect1.diffuse integrates, restricted to the
// senders the screen holds. For a Lambertian lobe that weight is the albedo rho whatever the
// direction, and a diffuse material's pixel takes rho * mean(L_q) as it is; plastic's,
// roughplastic's and principled's diffuse lobes change with the light's direction (their
// interface transmits less towards grazing), so theirs is evaluated per ray (bsdf.glsl's
// eval, the direct pass's): rho * mean(L_q) there was biased wherever the light's direction
// and its strength are correlated.
// Out: indirect_diffuse, hit_mask (fraction of traced rays that hit), iterations (depth fetches
// summed over the pixel's rays), traced (rays traced: a ray that starts behind the near plane is
// not).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
#include "common/bsdf.glsl"
#include "common/random.glsl"

layout(binding = SSGI_POSITION_UNIT) uniform sampler2D u_position;
layout(binding = SSGI_NORMAL_UNIT) uniform sampler2D u_normal;
layout(binding = SSGI_ALBEDO_UNIT) uniform sampler2D u_albedo;
layout(binding = SSGI_MATERIAL_UNIT) uniform sampler2D u_material;
layout(binding = SSGI_DIRECT_DIFFUSE_UNIT) uniform sampler2D u_direct_diffuse;
layout(rgba32f, binding = SSGI_INDIRECT_IMAGE) writeonly uniform image2D o_indirect;
layout(r32f, binding = SSGI_HIT_IMAGE) writeonly uniform image2D o_hit;
layout(r32f, binding = SSGI_ITERATIONS_IMAGE) writeonly uniform image2D o_iterations;
layout(r32f, binding = SSGI_TRACED_IMAGE) writeonly uniform image2D o_traced;

uniform ivec2 u_size;
uniform int u_top;
uniform float u_thickness;
uniform float u_max_hit;
uniform mat4 u_proj;
uniform float u_near;
uniform float u_footprint;
uniform int u_rays;
uniform float u_max_distance;
uniform float u_start_offset;
uniform int u_start_level;
uniform int u_max_iterations;
uniform uint u_seed;
#include "ssr/trace.glsl"
#include "ssr/setup.glsl"


void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= u_size.x || px.y >= u_size.y) return;
    vec4 pos = texelFetch(u_position, px, 0);
    vec4 nrm = texelFetch(u_normal, px, 0);
    vec4 mat = texelFetch(u_material, px, 0);
    vec3 sum = vec3(0.0);
    float hits = 0.0, traced = 0.0, fetches = 0.0;
    // The pixels SSDO shades too: covered, seen from the front, with a diffuse lobe.
    if (nrm.w > 0.5 && mat.z < 0.5 && (int(mat.y + 0.5) & LOBE_DIFFUSE) != 0) {
        vec3 p = pos.xyz, n = normalize(nrm.xyz);
        vec4 alb = texelFetch(u_albedo, px, 0);
        Material m = materials[int(alb.w + 0.5)];
        mat3 B = basis_from_normal(n);
        vec3 wi = transpose(B) * normalize(-p);
        vec3 rho = diffuse_albedo(int(alb.w + 0.5), alb.rgb, mat, wi);
        bool lambert = lambertian(m);  // the same for every ray of the pixel
        uint seed = pcg_hash(uint(px.x) + pcg_hash(uint(px.y) + pcg_hash(u_seed)));
        vec3 origin = p + n * (u_start_offset * u_footprint * pos.w);
        // Stratified in the first dimension: rays per pixel cover the disk's radii evenly.
        for (int s = 0; s < u_rays; s++) {
            vec2 u = vec2((float(s) + u01(seed)) / float(u_rays), u01(seed));
            vec3 wo = cosine_hemisphere(u);
            vec3 dir = B * wo;
            SRay r;
            if (!view_ray(origin, dir, u_max_distance, r)) continue;
            Hit h = trace_hiz(r, u_start_level, u_max_iterations);
            traced += 1.0;
            fetches += float(h.fetches);
            if (!h.hit) continue;
            vec3 q = texelFetch(u_position, h.cell, 0).xyz;
            vec3 nq = texelFetch(u_normal, h.cell, 0).xyz;
            if (dot(nq, p - q) <= 0.0) continue;  // the sender's light leaves its front side
            hits += 1.0;
            vec3 lq = texelFetch(u_direct_diffuse, h.cell, 0).rgb;
            sum += lambert ? lq
                           : diffuse_cosine_weight(int(alb.w + 0.5), alb.rgb, mat, wi, wo) * lq;
        }
        sum = (lambert ? rho * sum : sum) / float(u_rays);
        hits /= max(traced, 1.0);
    }
    imageStore(o_indirect, px, vec4(sum, 1.0));
    imageStore(o_hit, px, vec4(hits));
    imageStore(o_iterations, px, vec4(fetches));
    imageStore(o_traced, px, vec4(traced));
}

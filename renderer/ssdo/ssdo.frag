// SSDO (Ritschel et al. 2009): the SSAO march; an occluded direction's pixel q sends its direct
// diffuse radiance back to p (one diffuse bounce), an unoccluded one takes environment light.
// Ritschel weighs every direction by the receiver's albedo rho: f_r cos / pdf of a Lambertian
// lobe under cosine-weighted sampling, whatever the direction. Plastic's, roughplastic's and
// principled's diffuse lobes change with it (their interface transmits less towards grazing),
// so theirs weigh each direction by its own f_r cos / pdf (bsdf.glsl's eval, as ray-traced SSGI
// does); rho * mean(L) there is biased wherever the light's direction and its strength are
// correlated. The environment regions' term stays rho E(n) / pi, the direct pass's model.
#include "common/bsdf.glsl"
#include "common/screen.glsl"
#include "common/environment.glsl"

uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_albedo;
uniform sampler2D u_material;
uniform sampler2D u_direct_diffuse;
uniform float u_min_distance;  // patch estimator: d^2 >= (u_min_distance * radius)^2
uniform int u_env_directions;  // SSDO_ENV_MODE == SSDO_ENV_REGIONS: the regions' count
layout(std430, binding = ENV_DIRECTION_BINDING) readonly buffer EnvDirections {
    vec4 env_directions[];     // per region: (view-space direction, 0), (irradiance, 0)
};

layout(location = 0) out vec4 o_indirect;
layout(location = 1) out vec4 o_environment;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 nrm = texelFetch(u_normal, px, 0);
    vec4 mat = texelFetch(u_material, px, 0);
    if (nrm.w < 0.5 || mat.z > 0.5 || (int(mat.y + 0.5) & LOBE_DIFFUSE) == 0) {
        o_indirect = vec4(0.0, 0.0, 0.0, 1.0);
        o_environment = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    vec3 p = texelFetch(u_position, px, 0).xyz;
    vec4 alb = texelFetch(u_albedo, px, 0);
    vec3 n = normalize(nrm.xyz);
    Material m = materials[int(alb.w + 0.5)];
    mat3 frame = basis_from_normal(n);
    vec3 wi = transpose(frame) * normalize(-p);
    // The diffuse lobe's reflectance: a Lambertian lobe's f_r cos / pdf for every cosine-weighted
    // direction (the other lobes weigh each direction by its own, below).
    vec3 rho = diffuse_albedo(int(alb.w + 0.5), alb.rgb, mat, wi);
    bool lambert = lambertian(m);  // rho weighs every direction alike
    uint pix = uint(px.y) * uint(u_size.x) + uint(px.x);
    vec2 shift = vec2(hash01(pix * 3u + u_seed * 7919u), hash01(pix * 3u + 1u + u_seed * 7919u));
    vec3 bounce = vec3(0.0);
    vec3 open = vec3(0.0);
    float patch_area = M_PI * u_radius * u_radius / float(max(u_samples, 1));
    for (int i = 0; i < u_samples; ++i) {
        vec2 u = fract(u_sequence[i] + shift);
        vec3 w = cosine_hemisphere(u);
        vec3 d = frame * w;
        float jitter = 1.0 - hash01(pix * 131u + uint(i) * 977u + u_seed * 15485863u);
        ivec2 hit;
        if (march(u_position, u_normal, p, n, d, jitter, hit) == 0) {
#if SSDO_ENV_MODE == SSDO_ENV_DIRECTIONS
            vec3 le = env_radiance(d);
            open += lambert ? le
                            : diffuse_cosine_weight(int(alb.w + 0.5), alb.rgb, mat, wi, w) * le;
#endif
            continue;
        }
        vec3 q = texelFetch(u_position, hit, 0).xyz;
        vec3 nq = texelFetch(u_normal, hit, 0).xyz;
        vec3 qp = p - q;
        float dist2 = dot(qp, qp);
#if SSDO_ESTIMATOR == ESTIMATOR_DIRECTION
        // The sender faces p (cos_s > 0: its sign needs no square root); (f_r cos / pdf) L_q
        // per direction (rho applied below for a Lambertian lobe), / N below. L_q is read only
        // for a sender that counts.
        if (dist2 > 1e-12 && dot(nq, qp) > 0.0) {
            vec3 lq = texelFetch(u_direct_diffuse, hit, 0).rgb;
            bounce += lambert ? lq
                              : diffuse_cosine_weight(int(alb.w + 0.5), alb.rgb, mat, wi, w) * lq;
        }
#else
        if (dist2 <= 1e-12) continue;
        float dist = sqrt(dist2);
        float cos_s = dot(nq, qp) / dist;            // the sender faces p
        if (cos_s <= 0.0) continue;
        vec3 lq = texelFetch(u_direct_diffuse, hit, 0).rgb;
        float cos_r = max(dot(n, -qp) / dist, 0.0);
        float md = u_min_distance * u_radius;
        if (lambert) {
            bounce += lq * (patch_area * cos_s * cos_r / max(dist2, md * md)) * INV_PI
                      * float(u_samples);       // undo the / N below
        } else {  // f_r cos_r towards q itself in place of rho cos_r / pi
            vec3 lobe = diffuse_lobe_cos(int(alb.w + 0.5), alb.rgb, mat, wi,
                                         transpose(frame) * (-qp / dist));
            bounce += lq * lobe * (patch_area * cos_s / max(dist2, md * md)) * float(u_samples);
        }
#endif
    }
    float inv_n = 1.0 / float(max(u_samples, 1));
    o_indirect = vec4((lambert ? rho * bounce : bounce) * inv_n, 1.0);
#if SSDO_ENV_MODE != SSDO_ENV_REGIONS
    o_environment = vec4((lambert ? rho * open : open) * inv_n, 1.0);
#else
    // The regions' visibility within r as a ratio on the exact irradiance.
    vec3 lit = vec3(0.0), all = vec3(0.0);
    for (int k = 0; k < u_env_directions; ++k) {
        vec3 d = env_directions[2 * k].xyz;
        float c = dot(n, d);
        if (c <= 0.0) continue;
        vec3 w = env_directions[2 * k + 1].rgb * c;
        float jitter = 1.0 - hash01(pix * 523u + uint(k) * 2654435u + u_seed * 40503u + 17u);
        ivec2 hit;
        float v = march(u_position, u_normal, p, n, d, jitter, hit) == 0 ? 1.0 : 0.0;
        lit += w * v;
        all += w;
    }
    vec3 ratio = mix(vec3(1.0), lit / max(all, vec3(1e-30)), greaterThan(all, vec3(0.0)));
    o_environment = vec4(rho * env_irradiance(n) * INV_PI * ratio, 1.0);
#endif
}

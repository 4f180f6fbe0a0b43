// Shadowed direct light + emission at every G-buffer pixel, with Mitsuba's BSDF formulas.
#include "common/bsdf.glsl"
#include "common/lights.glsl"
#include "common/environment.glsl"
#include "common/octahedral.glsl"

// GGX alpha over which a glossy lobe's environment light goes from the mirror direction to the
// regions' sum (env-interior's rough principled floor under a small sun, direct relMSE / mean
// bias: mirror only 0.0214 / -0.065, regions only 0.0207 / +0.020, 0.1..0.3 0.0172 / -0.011,
// 0.05..0.15 0.0188, 0.2..0.4 0.0180).
const vec2 REGION_LOBE_ALPHA = vec2(0.1, 0.3);
in vec2 v_uv;
uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_albedo;
uniform sampler2D u_material;
uniform sampler2D u_emission;
uniform sampler2D u_atlas;
uniform int u_light_count;
uniform mat3 u_view_to_world;
uniform vec2 u_tan_half;           // camera tan(fov_x / 2), tan(fov_y / 2)
uniform float u_normal_offset;     // texels
uniform float u_slope_bias;        // texels per unit tan(theta)
uniform float u_constant_bias;     // texels
uniform float u_pcf_radius;        // texels
uniform int u_pcf_taps;            // per axis
uniform int u_env_pcf_taps;        // per axis, environment lights

layout(location = 0) out vec4 o_direct;
layout(location = 1) out vec4 o_direct_diffuse;
layout(location = 2) out vec4 o_environment;
layout(location = 3) out vec4 o_environment_open;

// Bilinear PCF of the four texels around texel_pos. `ref` is the receiver's value at
// texel_pos, `grad` its change per texel across the tile (receiver-plane depth bias): each
// texel is compared with the receiver's plane where that texel's centre samples it, so a
// tilted receiver does not shadow itself and needs no slope-scaled bias.
float compare_bilinear(vec2 texel_pos, vec2 lo, vec2 hi, float ref, vec2 grad) {
    vec2 p = texel_pos - 0.5;
    vec2 f = floor(p);
    vec2 w = p - f;
    ivec2 i0 = ivec2(clamp(f, lo, hi));
    ivec2 i1 = ivec2(clamp(f + 1.0, lo, hi));
    float r = ref - dot(grad, w);  // at the centre of texel i0
    float a = texelFetch(u_atlas, ivec2(i0.x, i0.y), 0).r >= r ? 1.0 : 0.0;
    float b = texelFetch(u_atlas, ivec2(i1.x, i0.y), 0).r >= r + grad.x ? 1.0 : 0.0;
    float c = texelFetch(u_atlas, ivec2(i0.x, i1.y), 0).r >= r + grad.y ? 1.0 : 0.0;
    float d = texelFetch(u_atlas, ivec2(i1.x, i1.y), 0).r >= r + grad.x + grad.y ? 1.0 : 0.0;
    return mix(mix(a, b, w.x), mix(c, d, w.x), w.y);
}

// Fraction of the PCF footprint that sees the light (1 where no tile covers the point); n the
// shading normal, ng the facet's.
float visibility(Light l, vec3 p, vec3 n, vec3 ng, vec3 to_light, float depth, int taps) {
    int count = int(l.color_tiles.w + 0.5);
    if (count == 0) return 1.0;
    int first = int(l.dir_tile.w + 0.5);
    int k = first;
    int kind = int(l.pos_kind.w + 0.5);
#if LIGHT_PRESENT(LIGHT_DIRECTIONAL) || LIGHT_PRESENT(LIGHT_ENV_SAMPLE)
    if (kind == LIGHT_DIRECTIONAL || kind == LIGHT_ENV_SAMPLE) {
        k = first + count - 1;
        for (int j = 0; j < count; ++j) {
            if (depth <= tiles[first + j].params.z) { k = first + j; break; }
        }
    } else
#endif
#if LIGHT_PRESENT(LIGHT_POINT) || LIGHT_PRESENT(LIGHT_SPOT) || LIGHT_PRESENT(LIGHT_AREA_SAMPLE)
    if (count == 6) {
        vec3 d = u_view_to_world * (p - l.pos_kind.xyz);
        vec3 a = abs(d);
        int face = (a.x >= a.y && a.x >= a.z) ? (d.x > 0.0 ? 0 : 1)
                 : (a.y >= a.z ? (d.y > 0.0 ? 2 : 3) : (d.z > 0.0 ? 4 : 5));
        k = first + face;
    }
#else
    {}
#endif
    ShadowTile t = tiles[k];
    bool ortho = t.rect.w > 0.5;
    float cos_l = clamp(abs(dot(n, to_light)), 1e-4, 1.0);
    float sin_l = sqrt(max(1.0 - cos_l * cos_l, 0.0));
    vec3 lp0 = (t.to_light * vec4(p, 1.0)).xyz;
    float texel = ortho ? t.params.x : t.params.x * max(-lp0.z, 1e-6);
    // Environment regions: the receiver's plane (its facet's normal in light space) gives its
    // depth at every texel the lookup reads (receiver-plane depth bias), so neither normal
    // offset nor slope-scaled bias is needed, only the constant bias. Their coarse tiles'
    // offset and slope bias reached past occluders a few millimetres away: light leaked along
    // every wall-ceiling junction of env-interior and through its 15 cm walls. Delta lights
    // keep both: with their 3x3 PCF the plane extended under the wall at a floor-wall junction
    // darkens the floor there.
    bool plane = kind == LIGHT_ENV_SAMPLE;
    vec3 side = dot(n, to_light) >= 0.0 ? n : -n;
    vec3 po = plane ? p : p + side * (texel * u_normal_offset * sin_l);
    vec3 lp = (t.to_light * vec4(po, 1.0)).xyz;
    vec4 clip = t.proj * vec4(lp, 1.0);
    if (clip.w <= 0.0) return 1.0;
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    float dist = ortho ? -lp.z : length(lp);
    vec2 grad = vec2(0.0);
    // At least two float32 steps of the distance: a tile fitted to surfaces a millimetre
    // from the camera has texels of 1e-5 while the atlas holds distances of 400, one float32
    // step 6e-5 apart, and a bias in texels alone fell below the rounding of the stored and
    // recomputed distances (grazing's floor 1 mm under the camera: acne, mean bias -0.027).
    float bias = max(texel * u_constant_bias, DEPTH_ROUNDING_STEPS * FLOAT32_EPSILON * abs(dist));
    if (plane) {
        vec3 nl = mat3(t.to_light) * ng;
        // down to 0.6 degrees above the receiver's horizon (a cap of 0.1 left a convex sphere
        // shadowing itself by 0.7 % under the furnace's grazing regions)
        grad = nl.xy / max(abs(nl.z), 0.01) * texel;
    } else {
        bias += texel * u_slope_bias * min(sin_l / cos_l, 10.0);
    }
    float ref = dist - bias;
    vec2 atlas = vec2(textureSize(u_atlas, 0));
    float size = t.params.w;
    vec2 origin = t.rect.xy * atlas;
    vec2 lo = origin, hi = origin + size - 1.0;
    vec2 centre = origin + uv * size;
    if (taps <= 1) return compare_bilinear(centre, lo, hi, ref, grad);
    float sum = 0.0;
    float step = 2.0 * u_pcf_radius / float(taps - 1);
    for (int y = 0; y < taps; ++y)
        for (int x = 0; x < taps; ++x) {
            vec2 o = vec2(float(x), float(y)) * step - u_pcf_radius;
            sum += compare_bilinear(centre + o, lo, hi, ref + dot(grad, o), grad);
        }
    return sum / float(taps * taps);
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 nrm = texelFetch(u_normal, px, 0);
    if (nrm.w < 0.5) {  // background: the camera sees the environment (Mitsuba's direct too)
        vec2 ndc = gl_FragCoord.xy / vec2(textureSize(u_normal, 0)) * 2.0 - 1.0;
        vec3 l = u_env_kind == ENV_NONE ? vec3(0.0)
                 : env_radiance(normalize(vec3(ndc * u_tan_half, -1.0)));
        o_direct = vec4(l, 1.0);
        o_direct_diffuse = vec4(0.0);
        o_environment = vec4(l, 1.0);
        o_environment_open = vec4(l, 1.0);
        return;
    }
    vec4 pos = texelFetch(u_position, px, 0);
    vec4 alb = texelFetch(u_albedo, px, 0);
    vec4 mat = texelFetch(u_material, px, 0);
    vec3 emission = texelFetch(u_emission, px, 0).rgb;
    Material m = materials[int(alb.w + 0.5)];
    vec3 p = pos.xyz;
    vec3 n = normalize(nrm.xyz);
    vec3 ng = unpack_unit_vector(texelFetch(u_emission, px, 0).w);  // the facet's normal
    mat3 frame = basis_from_normal(n);
    mat3 to_local = transpose(frame);
    vec3 wi = to_local * normalize(-p);
    vec3 total = vec3(0.0), diffuse_total = vec3(0.0);
    // The environment lights' shadowed and unshadowed sums, per lobe (the shadow ratios).
    vec3 env_lit = vec3(0.0), env_all = vec3(0.0);
    vec3 glossy_lit = vec3(0.0), glossy_all = vec3(0.0);  // the regions' sums of the lobe
    for (int i = 0; i < u_light_count; ++i) {
        Light l = lights[i];
        int kind = int(l.pos_kind.w + 0.5);
        vec3 to_light, radiance_scale;
#if LIGHT_PRESENT(LIGHT_ENV_SAMPLE)
        if (kind == LIGHT_ENV_SAMPLE) {
            to_light = -l.dir_tile.xyz;
            vec3 wo = to_local * to_light;
            if (wo.z <= 0.0) continue;
            vec3 diff;
            vec3 f = bsdf_eval_cos(int(alb.w + 0.5), alb.rgb, mat, wi, wo, diff);
            vec3 e = l.color_tiles.rgb;
            float v = visibility(l, p, n, ng, to_light, pos.w, u_env_pcf_taps);
            env_lit += e * wo.z * v;
            env_all += e * wo.z;
            vec3 fg = max(f - diff, vec3(0.0)) * e;
            glossy_lit += fg * v;
            glossy_all += fg;
            continue;
        }
#endif
#if DELTA_LIGHTS_PRESENT
        if (kind == LIGHT_DIRECTIONAL) {
            to_light = -l.dir_tile.xyz;
            radiance_scale = l.color_tiles.rgb;
        } else {
            vec3 d = l.pos_kind.xyz - p;
            float d2 = max(dot(d, d), 1e-20);
            to_light = d * inversesqrt(d2);
            radiance_scale = l.color_tiles.rgb / d2;
#if LIGHT_PRESENT(LIGHT_SPOT)
            if (kind == LIGHT_SPOT) radiance_scale *= spot_falloff(l, -to_light);
#endif
#if LIGHT_PRESENT(LIGHT_AREA_SAMPLE)
            if (kind == LIGHT_AREA_SAMPLE) radiance_scale *= max(dot(l.dir_tile.xyz, -to_light), 0.0);
#endif
        }
        if (all(equal(radiance_scale, vec3(0.0)))) continue;
        vec3 wo = to_local * to_light;
        vec3 diff;
        vec3 f = bsdf_eval_cos(int(alb.w + 0.5), alb.rgb, mat, wi, wo, diff);
        if (all(equal(f, vec3(0.0)))) continue;
        float v = visibility(l, p, n, ng, to_light, pos.w, u_pcf_taps);
        total += f * radiance_scale * v;
        diffuse_total += diff * radiance_scale * v;
#endif
    }
    // Environment: the exact unshadowed term (exact where the hemisphere sees only the
    // environment, the furnace sphere) times the environment lights' shadow ratio. Diffuse:
    // reflectance * E(n) / pi; glossy lobes: their Fresnel reflectance times the radiance from
    // the mirror direction (exact for smooth conductors), going over to the regions' sum of the
    // lobe as it gets rougher (REGION_LOBE_ALPHA).
    // Without lights on this side (env_lights = 0, or none above the horizon) the ratio is 1.
    vec3 env = vec3(0.0), env_open = vec3(0.0), env_diffuse = vec3(0.0);
    if (u_env_kind != ENV_NONE) {
        vec3 v = normalize(-p);
        vec3 open_d = diffuse_albedo(int(alb.w + 0.5), alb.rgb, mat, wi) * env_irradiance(n) * INV_PI;
        vec3 open_g = glossy_albedo_approx(m, alb.rgb, mat, wi) * env_radiance(reflect(-v, n));
        vec3 ratio_d = mix(vec3(1.0), env_lit / max(env_all, vec3(1e-30)),
                           greaterThan(env_all, vec3(0.0)));
        float all_g = luminance(glossy_all);
        float ratio_g = all_g > 0.0 ? luminance(glossy_lit) / all_g : luminance(ratio_d);
        vec3 lit_g = open_g * ratio_g;
        // A rough lobe wider than the regions: the regions' own sum of the lobe (BSDF x region
        // energy, shadowed per region) holds a small sun's broad highlight that the mirror
        // direction misses.
        float w = all_g > 0.0 ? smoothstep(REGION_LOBE_ALPHA.x, REGION_LOBE_ALPHA.y, mat.x) : 0.0;
        open_g = mix(open_g, glossy_all, w);
        lit_g = mix(lit_g, glossy_lit, w);
        env_open = open_d + open_g;
        env_diffuse = open_d * ratio_d;
        env = env_diffuse + lit_g;
    }
    vec3 direct = emission + total + env;
    o_direct = vec4(direct, 1.0);
    o_direct_diffuse = vec4(diffuse_total + env_diffuse, 1.0);
    o_environment = vec4(env, 1.0);
    o_environment_open = vec4(env_open, 1.0);
}

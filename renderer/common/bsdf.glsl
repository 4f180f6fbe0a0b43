// BSDF formulas as Mitsuba 3 defines them (fresnel.h, microfacet.h, the BSDF plugins), in the
// local shading frame: n = +z, cos(theta) = v.z. Needs the MATERIAL_* / KIND_* defines from
// renderer/materials.py.
#ifndef BSDF_GLSL
#define BSDF_GLSL

#define M_PI 3.14159265358979323846
// The kinds of the bound table (renderer/materials.py kind_defines): the code of the others is
// left out. Without the define, every kind.
#ifndef MATERIAL_KINDS_PRESENT
#define MATERIAL_KINDS_PRESENT 0x7FFFFFFF
#endif
#define KIND_PRESENT(k) ((MATERIAL_KINDS_PRESENT & (1 << (k))) != 0)
#define INV_PI 0.31830988618379067154

struct Material {       // renderer/materials.py describes every field
    vec4 eta_kind;        // rgb conductor eta, w kind
    vec4 k_alpha;         // rgb conductor k, w constant GGX alpha
    vec4 specular_flags;  // rgb specular_reflectance, w flags
    vec4 dielectric;      // x plastic/principled eta, y fdr_int, z 1/eta^2
    vec4 colour;          // rgb constant diffuse reflectance / base_color, w roughness | weight
    vec4 extra;           // x metallic, y spec_tint, z w blendbsdf's nested rows
};

layout(std430, binding = MATERIAL_BINDING) readonly buffer MaterialTable {
    Material materials[];
};

#ifdef ROUGH_TABLE_BINDING
layout(std430, binding = ROUGH_TABLE_BINDING) readonly buffer RoughTable {
    float rough_transmittance[];  // per material ROUGH_TABLE_RES values of t(cos), cos in [0, 1]
};
#endif

#ifdef ROUGH_TABLE_BINDING
float rough_table(int index, float cos_theta) {
    float x = clamp(cos_theta, 0.0, 1.0) * float(ROUGH_TABLE_RES - 1);
    int i = min(int(x), ROUGH_TABLE_RES - 2);
    int base = index * ROUGH_TABLE_RES;
    return mix(rough_transmittance[base + i], rough_transmittance[base + i + 1], x - float(i));
}

// The cosine-weighted mean of t over the hemisphere, 2 * integral of t(mu) mu over [0, 1], of
// the table's piecewise-linear t exactly: the share of a uniform radiance a rough interface
// lets out.
float rough_mean(int index) {
    float h = 1.0 / float(ROUGH_TABLE_RES - 1), sum = 0.0;
    int base = index * ROUGH_TABLE_RES;
    for (int k = 0; k < ROUGH_TABLE_RES - 1; ++k) {
        float t0 = rough_transmittance[base + k], t1 = rough_transmittance[base + k + 1];
        sum += float(k) * h * 0.5 * (t0 + t1) + h * (t0 / 6.0 + t1 / 3.0);
    }
    return 2.0 * h * sum;
}
#endif

int material_kind(Material m) { return int(m.eta_kind.w + 0.5); }
int material_flags(Material m) { return int(m.specular_flags.w + 0.5); }
// What a pass without the G-buffer's material.w takes for it: the constant (or a bitmap's
// mean) principled metallic or blend weight.
float table_extra(Material m) {
    return material_kind(m) == KIND_PRINCIPLED ? m.extra.x : m.colour.w;
}
// By kind alone: a blendbsdf has the lobes of its nested BSDFs (material_lobes).
bool has_diffuse_lobe(int kind) {
    return kind == KIND_DIFFUSE || kind == KIND_PLASTIC || kind == KIND_ROUGHPLASTIC
        || kind == KIND_PRINCIPLED || kind == KIND_BLENDBSDF;
}
bool has_glossy_lobe(int kind) { return kind != KIND_DIFFUSE; }
int kind_lobes(int kind) {
    return (has_diffuse_lobe(kind) ? LOBE_DIFFUSE : 0) | (has_glossy_lobe(kind) ? LOBE_GLOSSY : 0);
}
// LOBE_* bits of a table row; metallic: the pixel's principled metallic (1: no diffuse lobe).
int material_lobes(int index, float metallic) {
    Material m = materials[index];
    int kind = material_kind(m);
#if KIND_PRESENT(KIND_BLENDBSDF)
    if (kind == KIND_BLENDBSDF)
        return kind_lobes(material_kind(materials[int(m.extra.z + 0.5)]))
             | kind_lobes(material_kind(materials[int(m.extra.w + 0.5)]));
#endif
    if (kind == KIND_PRINCIPLED && metallic >= 1.0) return LOBE_GLOSSY;
    return kind_lobes(kind);
}

// Mitsuba's fresnel_conductor (after K. D. Moeller, "Optics"): unpolarised reflectance of a
// conductor of complex relative IOR eta + i k.
vec3 fresnel_conductor(float cos_i, vec3 eta, vec3 k) {
    float c2 = cos_i * cos_i, s2 = 1.0 - c2, s4 = s2 * s2;
    vec3 temp1 = eta * eta - k * k - s2;
    vec3 a2pb2 = sqrt(max(temp1 * temp1 + 4.0 * k * k * eta * eta, 0.0));
    vec3 a = sqrt(max(0.5 * (a2pb2 + temp1), 0.0));
    vec3 term1 = a2pb2 + c2, term2 = 2.0 * cos_i * a;
    vec3 rs = (term1 - term2) / max(term1 + term2, 1e-30);
    vec3 term3 = a2pb2 * c2 + s4, term4 = term2 * s2;
    vec3 rp = rs * (term3 - term4) / max(term3 + term4, 1e-30);
    return 0.5 * (rs + rp);
}

// Mitsuba's fresnel(cos_theta_i, eta): unpolarised dielectric reflectance (total internal
// reflection gives 1). eta = interior / exterior IOR. An index-matched interface reflects
// nothing (Mitsuba's index_matched case): float32 had left 2e-15, and a principled's tint and
// metallic weights, which gate on F > 0, made a lobe of it.
float fresnel_dielectric(float cos_i, float eta) {
    if (eta == 1.0) return 0.0;
    float eta_it = cos_i >= 0.0 ? eta : 1.0 / eta;
    float ci = abs(cos_i);
    float ct2 = 1.0 - (1.0 - ci * ci) / (eta_it * eta_it);
    if (ct2 <= 0.0) return 1.0;
    float ct = sqrt(ct2);
    float rs = (ci - eta_it * ct) / (ci + eta_it * ct);
    float rp = (eta_it * ci - ct) / (eta_it * ci + ct);
    return 0.5 * (rs * rs + rp * rp);
}

// GGX normal distribution D(m) with Mitsuba's alpha (alpha = roughness^2 is NOT applied).
// In microfacet.h's form, 1 / (pi a^2 ((x/a)^2 + (y/a)^2 + z^2)^2): no 1 - cos^2 cancellation,
// so it keeps its digits at alpha 0.001.
float ggx_d(vec3 m, float alpha) {
    if (m.z <= 0.0) return 0.0;
    float s = (m.x / alpha) * (m.x / alpha) + (m.y / alpha) * (m.y / alpha) + m.z * m.z;
    float res = 1.0 / (M_PI * alpha * alpha * s * s);
    return res * m.z > 1e-20 ? res : 0.0;
}

// Smith's G1 for GGX, Mitsuba's smith_g1(v, m).
float ggx_g1(vec3 v, vec3 m, float alpha) {
    float xy_alpha_2 = alpha * alpha * (v.x * v.x + v.y * v.y);
    float tan2 = xy_alpha_2 / max(v.z * v.z, 1e-30);
    float g = 2.0 / (1.0 + sqrt(1.0 + tan2));
    if (xy_alpha_2 == 0.0) g = 1.0;
    return dot(v, m) * v.z <= 0.0 ? 0.0 : g;
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals" (isotropic alpha).
vec3 ggx_sample_visible(vec3 wi, float alpha, vec2 u) {
    vec3 vh = normalize(vec3(alpha * wi.x, alpha * wi.y, wi.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x), phi = 2.0 * M_PI * u.y;
    float p1 = r * cos(phi), p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha * nh.x, alpha * nh.y, max(0.0, nh.z)));
}

// An orthonormal basis around n (Duff et al. 2017), for local <-> view transforms.
// Cosine-weighted direction about +z from u in [0, 1)^2 (pdf cos / pi).
vec3 cosine_hemisphere(vec2 u) {
    float r = sqrt(u.x), phi = 2.0 * M_PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

mat3 basis_from_normal(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bt = vec3(b, s + n.y * n.y * a, -n.y);
    return mat3(t, bt, n);  // columns: local x, y, z in the outer frame
}

// Smith's separable masking-shadowing G(wi, wo, m) = G1(wi, m) G1(wo, m), Mitsuba's distr.G().
float ggx_g(vec3 wi, vec3 wo, vec3 m, float alpha) {
    return ggx_g1(wi, m, alpha) * ggx_g1(wo, m, alpha);
}

// principled.cpp / principledhelpers.h --------------------------------------------------------
float schlick_weight(float c) {
    float m = clamp(1.0 - c, 0.0, 1.0);
    return m * m * m * m * m;
}

// calc_schlick(R0, cos_theta_i, eta): R0 + (1 - R0) w, w of the transmitted angle when eta_it <= 1.
vec3 calc_schlick(vec3 r0, float cos_i, float eta) {
    bool outside = cos_i >= 0.0;
    float eta_it = outside ? eta : 1.0 / eta, eta_ti = outside ? 1.0 / eta : eta;
    float ct = sqrt(max(1.0 - (1.0 - cos_i * cos_i) * eta_ti * eta_ti, 0.0));
    float w = eta_it > 1.0 ? schlick_weight(abs(cos_i)) : schlick_weight(ct);
    return mix(vec3(w), vec3(1.0), r0);
}

// principled_fresnel on the front side: the dielectric Fresnel, Schlick for metal and tint.
vec3 principled_fresnel(float f_dielectric, float metallic, float spec_tint, vec3 base,
                        float cos_i, float eta) {
    vec3 f_schlick = metallic * calc_schlick(base, cos_i, eta);
    if (spec_tint > 0.0) {
        float lum = dot(base, MI_LUMINANCE);
        vec3 c_tint = lum > 0.0 ? base / lum : vec3(1.0);
        float eta_it = cos_i >= 0.0 ? eta : 1.0 / eta;
        float r0 = (eta_it - 1.0) / (eta_it + 1.0);
        f_schlick += (1.0 - metallic) * spec_tint * calc_schlick(c_tint * (r0 * r0), cos_i, eta);
    }
    return (1.0 - metallic) * (1.0 - spec_tint) * f_dielectric + f_schlick;
}

// A principled roughness -> the G-buffer's material.x: its GGX alpha, max(MIN, r^2), where
// that is above the clamp; below, r itself encoded in [MIN / 2, MIN) (renderer/materials.py).
float principled_encode(float r) {
    return r * r >= PRINCIPLED_MIN_ALPHA ? r * r
         : PRINCIPLED_MIN_ALPHA * (0.5 + 0.5 * r / sqrt(PRINCIPLED_MIN_ALPHA));
}

// What the G-buffer's material.x holds for a row's constants.
float table_x(Material m) {
    return material_kind(m) == KIND_PRINCIPLED ? principled_encode(m.colour.w) : m.k_alpha.w;
}

// The G-buffer's material.x of a principled pixel -> (roughness, alpha).
vec2 principled_roughness(float x) {
    if (x >= PRINCIPLED_MIN_ALPHA) return vec2(sqrt(x), x);
    return vec2((2.0 * x / PRINCIPLED_MIN_ALPHA - 1.0) * sqrt(PRINCIPLED_MIN_ALPHA), PRINCIPLED_MIN_ALPHA);
}

// principled.cpp's eval (front side, no transmission, clearcoat, sheen or flatness).
vec3 principled_eval(Material m, vec3 base, float roughness, float alpha, float metallic,
                     vec3 wi, vec3 wo, out vec3 diffuse_part) {
    diffuse_part = vec3(0.0);
    float cos_i = wi.z, cos_o = wo.z;
    vec3 wh = normalize(wi + wo);
    wh *= wh.z < 0.0 ? -1.0 : 1.0;
    float eta = m.dielectric.x;
    float f_d = fresnel_dielectric(dot(wi, wh), eta);
    vec3 value = vec3(0.0);
    if (dot(wi, wh) > 0.0 && dot(wo, wh) > 0.0 && f_d > 0.0) {
        vec3 f = principled_fresnel(f_d, metallic, m.extra.y, base, dot(wi, wh), eta);
        value += f * (ggx_d(wh, alpha) * ggx_g(wi, wo, wh, alpha) / (4.0 * abs(cos_i)));
    }
    float brdf = 1.0 - metallic;
    if (brdf > 0.0) {
        float fo = schlick_weight(abs(cos_o)), fi = schlick_weight(abs(cos_i));
        float f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
        float cos_d = dot(wh, wo);
        float rr = 2.0 * roughness * cos_d * cos_d;
        float f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
        diffuse_part = brdf * abs(cos_o) * base * INV_PI * (f_diff + f_retro);
        value += diffuse_part;
    }
    return value;
}

// The BSDF value times cos(theta_o), as Mitsuba's bsdf.eval() returns it, for light arriving
// from wo and leaving towards wi (local frame, +z = shading normal). Delta lobes (smooth
// conductor, smooth plastic's coating) are zero here: they never meet a sampled light
// direction. `index` is the material's row in the table; `albedo` and `alpha` are the per-pixel values of the G-buffer; `diffuse_part`
// receives the diffuse lobe's share of the result.
vec3 eval_core(int index, vec3 albedo, float alpha, float metallic, vec3 wi, vec3 wo,
               out vec3 diffuse_part) {
    Material m = materials[index];
    diffuse_part = vec3(0.0);
    float cos_i = wi.z, cos_o = wo.z;
    if (cos_i <= 0.0 || cos_o <= 0.0) return vec3(0.0);
    int kind = material_kind(m);
    int flags = material_flags(m);
#if KIND_PRESENT(KIND_PRINCIPLED)
    if (kind == KIND_PRINCIPLED) {
        vec2 ra = principled_roughness(alpha);
        return principled_eval(m, albedo, ra.x, ra.y, metallic, wi, wo, diffuse_part);
    }
#endif
#if KIND_PRESENT(KIND_DIFFUSE)
    if (kind == KIND_DIFFUSE) {                       // diffuse.cpp
        diffuse_part = albedo * INV_PI * cos_o;
        return diffuse_part;
    }
#endif
    vec3 result = vec3(0.0);
#if KIND_PRESENT(KIND_ROUGHCONDUCTOR) || KIND_PRESENT(KIND_ROUGHPLASTIC)
    if ((kind == KIND_ROUGHCONDUCTOR || kind == KIND_ROUGHPLASTIC) && alpha > 0.0) {
        vec3 h = normalize(wi + wo);
        float d = ggx_d(h, alpha);
        float g = ggx_g(wi, wo, h, alpha);
        float spec = d * g / (4.0 * cos_i);           // roughconductor.cpp / roughplastic.cpp
        vec3 f = kind == KIND_ROUGHCONDUCTOR
                 ? fresnel_conductor(dot(wi, h), m.eta_kind.rgb, m.k_alpha.rgb)
                 : vec3(fresnel_dielectric(dot(wi, h), m.dielectric.x));
        result += f * m.specular_flags.rgb * spec;
    }
#endif
#if KIND_PRESENT(KIND_PLASTIC) || KIND_PRESENT(KIND_ROUGHPLASTIC)
    if (kind == KIND_PLASTIC || kind == KIND_ROUGHPLASTIC) {
        // plastic.cpp: diff / (1 - fdr_int) (or diff / (1 - diff fdr_int) when nonlinear),
        // times (1 - F_i)(1 - F_o) / eta^2 / pi * cos_o. roughplastic.cpp: the same with the
        // rough interface's precomputed transmittances t(cos) for (1 - F) and its internal
        // reflectance for fdr_int (renderer/materials.py recovers both from Mitsuba); without
        // the table (a pass that does not bind it) the smooth Fresnel stands in.
        vec3 diff = albedo;
        float fdr = m.dielectric.y;
        float ti = 1.0 - fresnel_dielectric(cos_i, m.dielectric.x);
        float to = 1.0 - fresnel_dielectric(cos_o, m.dielectric.x);
#ifdef ROUGH_TABLE_BINDING
        if (kind == KIND_ROUGHPLASTIC) {
            fdr = m.dielectric.w;
            ti = rough_table(index, cos_i);
            to = rough_table(index, cos_o);
        }
#endif
        diff = (flags & FLAG_NONLINEAR) != 0 ? diff / max(1.0 - diff * fdr, vec3(1e-6))
                                             : diff / max(1.0 - fdr, 1e-6);
        diffuse_part = diff * (m.dielectric.z * ti * to * INV_PI * cos_o);
        result += diffuse_part;
    }
#endif
    return result;
}

// A table row's own constants as eval_core's per-pixel arguments (a blend's nested BSDFs).
vec3 eval_row(int index, vec3 wi, vec3 wo, out vec3 diffuse_part) {
    Material m = materials[index];
    return eval_core(index, m.colour.rgb, table_x(m), m.extra.x, wi, wo, diffuse_part);
}

// Per pixel: `albedo` and `mat` are the G-buffer's albedo.rgb and material texels (x: alpha or
// principled's encoded roughness, w: principled metallic or blendbsdf weight). blendbsdf.cpp:
// (1 - w) f_0 + w f_1, its nested BSDFs with their constant parameters.
vec3 bsdf_eval_cos(int index, vec3 albedo, vec4 mat, vec3 wi, vec3 wo, out vec3 diffuse_part) {
#if !KIND_PRESENT(KIND_BLENDBSDF)
    return eval_core(index, albedo, mat.x, mat.w, wi, wo, diffuse_part);
#else
    Material m = materials[index];
    if (material_kind(m) != KIND_BLENDBSDF)
        return eval_core(index, albedo, mat.x, mat.w, wi, wo, diffuse_part);
    float w = clamp(mat.w, 0.0, 1.0);
    vec3 d0, d1;
    vec3 f0 = eval_row(int(m.extra.z + 0.5), wi, wo, d0);
    vec3 f1 = eval_row(int(m.extra.w + 0.5), wi, wo, d1);
    diffuse_part = (1.0 - w) * d0 + w * d1;
    return (1.0 - w) * f0 + w * f1;
#endif
}

// Whether a material's diffuse lobe is Lambertian: then its f_r cos / pdf under cosine-weighted
// sampling is its albedo rho in every direction (constant where the table holds nothing else).
bool lambertian(Material m) {
#if MATERIAL_KINDS_PRESENT == (1 << KIND_DIFFUSE)
    return true;
#else
    return material_kind(m) == KIND_DIFFUSE;
#endif
}

// The diffuse lobe alone, f_r cos, towards the local direction w (the other lobes weigh their
// directions by it: plastic's, roughplastic's and principled's change with the direction).
vec3 diffuse_lobe_cos(int index, vec3 albedo, vec4 mat, vec3 wi, vec3 w) {
    vec3 lobe;
    bsdf_eval_cos(index, albedo, mat, wi, w, lobe);
    return lobe;
}

// Its f_r cos / pdf for a cosine-weighted direction (pdf cos / pi).
vec3 diffuse_cosine_weight(int index, vec3 albedo, vec4 mat, vec3 wi, vec3 w) {
    return diffuse_lobe_cos(index, albedo, mat, wi, w) * (M_PI / max(w.z, 1e-12));
}

// Without the pixel's material.w (passes that read only alpha): the table's constant metallic
// or blend weight (a bitmap's mean) stands in.
vec3 bsdf_eval_cos(int index, vec3 albedo, float alpha, vec3 wi, vec3 wo, out vec3 diffuse_part) {
    Material m = materials[index];
    return bsdf_eval_cos(index, albedo, vec4(alpha, 0.0, 0.0, table_extra(m)), wi, wo, diffuse_part);
}

// Reflectance of the glossy/specular lobes towards wi under uniform unit radiance, as used for
// a constant environment: exact for smooth conductors and the smooth plastic coating (F),
// an approximation (no energy loss from masking) for the rough ones.
vec3 glossy_albedo_core(Material m, vec3 base, float metallic, vec3 wi) {
    int kind = material_kind(m);
    float cos_i = max(wi.z, 0.0);
#if KIND_PRESENT(KIND_PRINCIPLED)
    if (kind == KIND_PRINCIPLED) {
        float f_d = fresnel_dielectric(cos_i, m.dielectric.x);
        return f_d > 0.0 ? principled_fresnel(f_d, metallic, m.extra.y, base, cos_i, m.dielectric.x)
                         : vec3(0.0);
    }
#endif
#if KIND_PRESENT(KIND_CONDUCTOR) || KIND_PRESENT(KIND_ROUGHCONDUCTOR)
    if (kind == KIND_CONDUCTOR || kind == KIND_ROUGHCONDUCTOR)
        return fresnel_conductor(cos_i, m.eta_kind.rgb, m.k_alpha.rgb) * m.specular_flags.rgb;
#endif
#if KIND_PRESENT(KIND_PLASTIC) || KIND_PRESENT(KIND_ROUGHPLASTIC)
    if (kind == KIND_PLASTIC || kind == KIND_ROUGHPLASTIC)
        return vec3(fresnel_dielectric(cos_i, m.dielectric.x)) * m.specular_flags.rgb;
#endif
    return vec3(0.0);
}

// Reflectance of the diffuse lobe towards wi under uniform unit radiance (what a constant
// environment of radiance L gives, times L): rho for Lambert; for plastic the cosine integral of
// (1 - F_o) / eta^2 is (1 - Fdr_ext) / eta^2 = 1 - Fdr_int (reciprocity).
const float principled_albedo_table[] = PRINCIPLED_ALBEDO_TABLE;

float principled_albedo(float roughness, float cos_i) {
    vec2 p = vec2(clamp(roughness, 0.0, 1.0) * float(PRINCIPLED_ALBEDO_ROUGHNESS - 1),
                  clamp(cos_i, 0.0, 1.0) * float(PRINCIPLED_ALBEDO_COS - 1));
    ivec2 i = min(ivec2(p), ivec2(PRINCIPLED_ALBEDO_ROUGHNESS - 2, PRINCIPLED_ALBEDO_COS - 2));
    vec2 t = p - vec2(i);
    int k = i.x * PRINCIPLED_ALBEDO_COS + i.y;
    float a = mix(principled_albedo_table[k], principled_albedo_table[k + 1], t.y);
    float b = mix(principled_albedo_table[k + PRINCIPLED_ALBEDO_COS],
                  principled_albedo_table[k + PRINCIPLED_ALBEDO_COS + 1], t.y);
    return mix(a, b, t.x);
}

vec3 diffuse_albedo_core(int index, vec3 albedo, float x, float metallic, vec3 wi) {
    if (wi.z <= 0.0) return vec3(0.0);
#if MATERIAL_KINDS_PRESENT == (1 << KIND_DIFFUSE)
    return albedo;                                    // nothing of the table to read
#else
    Material m = materials[index];
    int kind = material_kind(m);
    if (kind == KIND_DIFFUSE) return albedo;
#if KIND_PRESENT(KIND_PRINCIPLED)
    // principled: (1 - m) rho times its diffuse lobe's cosine integral with retro-reflection,
    // tabulated by renderer/materials.py over (roughness, cos_i), bilinear.
    if (kind == KIND_PRINCIPLED)
        return (1.0 - metallic) * albedo * principled_albedo(principled_roughness(x).x, wi.z);
#endif
    bool nonlinear = (material_flags(m) & FLAG_NONLINEAR) != 0;
#if defined(ROUGH_TABLE_BINDING) && KIND_PRESENT(KIND_ROUGHPLASTIC)
    if (kind == KIND_ROUGHPLASTIC) {
        // eval_core's roughplastic diffuse term integrated over wo: the rough interface's
        // t(cos_i), its cosine-weighted mean t out, over 1 - its internal reflectance
        float r = m.dielectric.w;
        vec3 diff = nonlinear ? albedo / max(1.0 - albedo * r, vec3(1e-6)) : albedo / max(1.0 - r, 1e-6);
        return diff * (m.dielectric.z * rough_table(index, wi.z) * rough_mean(index));
    }
#endif
#if KIND_PRESENT(KIND_PLASTIC) || KIND_PRESENT(KIND_ROUGHPLASTIC)
    if (kind == KIND_PLASTIC || kind == KIND_ROUGHPLASTIC) {
        // plastic.cpp's, and roughplastic's where a pass binds no table: the smooth Fresnel
        float fdr = m.dielectric.y;
        vec3 diff = nonlinear ? albedo / max(1.0 - albedo * fdr, vec3(1e-6)) : albedo / max(1.0 - fdr, 1e-6);
        float fi = fresnel_dielectric(wi.z, m.dielectric.x);
        return diff * (1.0 - fi) * (1.0 - fdr);
    }
#endif
    return vec3(0.0);
#endif
}

// The two environment terms per pixel (`mat` as for bsdf_eval_cos) and, for passes without
// the pixel's material.w, from the table's constants. A blend weighs its nested BSDFs'.
vec3 glossy_albedo_approx(Material m, vec3 albedo, vec4 mat, vec3 wi) {
    if (!KIND_PRESENT(KIND_BLENDBSDF) || material_kind(m) != KIND_BLENDBSDF)
        return glossy_albedo_core(m, albedo, mat.w, wi);
    Material a = materials[int(m.extra.z + 0.5)], b = materials[int(m.extra.w + 0.5)];
    float w = clamp(mat.w, 0.0, 1.0);
    return (1.0 - w) * glossy_albedo_core(a, a.colour.rgb, a.extra.x, wi)
         + w * glossy_albedo_core(b, b.colour.rgb, b.extra.x, wi);
}

vec3 diffuse_albedo(int index, vec3 albedo, vec4 mat, vec3 wi) {
#if !KIND_PRESENT(KIND_BLENDBSDF)
    return diffuse_albedo_core(index, albedo, mat.x, mat.w, wi);
#else
    Material m = materials[index];
    if (material_kind(m) != KIND_BLENDBSDF) return diffuse_albedo_core(index, albedo, mat.x, mat.w, wi);
    int ia = int(m.extra.z + 0.5), ib = int(m.extra.w + 0.5);
    Material a = materials[ia], b = materials[ib];
    float w = clamp(mat.w, 0.0, 1.0);
    return (1.0 - w) * diffuse_albedo_core(ia, a.colour.rgb, table_x(a), a.extra.x, wi)
         + w * diffuse_albedo_core(ib, b.colour.rgb, table_x(b), b.extra.x, wi);
#endif
}

vec3 glossy_albedo_approx(Material m, vec3 wi) {
    return glossy_albedo_approx(m, m.colour.rgb, vec4(table_x(m), 0.0, 0.0, table_extra(m)), wi);
}

vec3 diffuse_albedo(int index, vec3 albedo, vec3 wi) {
    Material m = materials[index];
    return diffuse_albedo(index, albedo, vec4(table_x(m), 0.0, 0.0, table_extra(m)), wi);
}

#endif

// BSDF formulas as Mitsuba 3 defines them (fresnel.h, microfacet.h, the BSDF plugins), in the
// local shading frame: n = +z, cos(theta) = v.z. Needs the MATERIAL_* / KIND_* defines from
// renderer/materials.py.
#ifndef BSDF_GLSL
#define BSDF_GLSL

#define M_PI 3.14159265358979323846
#define INV_PI 0.31830988618379067154

struct Material {
    vec4 eta_kind;        // rgb conductor eta, w kind
    vec4 k_alpha;         // rgb conductor k, w constant GGX alpha
    vec4 specular_flags;  // rgb specular_reflectance, w flags
    vec4 dielectric;      // x plastic eta, y fdr_int, z 1/eta^2
};

layout(std430, binding = MATERIAL_BINDING) readonly buffer MaterialTable {
    Material materials[];
};

int material_kind(Material m) { return int(m.eta_kind.w + 0.5); }
int material_flags(Material m) { return int(m.specular_flags.w + 0.5); }
bool has_diffuse_lobe(int kind) { return kind == KIND_DIFFUSE || kind == KIND_PLASTIC || kind == KIND_ROUGHPLASTIC; }
bool has_glossy_lobe(int kind) { return kind != KIND_DIFFUSE; }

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
// reflection gives 1). eta = interior / exterior IOR.
float fresnel_dielectric(float cos_i, float eta) {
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
float ggx_d(vec3 m, float alpha) {
    float ct = m.z;
    if (ct <= 0.0) return 0.0;
    float a2 = alpha * alpha, ct2 = ct * ct;
    float t = (1.0 - ct2) / ct2 / a2;            // tan^2 / alpha^2
    float res = 1.0 / (M_PI * a2 * ct2 * ct2 * (1.0 + t) * (1.0 + t));
    return res * res > 1e-40 ? res : 0.0;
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
mat3 basis_from_normal(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bt = vec3(b, s + n.y * n.y * a, -n.y);
    return mat3(t, bt, n);  // columns: local x, y, z in the outer frame
}

#endif

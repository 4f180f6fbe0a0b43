// Writes the G-buffer of renderer/frame.py for one mesh (per-mesh uniforms below).
#include "common/bsdf.glsl"
#include "common/textures.glsl"
#include "common/octahedral.glsl"

in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_dpdu;
in vec3 v_dpdv;
in vec3 v_face_normal;

uniform int u_material;        // index into the material table
uniform vec3 u_diffuse;        // constant diffuse reflectance / base colour (0 for conductors)
uniform float u_alpha;         // constant GGX alpha (principled: its roughness)
uniform float u_extra;         // constant principled metallic / blendbsdf weight
uniform float u_opacity;       // constant mask opacity (1 without a mask)
uniform float u_bump_scale;    // bumpmap's scale
uniform vec3 u_emission;       // area-light radiance (0 if not an emitter)
uniform int u_flags;           // FLAG_* of the material
uniform vec4 u_sphere;          // view-space centre, radius (> 0: the mesh tessellates a sphere)
uniform float u_sphere_side;     // +1 normals point out of the sphere, -1 flipped
uniform vec2 u_depth_range;     // camera near, far: the depth test runs on log depth
uniform sampler2D u_diffuse_tex;
uniform int u_diffuse_gray;       // 1: single-channel texture, replicate it
uniform mat3 u_diffuse_to_uv;
uniform sampler2D u_alpha_tex;
uniform mat3 u_alpha_to_uv;
uniform sampler2D u_normal_tex;
uniform mat3 u_normal_to_uv;
uniform sampler2D u_extra_tex;
uniform mat3 u_extra_to_uv;
uniform sampler2D u_opacity_tex;
uniform mat3 u_opacity_to_uv;
uniform sampler2D u_bump_tex;
uniform mat3 u_bump_to_uv;

layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_material;
layout(location = 4) out vec4 o_emission;

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 1e-30 ? v * inversesqrt(l2) : fallback;
}

// Mitsuba's bitmap lookup in texture slot `slot` (SLOT_*): bilinear, or nearest where the
// material's flags say so (the texel the point falls in, repeat wrap).
vec4 lookup(sampler2D tex, mat3 to_uv, int slot) {
    if ((u_flags & (FLAG_NEAREST_BASE << slot)) == 0) return bitmap_bilinear(tex, to_uv, v_uv);
    ivec2 size = textureSize(tex, 0);
    ivec2 i = ivec2(floor((to_uv * vec3(v_uv, 1.0)).xy * vec2(size)));
    return texelFetch(tex, wrap_index(i, size), 0);
}

// bitmap.cpp's eval_1_grad (bilinear): the height's gradient in (u, v), the uv transform's
// transpose applied, then scaled by the resolution per axis as Mitsuba 3.9 does.
vec2 height_gradient() {
    ivec2 size = textureSize(u_bump_tex, 0);
    vec2 p = (u_bump_to_uv * vec3(v_uv, 1.0)).xy * vec2(size) - 0.5;
    vec2 f = floor(p);
    vec2 w1 = p - f, w0 = 1.0 - w1;
    ivec2 i0 = ivec2(f);
    ivec2 a = wrap_index(i0, size);
    ivec2 b = wrap_index(i0 + 1, size);
    float f00 = texelFetch(u_bump_tex, ivec2(a.x, a.y), 0).r;
    float f10 = texelFetch(u_bump_tex, ivec2(b.x, a.y), 0).r;
    float f01 = texelFetch(u_bump_tex, ivec2(a.x, b.y), 0).r;
    float f11 = texelFetch(u_bump_tex, ivec2(b.x, b.y), 0).r;
    if ((u_flags & (FLAG_NEAREST_BASE << SLOT_BUMP)) != 0) return vec2(0.0);
    vec2 df = vec2(w0.y * (f10 - f00) + w1.y * (f11 - f01), w0.x * (f01 - f00) + w1.x * (f11 - f10));
    mat3 t = u_bump_to_uv;  // column-major: t[col][row]
    vec2 df_uv = vec2(t[0][0] * df.x + t[0][1] * df.y, t[1][0] * df.x + t[1][1] * df.y);
    return vec2(size) * df_uv;
}

void main() {
    // The triangle's own plane (exact: the position is linear across it), for the shadow
    // lookups' receiver plane; taken before the mask's discard, where derivatives are defined.
    vec3 facet_cross = cross(dFdx(v_position), dFdy(v_position));
    if ((u_flags & FLAG_MASK) != 0) {  // mask.cpp's opacity, alpha-tested
        float op = (u_flags & FLAG_OPACITY_TEXTURE) != 0
                   ? lookup(u_opacity_tex, u_opacity_to_uv, SLOT_OPACITY).r : u_opacity;
        if (clamp(op, 0.0, 1.0) < MASK_THRESHOLD) discard;
    }
    vec3 position = v_position;
    vec3 view_dir = safe_normalize(-v_position, vec3(0.0, 0.0, 1.0));  // towards the camera
    // Mitsuba's sh_frame.n: the normalised interpolated vertex normal.
    vec3 n = safe_normalize(v_normal, view_dir);
    if (u_sphere.w > 0.0) {
        // Mitsuba intersects its sphere analytically: so does this pixel. The tessellation is
        // inscribed, so the pixel's ray always meets the true sphere; take the root nearest to
        // the rasterised point (front or back side, whichever the mesh showed).
        vec3 d = -view_dir;
        float b = dot(d, u_sphere.xyz);
        float c = dot(u_sphere.xyz, u_sphere.xyz) - u_sphere.w * u_sphere.w;
        float disc = b * b - c;
        if (disc >= 0.0) {
            float sq = sqrt(disc);
            float t0 = b - sq, t1 = b + sq, t = length(v_position);
            float hit = (t0 > 0.0 && abs(t0 - t) <= abs(t1 - t)) ? t0 : t1;
            if (hit > 0.0) {
                position = d * hit;
                n = u_sphere_side * normalize(position - u_sphere.xyz);
            }
        }
    }
    vec3 n0 = n;  // the unperturbed frame's normal
    if ((u_flags & FLAG_NORMAL_MAP) != 0) {
        // Mitsuba's normalmap: frame.n = sh_frame.to_world(2 * texel - 1), normalised, where
        // sh_frame.s is dp/du Gram-Schmidt-orthogonalised against n and t = n x s.
        vec3 s = safe_normalize(v_dpdu - n * dot(n, v_dpdu), basis_from_normal(n)[0]);
        vec3 t = cross(n, s);
        vec3 m = lookup(u_normal_tex, u_normal_to_uv, SLOT_NORMAL).xyz * 2.0 - 1.0;
        n = safe_normalize(m.x * s + m.y * t + m.z * n, n);
    }
    if ((u_flags & FLAG_BUMP_MAP) != 0) {
        // bumpmap.cpp: dp/du and dp/dv moved along n by the scaled height gradient, their cross
        // product, on the side of the geometric normal.
        vec2 g = u_bump_scale * height_gradient();
        vec3 du = v_dpdu + n * (g.x - dot(n, v_dpdu));
        vec3 dv = v_dpdv + n * (g.y - dot(n, v_dpdv));
        vec3 nb = safe_normalize(cross(du, dv), n);
        n = dot(v_face_normal, nb) < 0.0 ? -nb : nb;
    }
    float back = 0.0;
    // A twosided inside the map decides the side in the mapped frame and flips it: -n. One
    // around the map (twosided(normalmap(...))) decides it in the unperturbed frame and
    // mirrors the directions there, before the map perturbs that frame: its back side sees the
    // mapped normal mirrored through the unperturbed tangent plane.
    bool around = (u_flags & FLAG_MAP_IN_TWO_SIDED) != 0;
    bool facing = dot(around ? n0 : n, view_dir) > 0.0;
    if (!facing) {
        if ((u_flags & FLAG_TWO_SIDED) != 0) n = around ? n - 2.0 * dot(n, n0) * n0 : -n;
        else back = 1.0;
    }
    vec3 diffuse = u_diffuse;
    if ((u_flags & FLAG_DIFFUSE_TEXTURE) != 0) {
        vec4 d = lookup(u_diffuse_tex, u_diffuse_to_uv, SLOT_DIFFUSE);
        diffuse = u_diffuse_gray != 0 ? d.rrr : d.rgb;
    }
    float alpha = u_alpha;
    if ((u_flags & FLAG_ALPHA_TEXTURE) != 0) alpha = lookup(u_alpha_tex, u_alpha_to_uv, SLOT_ALPHA).r;
    float extra = u_extra;
    if ((u_flags & FLAG_EXTRA_TEXTURE) != 0) extra = lookup(u_extra_tex, u_extra_to_uv, SLOT_EXTRA).r;
    Material mat = materials[u_material];
    int kind = material_kind(mat);
    if (kind == KIND_PRINCIPLED) alpha = principled_encode(alpha);
    if (kind == KIND_ROUGHCONDUCTOR || kind == KIND_ROUGHPLASTIC)
        alpha = max(alpha, MICROFACET_MIN_ALPHA);  // a texture's values too, as Mitsuba's
    if (kind == KIND_BLENDBSDF) {
        // eval_diffuse_reflectance of the blend; SSR's alpha: its glossy nested BSDF's.
        extra = clamp(extra, 0.0, 1.0);
        Material c0 = materials[int(mat.extra.z + 0.5)], c1 = materials[int(mat.extra.w + 0.5)];
        diffuse = (1.0 - extra) * c0.colour.rgb + extra * c1.colour.rgb;
        bool g0 = has_glossy_lobe(material_kind(c0)), g1 = has_glossy_lobe(material_kind(c1));
        alpha = g1 && (!g0 || extra >= 0.5) ? c1.k_alpha.w : (g0 ? c0.k_alpha.w : 0.0);
    }
    int lobes = material_lobes(u_material, extra);

    // Logarithmic depth for the depth test: 24 bits give ~1e-6 relative precision at any
    // near/far ratio (hard-depth-range has 1e8), where the projective depth collapses to 1.
    float z = max(-position.z, u_depth_range.x);
    gl_FragDepth = clamp(log2(z / u_depth_range.x) / log2(u_depth_range.y / u_depth_range.x), 0.0, 1.0);
    o_position = vec4(position, -position.z);
    o_normal = vec4(n, 1.0);
    o_albedo = vec4(has_diffuse_lobe(kind) ? max(diffuse, vec3(0.0)) : vec3(0.0), float(u_material));
    o_material = vec4(max(alpha, 0.0), float(lobes), back,
                      kind == KIND_PRINCIPLED || kind == KIND_BLENDBSDF ? extra : 0.0);
    vec3 facet = safe_normalize(facet_cross, n);  // the shading normal where it degenerates
    if (dot(facet, n) < 0.0) facet = -facet;
    // Mitsuba's area emitter radiates from its front side only.
    o_emission = vec4(dot(safe_normalize(v_normal, view_dir), view_dir) > 0.0 ? u_emission : vec3(0.0),
                      pack_unit_vector(facet));
}

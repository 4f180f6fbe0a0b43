// Writes the G-buffer of renderer/frame.py for one mesh (per-mesh uniforms below).
#include "common/bsdf.glsl"
#include "common/textures.glsl"

in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_dpdu;

uniform int u_material;        // index into the material table
uniform vec3 u_diffuse;        // constant diffuse reflectance (0 for conductors)
uniform float u_alpha;         // constant GGX alpha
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

layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_material;
layout(location = 4) out vec4 o_emission;

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 1e-30 ? v * inversesqrt(l2) : fallback;
}

void main() {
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
    if ((u_flags & FLAG_NORMAL_MAP) != 0) {
        // Mitsuba's normalmap: frame.n = sh_frame.to_world(2 * texel - 1), normalised, where
        // sh_frame.s is dp/du Gram-Schmidt-orthogonalised against n and t = n x s.
        vec3 s = safe_normalize(v_dpdu - n * dot(n, v_dpdu), basis_from_normal(n)[0]);
        vec3 t = cross(n, s);
        vec3 m = bitmap_bilinear(u_normal_tex, u_normal_to_uv, v_uv).xyz * 2.0 - 1.0;
        n = safe_normalize(m.x * s + m.y * t + m.z * n, n);
    }
    float back = 0.0;
    bool facing = dot(n, view_dir) > 0.0;
    if (!facing) {
        if ((u_flags & FLAG_TWO_SIDED) != 0) n = -n;
        else back = 1.0;
    }
    vec3 diffuse = u_diffuse;
    if ((u_flags & FLAG_DIFFUSE_TEXTURE) != 0) {
        vec4 d = bitmap_bilinear(u_diffuse_tex, u_diffuse_to_uv, v_uv);
        diffuse = u_diffuse_gray != 0 ? d.rrr : d.rgb;
    }
    float alpha = u_alpha;
    if ((u_flags & FLAG_ALPHA_TEXTURE) != 0) alpha = bitmap_bilinear(u_alpha_tex, u_alpha_to_uv, v_uv).r;
    int kind = material_kind(materials[u_material]);
    int lobes = (has_diffuse_lobe(kind) ? LOBE_DIFFUSE : 0) | (has_glossy_lobe(kind) ? LOBE_GLOSSY : 0);

    // Logarithmic depth for the depth test: 24 bits give ~1e-6 relative precision at any
    // near/far ratio (hard-depth-range has 1e8), where the projective depth collapses to 1.
    float z = max(-position.z, u_depth_range.x);
    gl_FragDepth = clamp(log2(z / u_depth_range.x) / log2(u_depth_range.y / u_depth_range.x), 0.0, 1.0);
    o_position = vec4(position, -position.z);
    o_normal = vec4(n, 1.0);
    o_albedo = vec4(has_diffuse_lobe(kind) ? max(diffuse, vec3(0.0)) : vec3(0.0), float(u_material));
    o_material = vec4(max(alpha, 0.0), float(lobes), back, 0.0);
    // Mitsuba's area emitter radiates from its front side only.
    o_emission = vec4(dot(safe_normalize(v_normal, view_dir), view_dir) > 0.0 ? u_emission : vec3(0.0), 1.0);
}

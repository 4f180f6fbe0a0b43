// Environment light (renderer/environment.py): a constant radiance plus, optionally, an envmap
// looked up exactly as Mitsuba's envmap.cpp does, and its precomputed irradiance map.
#ifndef ENVIRONMENT_GLSL
#define ENVIRONMENT_GLSL
#include "common/textures.glsl"

uniform int u_env_kind;             // ENV_NONE | ENV_CONSTANT | ENV_MAP
uniform vec3 u_env_constant;        // summed constant-emitter radiance
uniform mat3 u_env_view_to_world;
uniform mat3 u_env_view_to_local;   // view space -> the envmap's local frame
uniform float u_env_scale;
uniform sampler2D u_env_radiance_map;
uniform sampler2D u_env_irradiance_map;

float luminance(vec3 c) { return dot(c, LUMINANCE_WEIGHTS); }

vec3 env_bilinear(sampler2D tex, vec2 xy, bool pole_rows) {
    ivec2 size = textureSize(tex, 0);
    vec2 f = floor(xy);
    vec2 w = xy - f;
    ivec2 i0 = ivec2(f);
    int xa = wrap_index(i0.x, size.x), xb = wrap_index(i0.x + 1, size.x);
    int ya = clamp(i0.y, 0, size.y - 1), yb = clamp(i0.y + 1, 0, size.y - 1);
    vec3 a = texelFetch(tex, ivec2(xa, ya), 0).rgb, b = texelFetch(tex, ivec2(xb, ya), 0).rgb;
    vec3 c = texelFetch(tex, ivec2(xa, yb), 0).rgb, d = texelFetch(tex, ivec2(xb, yb), 0).rgb;
    return mix(mix(a, b, w.x), mix(c, d, w.x), w.y);
}

// The map's column coordinate of unit direction v, in [0, 1). At the poles (v.x = v.z = 0: a
// floor's normal, with the map's axes the world's) atan(0, -0) is undefined in GLSL, and a
// lowering through 0 * rcp(0) gives NaN. Column 0 there: the irradiance map's pole rows are
// constant, and Mitsuba's own atan2(0, -0) is 0, so the radiance map is read where it reads it.
float env_column(vec3 v) {
    float u = (v.x == 0.0 && v.z == 0.0) ? 0.0 : atan(v.x, -v.z) * (0.5 * INV_PI);
    return u - floor(u);
}

// Radiance arriving from view-space direction d (towards the environment).
vec3 env_radiance(vec3 d_view) {
    vec3 l = u_env_constant;
    if (u_env_kind == ENV_MAP) {
        vec3 v = normalize(u_env_view_to_local * d_view);
        float u = env_column(v);
        float t = acos(clamp(v.y, -1.0, 1.0)) * INV_PI;
        ivec2 size = textureSize(u_env_radiance_map, 0);
        l += u_env_scale * env_bilinear(u_env_radiance_map,
                                        vec2(u * float(size.x) - 0.5, t * float(size.y - 1)), true);
    }
    return l;
}

// Unshadowed irradiance on a surface of view-space normal n.
vec3 env_irradiance(vec3 n_view) {
    vec3 e = M_PI * u_env_constant;
    if (u_env_kind == ENV_MAP) {
        vec3 n = normalize(u_env_view_to_world * n_view);
        float u = env_column(n);
        float t = acos(clamp(n.y, -1.0, 1.0)) * INV_PI;
        ivec2 size = textureSize(u_env_irradiance_map, 0);
        // rows at the poles included (renderer/environment.py, IRRADIANCE_SIZE)
        e += env_bilinear(u_env_irradiance_map,
                          vec2(u * float(size.x) - 0.5, t * float(size.y - 1)), true);
    }
    return e;
}

#endif

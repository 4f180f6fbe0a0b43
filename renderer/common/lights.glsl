// Light and shadow-tile records (renderer/lights.py, renderer/shadows, renderer/direct).
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

// The kinds among the records (renderer/lights.py kind_defines): the code of the others is left
// out. Without the define, every kind.
#ifndef LIGHT_KINDS_PRESENT
#define LIGHT_KINDS_PRESENT 0x7FFFFFFF
#endif
#define LIGHT_PRESENT(k) ((LIGHT_KINDS_PRESENT & (1 << (k))) != 0)
#define DELTA_LIGHTS_PRESENT (LIGHT_PRESENT(LIGHT_POINT) || LIGHT_PRESENT(LIGHT_SPOT) \
    || LIGHT_PRESENT(LIGHT_DIRECTIONAL) || LIGHT_PRESENT(LIGHT_AREA_SAMPLE))

struct Light {
    vec4 pos_kind;      // xyz view-space position, w kind (LIGHT_*)
    vec4 dir_tile;      // xyz view-space spot axis / travel direction / area normal, w first tile
    vec4 color_tiles;   // rgb intensity | irradiance | radiance * A / N, w tile count
    vec4 spot;          // cos_cutoff, cutoff (rad), 1 / transition width (rad), cos_beam
};

struct ShadowTile {
    mat4 to_light;      // view space -> light view space
    mat4 proj;          // light view -> light clip
    vec4 rect;          // atlas uv offset xy, atlas uv size, ortho flag
    vec4 params;        // texel scale (per unit depth, or absolute if ortho), split near, far, size
};

layout(std430, binding = LIGHT_BINDING) readonly buffer LightTable { Light lights[]; };
layout(std430, binding = TILE_BINDING) readonly buffer TileTable { ShadowTile tiles[]; };

// Mitsuba's spot falloff (spot.cpp): 1 inside beam_width, then linear in the angle down to 0
// at cutoff_angle.
float spot_falloff(Light l, vec3 dir_from_light) {
    float cos_theta = dot(dir_from_light, l.dir_tile.xyz);
    if (cos_theta <= l.spot.x) return 0.0;
    if (cos_theta >= l.spot.w) return 1.0;
    return clamp((l.spot.y - acos(clamp(cos_theta, -1.0, 1.0))) * l.spot.z, 0.0, 1.0);
}

#endif

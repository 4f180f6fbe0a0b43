// Mitsuba's bitmap lookup: uv' = to_uv * (u, v, 1), v = 0 at the file's first (top) row, bilinear
// with repeat wrap, texel centres at (i + 0.5) / size. Done by hand with texelFetch so the
// weights are exact floats (fixed-function filtering quantises them).
#ifndef TEXTURES_GLSL
#define TEXTURES_GLSL

vec4 bitmap_bilinear(sampler2D tex, mat3 to_uv, vec2 uv_in) {
    vec2 uv = (to_uv * vec3(uv_in, 1.0)).xy;
    ivec2 size = textureSize(tex, 0);
    vec2 p = uv * vec2(size) - 0.5;
    vec2 f = floor(p);
    vec2 w = p - f;
    ivec2 i0 = ivec2(f);
    ivec2 a = ((i0 % size) + size) % size;
    ivec2 b = ((i0 + 1) % size + size) % size;
    vec4 t00 = texelFetch(tex, ivec2(a.x, a.y), 0);
    vec4 t10 = texelFetch(tex, ivec2(b.x, a.y), 0);
    vec4 t01 = texelFetch(tex, ivec2(a.x, b.y), 0);
    vec4 t11 = texelFetch(tex, ivec2(b.x, b.y), 0);
    return mix(mix(t00, t10, w.x), mix(t01, t11, w.x), w.y);
}

#endif

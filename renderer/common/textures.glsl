// Mitsuba's bitmap lookup: uv' = to_uv * (u, v, 1), v = 0 at the file's first (top) row, bilinear
// with repeat wrap, texel centres at (i + 0.5) / size. Done by hand with texelFetch so the
// weights are exact floats (fixed-function filtering quantises them).
#ifndef TEXTURES_GLSL
#define TEXTURES_GLSL

// Index i wrapped into [0, n) (repeat). GLSL leaves % undefined for a negative operand, and
// llvmpipe takes it unsigned (-1 % 7 = 3, (2^32 - 1) % 7), which only power-of-two sizes hide:
// the floor is taken in float, exact for |i| < 2^24.
int wrap_index(int i, int n) {
    int r = i - n * int(floor(float(i) / float(n)));
    return r < 0 ? r + n : (r >= n ? r - n : r);
}
ivec2 wrap_index(ivec2 i, ivec2 n) { return ivec2(wrap_index(i.x, n.x), wrap_index(i.y, n.y)); }

vec4 bitmap_bilinear(sampler2D tex, mat3 to_uv, vec2 uv_in) {
    vec2 uv = (to_uv * vec3(uv_in, 1.0)).xy;
    ivec2 size = textureSize(tex, 0);
    vec2 p = uv * vec2(size) - 0.5;
    vec2 f = floor(p);
    vec2 w = p - f;
    ivec2 i0 = ivec2(f);
    ivec2 a = wrap_index(i0, size);
    ivec2 b = wrap_index(i0 + 1, size);
    vec4 t00 = texelFetch(tex, ivec2(a.x, a.y), 0);
    vec4 t10 = texelFetch(tex, ivec2(b.x, a.y), 0);
    vec4 t01 = texelFetch(tex, ivec2(a.x, b.y), 0);
    vec4 t11 = texelFetch(tex, ivec2(b.x, b.y), 0);
    return mix(mix(t00, t10, w.x), mix(t01, t11, w.x), w.y);
}

#endif

// One level of the min-Z pyramid: dst(i, j) = min (r) and max (g) of the src texels
// [2i, 2i+1] x [2j, 2j+1] that exist (fetches clipped to the source extent, so odd sizes keep
// their last row/column). With HIZ_QUADS also those 4 children's bounds, as half floats rounded
// outwards, in one texel of u_quads (renderer/hiz: child (2i + a, 2j + b) in component a + 2b).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
layout(rg32f, binding = HIZ_SRC_IMAGE) readonly uniform image2D u_src;
layout(rg32f, binding = HIZ_DST_IMAGE) writeonly uniform image2D u_dst;
uniform ivec2 u_src_size;
uniform ivec2 u_dst_size;

#ifdef HIZ_QUADS
layout(rgba32f, binding = HIZ_QUADS_IMAGE) writeonly uniform image2D u_quads;  // words as bits

// The nearest half float <= v (down) or >= v (up), as its 16 bits: packHalf2x16 rounds to
// nearest, so one step of the 16-bit pattern away from it corrects it (toward -inf: a larger
// pattern for a negative half, a smaller one for a positive; beyond the half range 65504 down,
// +inf up).
uint half_down(float v) {
    uint b = packHalf2x16(vec2(v, 0.0)) & 0xFFFFu;
    if (unpackHalf2x16(b).x <= v) return b;
    return (b & 0x8000u) != 0u ? b + 1u : b == 0u ? 0x8001u : b - 1u;
}
uint half_up(float v) {
    // A positive max below half's smallest normal (2^-14) is that normal: a half denormal could
    // be flushed to 0 by the device, and the word it makes to a float 0 (renderer/hiz).
    if (v > 0.0 && v < HALF_MIN_NORMAL) return uint(HALF_MIN_NORMAL_BITS);
    uint b = packHalf2x16(vec2(v, 0.0)) & 0xFFFFu;
    if (unpackHalf2x16(b).x >= v) return b;
    return (b & 0x8000u) == 0u ? b + 1u : b == 0x8000u ? 0x0001u : b - 1u;
}
uint child_bounds(vec2 m) { return half_down(m.x) | (half_up(m.y) << 16); }
#endif

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_dst_size.x || p.y >= u_dst_size.y) return;
    ivec2 s = 2 * p;
    bool right = s.x + 1 < u_src_size.x, up = s.y + 1 < u_src_size.y;
    vec2 c00 = imageLoad(u_src, s).rg;
    vec2 c10 = right ? imageLoad(u_src, s + ivec2(1, 0)).rg : c00;
    vec2 c01 = up ? imageLoad(u_src, s + ivec2(0, 1)).rg : c00;
    vec2 c11 = right && up ? imageLoad(u_src, s + ivec2(1, 1)).rg : c00;
    vec2 m = vec2(min(min(c00.x, c10.x), min(c01.x, c11.x)),
                  max(max(c00.y, c10.y), max(c01.y, c11.y)));
    imageStore(u_dst, p, vec4(m, 0.0, 0.0));
#ifdef HIZ_QUADS
    const uint empty = uint(QUAD_EMPTY);
    imageStore(u_quads, p, uintBitsToFloat(uvec4(
        child_bounds(c00), right ? child_bounds(c10) : empty,
        up ? child_bounds(c01) : empty, right && up ? child_bounds(c11) : empty)));
#endif
}

// One level of the min-Z pyramid: dst(i, j) = min (r) and max (g) of the src texels
// [2i, 2i+1] x [2j, 2j+1] that exist (fetches clipped to the source extent, so odd sizes keep
// their last row/column).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
layout(rg32f, binding = HIZ_SRC_IMAGE) readonly uniform image2D u_src;
layout(rg32f, binding = HIZ_DST_IMAGE) writeonly uniform image2D u_dst;
uniform ivec2 u_src_size;
uniform ivec2 u_dst_size;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_dst_size.x || p.y >= u_dst_size.y) return;
    ivec2 s = 2 * p;
    vec2 m = imageLoad(u_src, s).rg;
    if (s.x + 1 < u_src_size.x) {
        vec2 v = imageLoad(u_src, s + ivec2(1, 0)).rg; m = vec2(min(m.x, v.x), max(m.y, v.y));
    }
    if (s.y + 1 < u_src_size.y) {
        vec2 v = imageLoad(u_src, s + ivec2(0, 1)).rg; m = vec2(min(m.x, v.x), max(m.y, v.y));
        if (s.x + 1 < u_src_size.x) {
            v = imageLoad(u_src, s + ivec2(1, 1)).rg; m = vec2(min(m.x, v.x), max(m.y, v.y));
        }
    }
    imageStore(u_dst, p, vec4(m, 0.0, 0.0));
}

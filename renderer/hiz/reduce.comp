// One level of the min-Z pyramid: dst(i, j) = min of src texels [2i, 2i+1] x [2j, 2j+1] that
// exist (fetches clipped to the source extent, so odd sizes keep their last row/column).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
layout(r32f, binding = 0) readonly uniform image2D u_src;
layout(r32f, binding = 1) writeonly uniform image2D u_dst;
uniform ivec2 u_src_size;
uniform ivec2 u_dst_size;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_dst_size.x || p.y >= u_dst_size.y) return;
    ivec2 s = 2 * p;
    float m = imageLoad(u_src, s).r;
    if (s.x + 1 < u_src_size.x) m = min(m, imageLoad(u_src, s + ivec2(1, 0)).r);
    if (s.y + 1 < u_src_size.y) {
        m = min(m, imageLoad(u_src, s + ivec2(0, 1)).r);
        if (s.x + 1 < u_src_size.x) m = min(m, imageLoad(u_src, s + ivec2(1, 1)).r);
    }
    imageStore(u_dst, p, vec4(m));
}

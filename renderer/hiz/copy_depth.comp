// Level 0 of the min-Z pyramid: the G-buffer's linear depth (position.w).
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
layout(binding = 0) uniform sampler2D u_position;
layout(r32f, binding = 1) writeonly uniform image2D u_dst;
uniform ivec2 u_size;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_size.x || p.y >= u_size.y) return;
    imageStore(u_dst, p, vec4(texelFetch(u_position, p, 0).w));
}

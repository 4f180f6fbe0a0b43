// Level 0 of the min-Z pyramid from the G-buffer's linear depth (position.w): r = depth,
// g = depth where it can be hit (<= u_hit_limit), else 0.
layout(local_size_x = LOCAL_SIZE, local_size_y = LOCAL_SIZE) in;
layout(binding = HIZ_POSITION_UNIT) uniform sampler2D u_position;
layout(rg32f, binding = HIZ_DST_IMAGE) writeonly uniform image2D u_dst;
uniform ivec2 u_size;
uniform float u_hit_limit;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_size.x || p.y >= u_size.y) return;
    float d = texelFetch(u_position, p, 0).w;
    imageStore(u_dst, p, vec4(d, d <= u_hit_limit ? d : 0.0, 0.0, 0.0));
}

// Stores the occluder's linear distance: Euclidean distance to the light for perspective tiles,
// depth along the light direction for orthographic (directional) tiles.
in vec3 v_light;
uniform int u_ortho;
uniform vec2 u_range;   // ortho: near, far of the light's z; perspective: near, far distance
layout(location = 0) out vec4 o_distance;
void main() {
    float d = u_ortho != 0 ? -v_light.z : length(v_light);
    o_distance = vec4(d, 0.0, 0.0, 0.0);
#if !SHADOW_ORTHO
    // The depth test orders by the stored distance itself (log-scaled for perspective tiles),
    // so the near plane can sit very close to the light at any scene scale. An orthographic
    // tile's own depth is already (d - near) / (far - near): its program leaves gl_FragDepth
    // alone, so the early depth test skips the hidden fragments (the shadow pass's cost for
    // hundreds of environment tiles over a room is mostly overdraw).
    gl_FragDepth = clamp(log2(max(d, u_range.x) / u_range.x) / log2(u_range.y / u_range.x), 0.0, 1.0);
#endif
}

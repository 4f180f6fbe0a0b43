// Stores the occluder's linear distance: Euclidean distance to the light for perspective tiles,
// depth along the light direction for orthographic (directional) tiles.
in vec3 v_light;
uniform int u_ortho;
layout(location = 0) out vec4 o_distance;
void main() {
    o_distance = vec4(u_ortho != 0 ? -v_light.z : length(v_light), 0.0, 0.0, 0.0);
}

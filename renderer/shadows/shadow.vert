layout(location = 0) in vec3 in_position;
uniform mat4 u_light_view;  // world -> light view (looking down -z)
uniform mat4 u_light_proj;
out vec3 v_light;
void main() {
    vec4 p = u_light_view * vec4(in_position, 1.0);
    v_light = p.xyz;
    gl_Position = u_light_proj * p;
}

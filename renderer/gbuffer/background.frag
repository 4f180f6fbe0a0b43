// Background pixels of the G-buffer (drawn after the geometry, only where depth is still 1).
uniform float u_far;
layout(location = 0) out vec4 o_position;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_albedo;
layout(location = 3) out vec4 o_material;
layout(location = 4) out vec4 o_emission;
void main() {
    o_position = vec4(0.0, 0.0, 0.0, BACKGROUND_DEPTH_SCALE * u_far);
    o_normal = vec4(0.0);
    o_albedo = vec4(0.0, 0.0, 0.0, -1.0);
    o_material = vec4(0.0);
    o_emission = vec4(0.0);
    gl_FragDepth = 1.0;
}

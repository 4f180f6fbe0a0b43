// World-space mesh -> GL view space. Positions, normals, dp/du, dp/dv and the face normal go out
// in view space.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_dpdu;
layout(location = 4) in vec3 in_dpdv;
layout(location = 5) in vec3 in_face_normal;

uniform mat4 u_view;
uniform mat4 u_proj;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_dpdu;
out vec3 v_dpdv;
out vec3 v_face_normal;

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    mat3 r = mat3(u_view);  // a rotation: the view matrix has no scale
    v_position = p.xyz;
    v_normal = r * in_normal;
    v_dpdu = r * in_dpdu;
    v_dpdv = r * in_dpdv;
    v_face_normal = r * in_face_normal;
    v_uv = in_uv;
    gl_Position = u_proj * p;
}

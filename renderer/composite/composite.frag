// composite = direct - (unshadowed environment, when a method supplies its own visibility)
//           + method terms.
uniform sampler2D u_direct;
uniform sampler2D u_environment;
uniform sampler2D u_ao;
uniform sampler2D u_environment_visible;
uniform sampler2D u_indirect_diffuse;
uniform sampler2D u_specular_indirect;
uniform int u_use_ao;
uniform int u_use_ssdo;
uniform int u_use_ssr;
layout(location = 0) out vec4 o_composite;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec3 c = texelFetch(u_direct, px, 0).rgb;
    bool covered = true;
    vec3 env = texelFetch(u_environment, px, 0).rgb;
    if (u_use_ssdo != 0) {
        c += texelFetch(u_environment_visible, px, 0).rgb - env + texelFetch(u_indirect_diffuse, px, 0).rgb;
    } else if (u_use_ao != 0) {
        float ao = texelFetch(u_ao, px, 0).r;
        // background pixels have ao = 0 but show the environment itself: keep them
        vec4 a = texelFetch(u_ao, px, 0);
        if (a.a > 0.5) c += (ao - 1.0) * env;
    }
    if (u_use_ssr != 0) c += texelFetch(u_specular_indirect, px, 0).rgb;
    o_composite = vec4(c, 1.0);
}

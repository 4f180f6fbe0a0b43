// composite = direct - (its environment term, when a method supplies its own visibility)
//           + the methods' added terms.
uniform sampler2D u_direct;
uniform sampler2D u_environment;       // the environment term inside direct (shadowed)
uniform sampler2D u_environment_open;  // the same, unshadowed: what AO scales
uniform sampler2D u_env_term;
uniform sampler2D u_add[MAX_ADD];
uniform int u_add_count;
uniform int u_env_mode;
layout(location = 0) out vec4 o_composite;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec3 c = texelFetch(u_direct, px, 0).rgb;
    vec3 env = texelFetch(u_environment, px, 0).rgb;
    vec4 t = texelFetch(u_env_term, px, 0);
    if (u_env_mode == ENV_REPLACE) {
        c += t.rgb - env;
    } else if (u_env_mode == ENV_SCALE) {
        // background pixels have ao = 0 (alpha 0) but show the environment itself: keep them
        if (t.a > 0.5) c += t.r * texelFetch(u_environment_open, px, 0).rgb - env;
    }
    for (int i = 0; i < MAX_ADD; ++i) {
        if (i < u_add_count) c += texelFetch(u_add[i], px, 0).rgb;
    }
    o_composite = vec4(c, 1.0);
}

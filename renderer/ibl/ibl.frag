// AO x the unshadowed diffuse environment term: reflectance * E(n) / pi * ao.
#include "common/bsdf.glsl"
#include "common/environment.glsl"

uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_albedo;
uniform sampler2D u_material;
uniform sampler2D u_ao;
layout(location = 0) out vec4 o_ao_ibl;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 nrm = texelFetch(u_normal, px, 0);
    vec4 mat = texelFetch(u_material, px, 0);
    if (nrm.w < 0.5 || u_env_kind == ENV_NONE || (int(mat.y + 0.5) & LOBE_DIFFUSE) == 0) {
        o_ao_ibl = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    vec3 p = texelFetch(u_position, px, 0).xyz;
    vec4 alb = texelFetch(u_albedo, px, 0);
    vec3 n = normalize(nrm.xyz);
    Material m = materials[int(alb.w + 0.5)];
    vec3 wi = transpose(basis_from_normal(n)) * normalize(-p);
    vec3 open_d = diffuse_albedo(int(alb.w + 0.5), alb.rgb, mat, wi) * env_irradiance(n) * INV_PI;
    o_ao_ibl = vec4(texelFetch(u_ao, px, 0).r * open_d, 1.0);
}

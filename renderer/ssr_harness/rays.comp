// The tracers on given screen-space rays over an arbitrary depth pyramid (equivalence tests,
// fetch counts). In: (x0, y0, k0, _), (x1, y1, k1, _) per ray. Out: (hit x, hit y, fetches, hit);
// Built with SSR_COUNT_KINDS: also the walk's counters (SSR_KINDS ints per ray); with SSR_COVER:
// the perfect walk of cover.glsl in place of the walk (the harness's lower bound).
layout(local_size_x = LOCAL_SIZE) in;
uniform ivec2 u_size;
uniform int u_top;
uniform float u_thickness;
uniform float u_max_hit;
uniform int u_tracer;  // TRACER_LINEAR or TRACER_HIZ
uniform int u_count;
uniform int u_stride;
uniform float u_jitter;
uniform int u_max_steps;
uniform int u_start_level;
#include "ssr/trace.glsl"
#ifdef SSR_COVER
#include "ssr_harness/cover.glsl"
#endif

layout(std430, binding = RAYS_BINDING) readonly buffer Rays { vec4 rays[]; };
layout(std430, binding = HITS_BINDING) writeonly buffer Hits { ivec4 hits[]; };
#ifdef SSR_COUNT_KINDS
layout(std430, binding = KINDS_BINDING) writeonly buffer Kinds { int kinds[]; };
#endif

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i >= u_count) return;
    SRay r = make_ray(rays[2 * i].xyz, rays[2 * i + 1].xyz);
#ifdef SSR_COVER
    Hit h = trace_cover(r, u_max_steps);
#else
    Hit h = u_tracer == TRACER_HIZ ? trace_hiz(r, u_start_level, u_max_steps)
                                   : trace_linear(r, u_stride, u_jitter, u_max_steps);
#endif
    hits[i] = ivec4(h.cell, h.fetches, h.hit ? 1 : 0);
#ifdef SSR_COUNT_KINDS
    for (int k = 0; k < SSR_KINDS; k++) kinds[SSR_KINDS * i + k] = h.kinds[k];
#endif
}

// The pass's ray set-up (near-plane clip, projection, screen clip) and tracers on given
// view-space rays: what the hard-case tests inspect. In: origin (xyz, _), direction (xyz, _).
// Out: (hit x, hit y, fetches, hit) and the screen segment (x0, y0, x1, y1).
layout(local_size_x = LOCAL_SIZE) in;
uniform ivec2 u_size;
uniform int u_top;
uniform float u_thickness;
uniform float u_max_hit;
uniform mat4 u_proj;
uniform float u_near;
uniform float u_max_distance;
uniform int u_tracer;
uniform int u_count;
uniform int u_max_steps;
#include "ssr/trace.glsl"
#include "ssr/setup.glsl"

layout(std430, binding = RAYS_BINDING) readonly buffer Rays { vec4 rays[]; };
layout(std430, binding = HITS_BINDING) writeonly buffer Hits { ivec4 hits[]; };
layout(std430, binding = SEGMENTS_BINDING) writeonly buffer Segs { vec4 segs[]; };

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i >= u_count) return;
    SRay r;
    Hit h; h.hit = false; h.fetches = 0; h.cell = ivec2(-1);
    bool ok = view_ray(rays[2 * i].xyz, rays[2 * i + 1].xyz, u_max_distance, r);
    if (ok) h = u_tracer == TRACER_HIZ ? trace_hiz(r, 0, u_max_steps) : trace_linear(r, 1, 0.0, u_max_steps);
    hits[i] = ivec4(h.cell, h.fetches, h.hit ? 1 : 0);
    segs[i] = ok ? vec4(r.o, r.o + r.d) : vec4(-1.0);
}

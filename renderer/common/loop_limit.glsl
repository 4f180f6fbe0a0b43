// llvmpipe's loop limit (renderer/loop_limit.py): after the pass's own work, a loop whose count
// the shader cannot know counts its iterations; fewer than asked means Mesa had ended every loop
// of this invocation, and the invocation is counted.
layout(std430, binding = LOOP_LIMIT_BINDING) buffer SsgiLoopLimit {
    uint ssgi_loop_hits;   // invocations that reached the limit (the host zeroes it)
    uint ssgi_loop_probe;  // the probe's iterations (loop_limit.LOOP_LIMIT_PROBE)
};

void ssgi_check_loop_limit() {
    uint ran = 0u;
    for (uint i = 0u; i < ssgi_loop_probe; ++i) ran += 1u;
    if (ran != ssgi_loop_probe) atomicAdd(ssgi_loop_hits, 1u);
}

// Seeded integer hashing (PCG, O'Neill 2014) shared by every stochastic pass: deterministic
// per pixel and seed, no state between pixels.
#ifndef RANDOM_GLSL
#define RANDOM_GLSL

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// To [0, 1) with 24 bits.
float hash01(uint v) { return float(pcg_hash(v) >> 8) * (1.0 / 16777216.0); }

// A stream: each call advances the state.
float u01(inout uint s) { s = pcg_hash(s); return float(s >> 8) * (1.0 / 16777216.0); }

#endif

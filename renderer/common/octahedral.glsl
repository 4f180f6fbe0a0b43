// Unit vectors as one float: octahedral coordinates (Cigolle et al. 2014) quantised to
// FACET_NORMAL_LEVELS per axis and packed as an integer-valued float (exact in float32).
vec2 octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    return e;
}

float pack_unit_vector(vec3 n) {
    vec2 q = floor((octahedral(n) * 0.5 + 0.5) * (FACET_NORMAL_LEVELS - 1.0) + 0.5);
    return q.x * FACET_NORMAL_LEVELS + q.y;
}

vec3 unpack_unit_vector(float code) {
    float u = floor(code / FACET_NORMAL_LEVELS);
    vec2 e = vec2(u, code - u * FACET_NORMAL_LEVELS) / (FACET_NORMAL_LEVELS - 1.0) * 2.0 - 1.0;
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    return normalize(n);
}

// Screen-space ray tracers over the min-Z pyramid (renderer/hiz): a linear DDA march and the
// stackless min-Z walk. They share the ray, the cell stepping and the thickness model, so at
// stride 1 they visit the same level-0 cells with the same floats and agree hit for hit.
//
// Ray: pixel coordinates P(t) = o + t * d for t in [0, t_end], and k(t) = k0 + t * dk with
// k = 1 / linear depth (linear in screen space: perspective-correct). Pixel (x, y) is the cell
// [x, x+1) x [y, y+1). The origin's own cell is never tested (self-intersection).
// Thickness model: a depth sample d occludes the ray over [d, d + thickness]; a cell is hit when
// the ray's depth span over the cell, [z_min, z_max], meets [d, d + thickness] and d <= u_max_hit
// (background pixels are never hit). Declares u_hiz (the RG32F min/max pyramid of renderer/hiz,
// built with hit_limit = u_max_hit). Needs: u_size, u_top (top level), u_thickness, u_max_hit,
// and the defines of renderer/ssr/tracers.py (TRACER_*, SSR_HIZ_UNIT, SSR_BIG).
#ifndef SSR_TRACE_GLSL
#define SSR_TRACE_GLSL

#if !defined(SSR_BIG) || !defined(SSR_HIZ_UNIT) || !defined(TRACER_HIZ)
#error "trace.glsl needs the defines of renderer.ssr.tracers.defines()"
#endif
#define SSR_MIN_D 1e-12

layout(binding = SSR_HIZ_UNIT) uniform sampler2D u_hiz;

struct SRay {
    vec2 o;      // origin, pixels
    vec2 d;      // end - origin, pixels
    vec2 inv_d;  // 1 / d (unused along an axis with s == 0)
    ivec2 s;     // step sign per axis (0: the ray never crosses a boundary on that axis)
    float k0, dk;
    float t_end;
};

struct Hit {
    ivec2 cell;  // level-0 pixel that was hit (valid when hit)
    int fetches; // depth fetches, the cost counter
    bool hit;
};

SRay make_ray(vec3 a, vec3 b) {  // a, b: (x_px, y_px, 1/z) of start and end
    SRay r;
    r.o = a.xy;
    r.d = b.xy - a.xy;
    r.s = ivec2(abs(r.d.x) > SSR_MIN_D ? int(sign(r.d.x)) : 0,
                abs(r.d.y) > SSR_MIN_D ? int(sign(r.d.y)) : 0);
    r.inv_d = vec2(r.s.x != 0 ? 1.0 / r.d.x : 0.0, r.s.y != 0 ? 1.0 / r.d.y : 0.0);
    r.k0 = a.z;
    r.dk = b.z - a.z;
    r.t_end = 1.0;
    return r;
}

// t at which the ray meets the grid line x = b (or y = b); the one formula both tracers use.
// `precise`: no contraction into fma, so every call site rounds the same way (the equivalence
// of the two tracers rests on identical floats).
float tb_x(SRay r, int b) { precise float t = (float(b) - r.o.x) * r.inv_d.x; return r.s.x == 0 ? SSR_BIG : t; }
float tb_y(SRay r, int b) { precise float t = (float(b) - r.o.y) * r.inv_d.y; return r.s.y == 0 ? SSR_BIG : t; }

// The next grid line (at level L) the ray meets leaving cell c of that level.
int next_line(int c, int s, int level) { return s > 0 ? (c + 1) << level : c << level; }

float ray_depth(SRay r, float t) { precise float k = r.k0 + t * r.dk; return 1.0 / max(k, 1e-30); }

bool occludes(float za, float zb, float d) {
    return d <= u_max_hit && max(za, zb) >= d && min(za, zb) <= d + u_thickness;
}

bool on_screen(ivec2 c) { return c.x >= 0 && c.y >= 0 && c.x < u_size.x && c.y < u_size.y; }

// Level-0 cell index along y at parameter t, counting grid lines met at t' <= t (inclusive) or
// t' < t: the same order the march steps in (ties: y before x). i0: the index at t = 0.
int cell_y_at(SRay r, float t, int i0, bool inclusive) {
    if (r.s.y == 0) return i0;
    int g = int(floor(r.o.y + t * r.d.y));
    if (r.s.y > 0) {
        g = max(g, i0);
        for (int i = 0; i < 4; i++) { float u = tb_y(r, g + 1); if (inclusive ? u <= t : u < t) g++; else break; }
        for (int i = 0; i < 4; i++) { float u = tb_y(r, g); if (g > i0 && !(inclusive ? u <= t : u < t)) g--; else break; }
    } else {
        g = min(g, i0);
        for (int i = 0; i < 4; i++) { float u = tb_y(r, g); if (inclusive ? u <= t : u < t) g--; else break; }
        for (int i = 0; i < 4; i++) { float u = tb_y(r, g + 1); if (g < i0 && !(inclusive ? u <= t : u < t)) g++; else break; }
    }
    return g;
}
int cell_x_at(SRay r, float t, int i0, bool inclusive) {
    if (r.s.x == 0) return i0;
    int g = int(floor(r.o.x + t * r.d.x));
    if (r.s.x > 0) {
        g = max(g, i0);
        for (int i = 0; i < 4; i++) { float u = tb_x(r, g + 1); if (inclusive ? u <= t : u < t) g++; else break; }
        for (int i = 0; i < 4; i++) { float u = tb_x(r, g); if (g > i0 && !(inclusive ? u <= t : u < t)) g--; else break; }
    } else {
        g = min(g, i0);
        for (int i = 0; i < 4; i++) { float u = tb_x(r, g); if (inclusive ? u <= t : u < t) g--; else break; }
        for (int i = 0; i < 4; i++) { float u = tb_x(r, g + 1); if (g < i0 && !(inclusive ? u <= t : u < t)) g++; else break; }
    }
    return g;
}

// Leave the origin's cell: the first tested cell and its entry parameter. False: nothing left.
bool first_cell(SRay r, out ivec2 c, out float t) {
    c = ivec2(floor(r.o));
    float tx = tb_x(r, next_line(c.x, r.s.x, 0)), ty = tb_y(r, next_line(c.y, r.s.y, 0));
    t = min(tx, ty);
    if (t >= r.t_end) return false;
    if (tx < ty) c.x += r.s.x; else c.y += r.s.y;
    return true;
}

// Linear DDA. stride 1: every pixel the ray crosses, in order (the exact reference). stride > 1:
// one sample every `stride` pixels along the major axis, the first after jitter01 * stride;
// each tests the pixel under the middle of its step against the ray's depth span over the step.
Hit trace_linear(SRay r, int stride, float jitter01, int max_steps) {
    Hit h; h.hit = false; h.fetches = 0; h.cell = ivec2(-1);
    ivec2 c; float t;
    if (!first_cell(r, c, t)) return h;
    if (stride <= 1) {
        float za = ray_depth(r, t);
        for (int i = 0; i < max_steps; i++) {
            if (!on_screen(c)) return h;
            float tx = tb_x(r, next_line(c.x, r.s.x, 0)), ty = tb_y(r, next_line(c.y, r.s.y, 0));
            float te = min(tx, ty), tc = min(te, r.t_end);
            float d = texelFetch(u_hiz, c, 0).r; h.fetches++;  // level 0: r = the depth
            float zb = ray_depth(r, tc);
            if (occludes(za, zb, d)) { h.hit = true; h.cell = c; return h; }
            if (te >= r.t_end) return h;
            t = te;
            za = zb;
            if (tx < ty) c.x += r.s.x; else c.y += r.s.y;
        }
        return h;
    }
    float major = max(abs(r.d.x), abs(r.d.y));
    float dt = float(stride) / max(major, SSR_MIN_D);
    float t1 = t + max(1.0 - jitter01, 1e-3) * dt;  // first sample in (t, t + dt]
    for (int i = 0; i < max_steps && t < r.t_end; i++) {
        float tc = min(t1, r.t_end);
        ivec2 cm = ivec2(floor(r.o + 0.5 * (t + tc) * r.d));
        if (!on_screen(cm)) return h;
        float d = texelFetch(u_hiz, cm, 0).r; h.fetches++;
        if (occludes(ray_depth(r, t), ray_depth(r, tc), d)) { h.hit = true; h.cell = cm; return h; }
        t = t1; t1 += dt;
    }
    return h;
}

// Stackless min-Z walk. At level L the ray is in cell (c >> L). If its depth span over that cell
// stays in front of the cell's minimum, or behind its (hittable) maximum + thickness, no pixel in
// the cell can be hit: it skips the cell and climbs (level++); otherwise it descends (level--).
// At level 0 it applies the thickness test: hit, or step on (and climb).
Hit trace_hiz(SRay r, int start_level, int max_iterations) {
    Hit h; h.hit = false; h.fetches = 0; h.cell = ivec2(-1);
    ivec2 c; float t;
    if (!first_cell(r, c, t)) return h;
    ivec2 c0 = ivec2(floor(r.o));
    int level = clamp(start_level, 0, u_top);
    float za = ray_depth(r, t);  // ray depth at t, carried along (same value as recomputing)
    for (int i = 0; i < max_iterations; i++) {
        if (!on_screen(c)) return h;
        ivec2 cl = c >> level;
        int bx = next_line(cl.x, r.s.x, level), by = next_line(cl.y, r.s.y, level);
        float tx = tb_x(r, bx), ty = tb_y(r, by);
        float te = min(tx, ty), tc = min(te, r.t_end);
        vec2 mm = texelFetch(u_hiz, cl, level).rg; h.fetches++;
        float zb = ray_depth(r, tc);
        bool in_front = max(za, zb) < mm.x;
        if (!in_front && min(za, zb) <= mm.y + u_thickness) {
            if (level > 0) { level--; continue; }
            if (occludes(za, zb, mm.x)) { h.hit = true; h.cell = c; return h; }
        }
        if (te >= r.t_end) return h;
        ivec2 parent = cl >> 1;
        if (level == 0) {  // plain DDA step, as the march
            if (tx < ty) c.x += r.s.x; else c.y += r.s.y;
        } else if (tx < ty) { c.x = r.s.x > 0 ? bx : bx - 1; c.y = cell_y_at(r, tx, c0.y, true); }
        else { c.y = r.s.y > 0 ? by : by - 1; c.x = cell_x_at(r, ty, c0.x, false); }
        t = te;
        za = zb;
        // Still inside the parent cell with the ray's depth not decreasing: the parent's
        // in-front test spans the same exit with the same maximum and would only send us back.
        bool stay = in_front && r.dk <= 0.0 && all(equal(c >> (level + 1), parent));
        level = min(level + (stay ? 0 : 1), u_top);
    }
    return h;
}

#endif

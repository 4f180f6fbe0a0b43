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
// built with hit_limit = u_max_hit) and, with SSR_QUADS, u_quads (its children bounds, which the
// walk reads instead: one texel answers for 4 cells). Needs: u_size, u_top (top level),
// u_thickness, u_max_hit, and the defines of renderer/ssr/tracers.py (TRACER_*, SSR_HIZ_UNIT,
// SSR_BIG, and SSR_QUADS_UNIT / SSR_HELD_TEXELS with SSR_QUADS).
#ifndef SSR_TRACE_GLSL
#define SSR_TRACE_GLSL

#if !defined(SSR_BIG) || !defined(SSR_HIZ_UNIT) || !defined(TRACER_HIZ)
#error "trace.glsl needs the defines of renderer.ssr.tracers.defines()"
#endif
#define SSR_MIN_D 1e-12

layout(binding = SSR_HIZ_UNIT) uniform sampler2D u_hiz;
#ifdef SSR_QUADS
#if !defined(SSR_QUADS_UNIT) || !defined(SSR_HELD_TEXELS)
#error "SSR_QUADS needs SSR_QUADS_UNIT and SSR_HELD_TEXELS: renderer.ssr.tracers.defines()"
#endif
layout(binding = SSR_QUADS_UNIT) uniform sampler2D u_quads;  // float words read as bits
#endif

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
#ifdef SSR_COUNT_KINDS
    int kinds[SSR_KINDS];
#endif
};

Hit no_hit() {
    Hit h; h.hit = false; h.fetches = 0; h.cell = ivec2(-1);
#ifdef SSR_COUNT_KINDS
    for (int k = 0; k < SSR_KINDS; k++) h.kinds[k] = 0;
#endif
    return h;
}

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
    Hit h = no_hit();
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

// The level-0 pixel the march is in at parameter t, when t lies strictly inside its span on both
// axes (false otherwise, e.g. t on a grid line, or floor() rounding to a neighbour), and its entry
// parameter: the grid line it entered through, the value the march carries (c0: the origin's).
bool pixel_at(SRay r, float t, ivec2 c0, out ivec2 p, out float t_in) {
    p = ivec2(floor(r.o + t * r.d));
    float ex = p.x == c0.x ? -SSR_BIG : tb_x(r, r.s.x > 0 ? p.x : p.x + 1);
    float ey = p.y == c0.y ? -SSR_BIG : tb_y(r, r.s.y > 0 ? p.y : p.y + 1);
    t_in = max(ex, ey);
    return ex < t && ey < t && t < tb_x(r, next_line(p.x, r.s.x, 0))
        && t < tb_y(r, next_line(p.y, r.s.y, 0));
}

// Level choice of the walk (cost only, never which pixel is hit): after skipping a cell it climbs
// unless the ray passed the cell's minimum by less than SSR_ASCENT_MARGIN of the cell's depth
// spread (max - min: a nearby coarser cell likely holds nearer depth); after failing a cell it
// descends two levels when the ray is already behind the cell's minimum by SSR_DEEP_DESCENT of
// the spread (the next finer cell would most likely fail too).
const float SSR_ASCENT_MARGIN = 0.5;
const float SSR_DEEP_DESCENT = 0.6;

// The harness's kind counters (renderer/ssr_harness/rays.py KINDS): compiled in only where
// SSR_COUNT_KINDS is defined (rays.comp's counting build), never in a pass.
#ifdef SSR_COUNT_KINDS
#define SSR_KIND(h, k) h.kinds[k]++
#else
#define SSR_KIND(h, k)
#endif

// Harness only (renderer/ssr_harness/layouts.py): the same walk, counting the texel reads it
// would make over another layout of the same pyramid. The values, and so every decision and
// hit, stay this walk's; a cell's read counts only when its texel is not one the walk holds.
// SSR_LAYOUT_PAIRS: a texel holds cells (2i, j) and (2i + 1, j) of a level (min and max, the
// 128 bits of one RGBA32F texel). SSR_LAYOUT_QUADS: the parent's texel holds its 4 children
// (256 bits: more than a GL texel, so an estimate for a quantised layout, which would fail more
// tests) and a hit reads the exact level-0 depth once more. Held: the texel read last
// (SSR_LAYOUT_HOLD == SSR_HOLD_LAST), or the last one read at each level (SSR_HOLD_LEVELS).
#if defined(SSR_LAYOUT) && !(defined(SSR_LAYOUT_QUADS) && defined(SSR_LAYOUT_HOLD))
#error "SSR_LAYOUT needs SSR_LAYOUT_<NAME> and SSR_LAYOUT_HOLD: renderer.ssr_harness.rays.layout_defines()"
#endif
#if defined(SSR_LAYOUT) && !(defined(SSR_HOLD_LAST) && defined(SSR_LAYOUT_LEVELS) && defined(SSR_COUNT_KINDS))
#error "SSR_LAYOUT needs SSR_HOLD_<NAME>, SSR_LAYOUT_LEVELS and the counting build: renderer.ssr_harness.rays.layout_defines()"
#endif
#if defined(SSR_LAYOUT) && defined(SSR_QUADS)
#error "SSR_LAYOUT counts over the RG32F walk's reads: build it without SSR_QUADS (layout_defines)"
#endif

// Stackless min-Z walk. At level L the ray is in cell (c >> L). If its depth span over that cell
// stays in front of the cell's minimum, or behind its (hittable) maximum + thickness, no pixel in
// the cell can be hit: it skips the cell (and climbs, see above); otherwise it descends. At level
// 0 it applies the thickness test: hit, or step on. Two more moves that skip only pixels which
// cannot be hit, so the hits stay the march's:
// - It remembers the last coarse cell it failed (index, level, min, max): climbing back into it
//   (a re-test over the ray's shorter remaining span) reads the remembered values, no fetch.
// - On failing a cell whose depth range the ray has not reached yet at t, it moves to the pixel
//   where the ray enters [min, max + thickness] (found by pixel_at), once the floats confirm
//   that the ray's depth at that pixel's entry is still outside the range: every pixel before it
//   spans depths between the current one and that one (ray_depth is monotone in t).
// With SSR_QUADS it reads a coarse cell's bounds from its parent's texel of u_quads (the top's
// and level 0's from u_hiz), and holds the last SSR_HELD_TEXELS texels it read: a sibling's
// test, or the parent level's again after a descent, is then free. Those bounds are
// outward-rounded halves, so it may fail a few more cells, never skip one it would not.
Hit trace_hiz(SRay r, int start_level, int max_iterations) {
    Hit h = no_hit();
    ivec2 c; float t;
    if (!first_cell(r, c, t)) return h;
    ivec2 c0 = ivec2(floor(r.o));
    int level = clamp(start_level, 0, u_top);
    float za = ray_depth(r, t);  // ray depth at t, carried along (same value as recomputing)
    bool deeper = r.dk <= 0.0;   // the ray's depth does not decrease along it
    int kl = -1; ivec2 kc = ivec2(0); vec2 km = vec2(0.0);  // the remembered cell (kl -1: none)
#ifdef SSR_QUADS
    vec4 held[SSR_HELD_TEXELS];   // the texels read last, newest first
    ivec2 held_at[SSR_HELD_TEXELS];  // (x | level << 16, y) of each; -1: none
    for (int k = 0; k < SSR_HELD_TEXELS; k++) { held[k] = vec4(0.0); held_at[k] = ivec2(-1); }
#endif
#ifdef SSR_LAYOUT
    int held_level = -1; ivec2 held_texel = ivec2(-1);
    ivec2 held_at[SSR_LAYOUT_LEVELS];
    for (int k = 0; k < SSR_LAYOUT_LEVELS; k++) held_at[k] = ivec2(-1);
#endif
#ifdef SSR_COUNT_KINDS
    int how = SSR_KIND_START;  // how the walk reached the cell it tests next
#endif
    for (int i = 0; i < max_iterations; i++) {
        if (!on_screen(c)) return h;
        ivec2 cl = c >> level;
        int bx = next_line(cl.x, r.s.x, level), by = next_line(cl.y, r.s.y, level);
        float tx = tb_x(r, bx), ty = tb_y(r, by);
        float te = min(tx, ty), tc = min(te, r.t_end);
        float zb = ray_depth(r, tc);
        float lo = min(za, zb), hi = max(za, zb);
        bool fetched = !(kl == level && all(equal(cl, kc)));
        vec2 mm = km;
        if (fetched) {
#ifdef SSR_QUADS
            if (level == 0 || level == u_top) {
                mm = texelFetch(u_hiz, cl, level).rg; h.fetches++; SSR_KIND(h, how);
            } else {
                ivec2 pt = cl >> 1, q = cl & 1;
                ivec2 key = ivec2(pt.x | (level << 16), pt.y);
                vec4 quad = vec4(0.0);
                bool held_now = false;  // constant indices only: the held texels stay registers
                for (int k = 0; k < SSR_HELD_TEXELS; k++)
                    if (all(equal(held_at[k], key))) { quad = held[k]; held_now = true; }
                if (held_now) SSR_KIND(h, SSR_KIND_HELD);
                else {
                    quad = texelFetch(u_quads, pt, level - 1); h.fetches++; SSR_KIND(h, how);
                    for (int k = SSR_HELD_TEXELS - 1; k > 0; k--) {
                        held[k] = held[k - 1]; held_at[k] = held_at[k - 1];
                    }
                    held[0] = quad; held_at[0] = key;
                }
                mm = unpackHalf2x16(floatBitsToUint(quad[q.x + 2 * q.y]));
            }
#else
            mm = texelFetch(u_hiz, cl, level).rg;
#endif
#ifdef SSR_LAYOUT
            int tl = level; ivec2 tt = ivec2(cl.x >> 1, cl.y);
#if SSR_LAYOUT == SSR_LAYOUT_QUADS
            // A cell's bounds are in its parent's texel; the top's in a texel of a notional level
            // above it (its own texel would hold 5 cells' bounds, and make a descent from the
            // top look free).
            tl = level + 1; tt = cl >> 1;
#endif
#if SSR_LAYOUT_HOLD == SSR_HOLD_LAST
            bool held = held_level == tl && all(equal(held_texel, tt));
#else
            bool held = all(equal(held_at[tl], tt));
#endif
            held_level = tl; held_texel = tt; held_at[tl] = tt;
            if (!held) { h.fetches++; SSR_KIND(h, how); } else SSR_KIND(h, SSR_KIND_HELD);
#elif !defined(SSR_QUADS)
            h.fetches++;
            SSR_KIND(h, how);
#endif
        } else SSR_KIND(h, SSR_KIND_REUSED);
        float top = mm.y + u_thickness;
        if (level == 0) {
            if (occludes(za, zb, mm.x)) {
#if defined(SSR_LAYOUT) && SSR_LAYOUT == SSR_LAYOUT_QUADS
                h.fetches++; SSR_KIND(h, SSR_KIND_LEVEL0);  // the exact depth behind the bounds
#endif
                h.hit = true; h.cell = c; SSR_KIND(h, SSR_KIND_FINAL);
                return h;
            }
        } else if (hi >= mm.x && lo <= top) {
            int down = 1;
            if (fetched) {
                SSR_KIND(h, SSR_KIND_FAILED);
                kl = level; kc = cl; km = mm;
                if (deeper ? za < mm.x : za > top) {
                    ivec2 p; float tin;
                    bool ok = pixel_at(r, (1.0 / (deeper ? mm.x : top) - r.k0) / r.dk, c0, p, tin);
                    float zin = ray_depth(r, tin);
                    if (ok && tin > t && tin < te && (deeper ? zin < mm.x : zin > top)) {
                        c = p; t = tin; za = zin; SSR_KIND(h, SSR_KIND_ADVANCE);
                    }
                } else if (level >= 2 && lo - mm.x >= SSR_DEEP_DESCENT * max(mm.y - mm.x, 0.0)) {
                    down = 2; SSR_KIND(h, SSR_KIND_DOUBLE_DESCENT);
                }
            }
            level -= down;
#ifdef SSR_COUNT_KINDS
            how = level == 0 ? SSR_KIND_LEVEL0 : SSR_KIND_DESCENT;
#endif
            continue;
        } else if (hi >= mm.x) SSR_KIND(h, SSR_KIND_BEHIND);
        if (te >= r.t_end) return h;
        if (level == 0) {  // plain DDA step, as the march
            if (tx < ty) c.x += r.s.x; else c.y += r.s.y;
        } else if (tx < ty) { c.x = r.s.x > 0 ? bx : bx - 1; c.y = cell_y_at(r, tx, c0.y, true); }
        else { c.y = r.s.y > 0 ? by : by - 1; c.x = cell_x_at(r, ty, c0.x, false); }
        t = te;
        za = zb;
        // Climb, unless the skip was narrow (a fetched coarse cell passed by a small margin) and
        // the parent is not the remembered cell (whose re-test is free).
        float margin = hi < mm.x ? mm.x - hi : lo - top;
        bool narrow = fetched && level > 0 && margin < SSR_ASCENT_MARGIN * (mm.y - mm.x);
        bool up = !narrow || (kl == level + 1 && all(equal(cl >> 1, kc)));
        int next = min(level + (up ? 1 : 0), u_top);
#ifdef SSR_COUNT_KINDS
        how = next == 0 ? SSR_KIND_LEVEL0 : next > level ? SSR_KIND_ASCENT : SSR_KIND_LATERAL;
#endif
        level = next;
    }
    return h;
}

#endif

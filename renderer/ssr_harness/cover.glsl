// The fetch count of a perfect min-Z walk, for explaining the walk's cost (harness only): from
// each position it skips the largest pyramid cell that can be skipped there, as if it knew which
// one without reading any other (the probes are not counted), and counts one fetch per skip plus
// one for the hit pixel. A larger cell can be skipped only if every smaller one at the same
// position can, so this is the fewest fetches of any walk over the pyramid that skips whole cells
// from its position; trace_hiz pays more for the tests it fails. Needs trace.glsl.
Hit trace_cover(SRay r, int max_steps) {
    Hit h = no_hit();
    ivec2 c; float t;
    if (!first_cell(r, c, t)) return h;
    ivec2 c0 = ivec2(floor(r.o));
    float za = ray_depth(r, t);
    for (int i = 0; i < max_steps; i++) {
        if (!on_screen(c)) return h;
        int level = u_top;
        float tx, ty, te, zb;
        int bx, by;
        for (; level >= 0; level--) {
            ivec2 cl = c >> level;
            bx = next_line(cl.x, r.s.x, level); by = next_line(cl.y, r.s.y, level);
            tx = tb_x(r, bx); ty = tb_y(r, by);
            te = min(tx, ty);
            zb = ray_depth(r, min(te, r.t_end));
            vec2 mm = texelFetch(u_hiz, cl, level).rg;
            bool can_hit = level == 0 ? occludes(za, zb, mm.x)
                                      : max(za, zb) >= mm.x && min(za, zb) <= mm.y + u_thickness;
            if (!can_hit) break;
        }
        h.fetches++;
        if (level < 0) { h.hit = true; h.cell = c; return h; }
        if (te >= r.t_end) return h;
        if (level == 0) {
            if (tx < ty) c.x += r.s.x; else c.y += r.s.y;
        } else if (tx < ty) { c.x = r.s.x > 0 ? bx : bx - 1; c.y = cell_y_at(r, tx, c0.y, true); }
        else { c.y = r.s.y > 0 ? by : by - 1; c.x = cell_x_at(r, ty, c0.x, false); }
        t = te;
        za = zb;
    }
    return h;
}

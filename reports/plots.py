"""Speed against error, drawn from the report's numbers (matplotlib, inline SVG).

A screen-space method is a point (its time, its error against the reference); Mitsuba is a
curve: its RMSE falls as s / sqrt(spp), so with t seconds per sample the error after time T is
s / sqrt(T / t). ``s`` comes from the reference's own variance (the RMSE noise floor at its spp).
"""
from __future__ import annotations

import io
import math


def mitsuba_curve(floor_rmse: float, spp: int, seconds: float, times: list[float]):
    """RMSE of a Mitsuba render that ran for each time in ``times`` (same scene, same machine)."""
    if floor_rmse <= 0 or spp <= 0 or seconds <= 0:
        return []
    s = floor_rmse * math.sqrt(spp)
    per_sample = seconds / spp
    return [s / math.sqrt(max(t / per_sample, 1e-12)) for t in times]


def speed_vs_error_svg(points: list[dict], curves: list[dict], title: str,
                       front: list[dict] | None = None) -> str:
    """points: {label, seconds, rmse}; curves: {label, floor_rmse, spp, seconds}; front: the
    points on the Pareto front, in order of time (drawn as a step line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 3.4), dpi=100)
    ts = [p["seconds"] for p in points if p["seconds"] > 0] + [c["seconds"] for c in curves]
    if not ts:
        plt.close(fig)
        return ""
    lo, hi = min(ts) / 10, max(ts) * 10
    grid = [lo * (hi / lo) ** (i / 60) for i in range(61)]
    for c in curves:
        ys = mitsuba_curve(c["floor_rmse"], c["spp"], c["seconds"], grid)
        if ys:
            ax.plot(grid, ys, "-", lw=1.2, label=c["label"])
    series: dict[str, list] = {}
    for p in points:
        if p["seconds"] > 0 and p["rmse"] is not None and p["rmse"] > 0:
            series.setdefault(p.get("series"), []).append(p)
    for name, ps in series.items():
        if name is None:  # the default settings: one labelled marker each
            for p in ps:
                ax.plot([p["seconds"]], [p["rmse"]], "o", ms=7, label=f"{p['label']} (default)")
        else:  # a knob's values: a connected series
            ps = sorted(ps, key=lambda p: p["seconds"])
            ax.plot([p["seconds"] for p in ps], [p["rmse"] for p in ps], ".--", ms=5, lw=0.8,
                    label=f"{name}: {ps[0]['label'].split(' ', 1)[1].split('=')[0]} sweep")
    if front and len(front) > 1:
        xs, ys = [], []
        for p in front:  # a step: nothing left of a front point and below it is reachable
            if xs:
                xs.append(p["seconds"])
                ys.append(ys[-1])
            xs.append(p["seconds"])
            ys.append(p["rmse"])
        ax.plot(xs, ys, "-", color="black", lw=0.8, alpha=0.6, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.25)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    plt.close(fig)
    svg = buf.getvalue()
    return svg[svg.index("<svg"):]


def waterfall_svg(terms: list[dict], total: float, *, width: int = 460, bar: int = 18) -> str:
    """The error budget as a waterfall: one bar per term (mean radiance, signed) starting where
    the previous one ended, and the total; red adds light (too bright), blue removes it. Drawn
    by hand: a few rectangles per comparison, no plotting library in the report's hot loop."""
    from html import escape

    ends, level = [], 0.0
    for t in terms:
        ends.append((level, level + t["mean"]))
        level += t["mean"]
    ends.append((0.0, total))
    lo = min(min(a, b) for a, b in ends + [(0.0, 0.0)])
    hi = max(max(a, b) for a, b in ends + [(0.0, 0.0)])
    span = (hi - lo) or 1.0
    label_w, pad = 110, 8
    plot_w = width - label_w - 2 * pad - 70
    x = lambda v: label_w + pad + (v - lo) / span * plot_w  # noqa: E731
    rows = [(t["name"], a, b) for t, (a, b) in zip(terms, ends)] + [("total", *ends[-1])]
    h = bar * len(rows) + 2 * pad
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{h}" '
           f'font-size="11" font-family="sans-serif" role="img" aria-label="error budget">',
           f'<line x1="{x(0):.1f}" y1="{pad - 2}" x2="{x(0):.1f}" y2="{h - pad + 2}" '
           'stroke="#888" stroke-width="1"/>']
    for i, (name, a, b) in enumerate(rows):
        y = pad + i * bar
        colour = "#555" if name == "total" else ("#c0392b" if b >= a else "#2c6fbb")
        left, right = sorted((x(a), x(b)))
        out.append(f'<text x="{label_w}" y="{y + bar * 0.7:.1f}" text-anchor="end">'
                   f'{escape(name)}</text>')
        out.append(f'<rect x="{left:.1f}" y="{y + 3}" width="{max(right - left, 1.0):.1f}" '
                   f'height="{bar - 6}" fill="{colour}"><title>{escape(name)}: '
                   f'{b - a:+.4g}</title></rect>')
        out.append(f'<text x="{max(right, left + 1) + 4:.1f}" y="{y + bar * 0.7:.1f}">'
                   f'{b - a:+.3g}</text>')
    out.append("</svg>")
    return "".join(out)

"""Speed against error, drawn from the report's numbers (inline SVG, drawn by hand).

A screen-space method is a point (its time, its error against the reference); Mitsuba is a
curve: its RMSE falls as s / sqrt(spp), so with t seconds per sample the error after time T is
s / sqrt(T / t). ``s`` comes from the reference's own variance (the RMSE noise floor at its spp).
That is the independent-sample rate. The library's multijitter references converge faster than
it (their variance grows by 2.1-3.2x per halving of the samples, not 2x), so back from the
reference's count their error at a shorter time is at least the curve's: the curve favours
Mitsuba, never the screen-space method. ``ssgi sweep`` fits the rate instead.
"""
from __future__ import annotations

import itertools
import math


def mitsuba_curve(floor_rmse: float, spp: int, seconds: float, times: list[float]):
    """RMSE of a Mitsuba render that ran for each time in ``times`` (same scene, same machine)."""
    if floor_rmse <= 0 or spp <= 0 or seconds <= 0:
        return []
    s = floor_rmse * math.sqrt(spp)
    per_sample = seconds / spp
    return [s / math.sqrt(max(t / per_sample, 1e-12)) for t in times]


#: Colours of the plot's series, in order (matplotlib's tab10, so the report keeps its look).
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")


class LogAxes:
    """Log-log mapping of (seconds, RMSE) into a plot rectangle, with decade ticks."""

    def __init__(self, xs, ys, box):
        self.box = box  # left, top, width, height in pixels
        self.x_range = self._decades(xs)
        self.y_range = self._decades(ys)

    @staticmethod
    def _decades(values):
        lo, hi = math.log10(min(values)), math.log10(max(values))
        if hi - lo < 1e-9:
            lo, hi = lo - 0.5, hi + 0.5
        pad = 0.04 * (hi - lo)
        return lo - pad, hi + pad

    def x(self, v: float) -> float:
        lo, hi = self.x_range
        return self.box[0] + (math.log10(v) - lo) / (hi - lo) * self.box[2]

    def y(self, v: float) -> float:
        lo, hi = self.y_range
        return self.box[1] + self.box[3] - (math.log10(v) - lo) / (hi - lo) * self.box[3]

    @staticmethod
    def ticks(rng) -> list[int]:
        return list(range(math.ceil(rng[0]), math.floor(rng[1]) + 1))

    def inside(self, x: float, y: float) -> bool:
        left, top, w, h = self.box
        return left - 0.5 <= x <= left + w + 0.5 and top - 0.5 <= y <= top + h + 0.5


def _decade_label(e: int) -> str:
    return f"1e{e}" if e < -2 or e > 3 else f"{10.0 ** e:g}"


def _polyline(ax: LogAxes, pts, colour: str, width: float, dash: str = "") -> str:
    # A log axis has no place for 0 (an exact point: furnace's AO at 4 samples has RMSE 0)
    coords = [(ax.x(a), ax.y(b)) for a, b in pts if a > 0 and b > 0]
    coords = [c for c in coords if ax.inside(*c)]
    if len(coords) < 2:
        return ""
    d = " ".join(f"{x:.1f},{y:.1f}" for x, y in coords)
    dash = f' stroke-dasharray="{dash}"' if dash else ""
    return (f'<polyline points="{d}" fill="none" stroke="{colour}" '
            f'stroke-width="{width}"{dash}/>')


def speed_vs_error_svg(points: list[dict], curves: list[dict], title: str,
                       front: list[dict] | None = None, *, width: int = 520,
                       height: int = 340) -> str:
    """points: {label, seconds, rmse[, series]}; curves: {label, floor_rmse, spp, seconds};
    front: the points on the Pareto front, in order of time (drawn as a step line). Log-log,
    drawn by hand as the waterfall is: the report draws one per scene and layer, and a
    plotting library's layout cost more than the report's metrics."""
    from html import escape

    ts = [p["seconds"] for p in points if p["seconds"] > 0] + [c["seconds"] for c in curves]
    if not ts:
        return ""
    lo, hi = min(ts) / 10, max(ts) * 10
    grid = [lo * (hi / lo) ** (i / 60) for i in range(61)]
    lines = []  # (label, colour, [(t, rmse)], style)
    colours = itertools.cycle(PALETTE)
    for c in curves:
        ys = mitsuba_curve(c["floor_rmse"], c["spp"], c["seconds"], grid)
        if ys:
            lines.append((c["label"], next(colours), list(zip(grid, ys)), "curve"))
    series: dict = {}
    for p in points:
        if p["seconds"] > 0 and p["rmse"] is not None and p["rmse"] > 0:
            series.setdefault(p.get("series"), []).append(p)
    for name, ps in series.items():
        if name is None:  # the default settings: one labelled marker each
            for p in ps:
                lines.append((f"{p['label']} (default)", next(colours),
                              [(p["seconds"], p["rmse"])], "marker"))
        else:  # a knob's values: a connected series
            ps = sorted(ps, key=lambda p: p["seconds"])
            knob = ps[0]["label"].split(" ", 1)[1].split("=")[0]
            lines.append((f"{name}: {knob} sweep", next(colours),
                          [(p["seconds"], p["rmse"]) for p in ps], "series"))
    step = []
    if front and len(front) > 1:
        for p in front:  # a step: nothing left of a front point and below it is reachable
            if step:
                step.append((p["seconds"], step[-1][1]))
            step.append((p["seconds"], p["rmse"]))
        lines.append(("Pareto front", "#000000", step, "front"))
    xs = [a for _, _, pts, _ in lines for a, _ in pts]
    ys = [b for _, _, pts, _ in lines for _, b in pts if b > 0]
    if not xs or not ys:
        return ""
    left, top, right, bottom = 62, 24, 12, 40
    ax = LogAxes(xs, ys, (left, top, width - left - right, height - top - bottom))
    bx, by, bw, bh = ax.box
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-size="10" font-family="sans-serif" role="img" '
           f'aria-label="{escape(title)}">',
           f'<text x="{width / 2:.1f}" y="14" text-anchor="middle" font-size="11">'
           f'{escape(title)}</text>',
           f'<rect x="{bx}" y="{by}" width="{bw}" height="{bh}" fill="none" stroke="#333"/>']
    for e in ax.ticks(ax.x_range):
        x = ax.x(10.0 ** e)
        out.append(f'<line x1="{x:.1f}" y1="{by}" x2="{x:.1f}" y2="{by + bh}" stroke="#ddd"/>')
        out.append(f'<text x="{x:.1f}" y="{by + bh + 13}" text-anchor="middle">'
                   f'{_decade_label(e)}</text>')
    for e in ax.ticks(ax.y_range):
        y = ax.y(10.0 ** e)
        out.append(f'<line x1="{bx}" y1="{y:.1f}" x2="{bx + bw}" y2="{y:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{bx - 4}" y="{y + 3:.1f}" text-anchor="end">'
                   f'{_decade_label(e)}</text>')
    out.append(f'<text x="{bx + bw / 2:.1f}" y="{height - 8}" text-anchor="middle">'
               'time (s)</text>')
    out.append(f'<text transform="translate(14 {by + bh / 2:.1f}) rotate(-90)" '
               'text-anchor="middle">RMSE against the reference</text>')
    for label, colour, pts, style in lines:
        if style == "curve":
            out.append(_polyline(ax, pts, colour, 1.2))
        elif style == "front":
            out.append(_polyline(ax, pts, colour, 0.8).replace("/>", ' opacity="0.6"/>'))
        else:
            if style == "series":
                out.append(_polyline(ax, pts, colour, 0.8, "4 3"))
            r = 3.5 if style == "marker" else 2.5
            for a, b in pts:
                out.append(f'<circle cx="{ax.x(a):.1f}" cy="{ax.y(b):.1f}" r="{r}" '
                           f'fill="{colour}"><title>{escape(label)}: {a:.3g} s, RMSE '
                           f'{b:.3g}</title></circle>')
    legend_y = by + 6
    for label, colour, _, style in lines:  # top right, inside the axes
        x0 = bx + bw - 190
        if style == "marker":
            out.append(f'<circle cx="{x0 + 7}" cy="{legend_y + 4}" r="3.5" fill="{colour}"/>')
        else:
            dash = ' stroke-dasharray="4 3"' if style == "series" else ""
            out.append(f'<line x1="{x0}" y1="{legend_y + 4}" x2="{x0 + 14}" '
                       f'y2="{legend_y + 4}" stroke="{colour}" stroke-width="2"{dash}/>')
        out.append(f'<text x="{x0 + 18}" y="{legend_y + 7}" font-size="8">{escape(label)}</text>')
        legend_y += 11
    out.append("</svg>")
    return "".join(o for o in out if o)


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

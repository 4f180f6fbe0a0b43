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


def speed_vs_error_svg(points: list[dict], curves: list[dict], title: str) -> str:
    """points: {label, seconds, rmse}; curves: {label, floor_rmse, spp, seconds}."""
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
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    plt.close(fig)
    svg = buf.getvalue()
    return svg[svg.index("<svg"):]

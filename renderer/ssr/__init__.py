"""Screen-space reflections: linear DDA march and stackless min-Z walk, mirror and GGX.

``SSRPass`` is the pipeline's pass; ``trace_rays`` / ``RayTracer`` run the same tracers on given
screen-space rays; ``fetch_stats`` gives the deterministic cost counters; ``benchmark`` times
the two tracers (wall time, reported and never asserted).
"""
from .pass_ import SETTINGS, SSRPass
from .rays import TRACERS, RayTracer, trace_rays, trace_view_rays
from .stats import benchmark, fetch_stats

__all__ = ["SETTINGS", "SSRPass", "TRACERS", "RayTracer", "trace_rays", "trace_view_rays", "fetch_stats",
           "benchmark"]

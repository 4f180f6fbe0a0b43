"""The SSR test and benchmark harness: the pass's tracers on given rays, and a ``Renderer``.

``trace_rays`` / ``RayTracer`` run ``renderer/ssr/trace.glsl`` on given screen-space rays and
``trace_view_rays`` the pass's ray set-up on view-space rays (``rays.py``); ``fetch_stats`` gives
the deterministic cost counters (fetches per ray, the walk's fetches by kind from a counting
build of rays.comp, the perfect walk's count of ``cover.glsl``) and ``benchmark`` times the two
tracers (wall time, reported and never asserted; ``stats.py``); ``fields.py`` draws depth buffers and rays, ``frames.py`` builds
G-buffer frames of a scene. The harness depends on the pass (:mod:`renderer.ssr`), never the
other way round.
"""
from .rays import RayTracer, trace_rays, trace_view_rays
from .stats import benchmark, fetch_stats

__all__ = ["RayTracer", "trace_rays", "trace_view_rays", "fetch_stats", "benchmark"]

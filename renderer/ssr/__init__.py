"""Screen-space reflections: linear DDA march and stackless min-Z walk, mirror and GGX.

The pass only: ``SSRPass`` (what the pipeline runs for ``ssr-linear`` and ``ssr-hiz``), its
``SETTINGS`` and the tracer ids ``TRACERS``. The GLSL is ``ssr.comp`` with ``trace.glsl`` (the
tracers) and ``setup.glsl`` (view ray to screen ray); ``tracers.py`` holds the defines every
includer of ``trace.glsl`` gets. The harness that runs the same tracers on given rays, counts
fetches and times the pass is :mod:`renderer.ssr_harness`; nothing here imports it.
"""
from .pass_ import SETTINGS, SSRPass
from .tracers import TRACERS

__all__ = ["SETTINGS", "SSRPass", "TRACERS"]

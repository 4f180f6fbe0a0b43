"""Screen-space reflections: linear DDA march and stackless min-Z walk, mirror and GGX."""
from .rays import TRACERS, RayTracer, trace_rays

__all__ = ["TRACERS", "RayTracer", "trace_rays"]

"""What every shader that includes ``trace.glsl`` is given: the tracer ids, the pyramid's
texture unit and the tracers' stand-in for infinity.

The SSR pass (``pass_.py``) and the test harness (:mod:`renderer.ssr_harness`) both inject
:func:`defines`; ``trace.glsl`` declares ``u_hiz`` at ``SSR_HIZ_UNIT`` and selects on the
``TRACER_*`` values. Defined here, once, and never restated in GLSL.
"""
from __future__ import annotations

TRACERS = {"linear": 0, "hiz": 1}  # tracer name -> TRACER_LINEAR / TRACER_HIZ
SSR_HIZ_UNIT = 1  # texture unit of the min/max pyramid (trace.glsl's u_hiz)
# A finite stand-in for infinity (GLSL has no Inf literal, and Inf arithmetic risks NaN): an
# "infinite" thickness or hit depth, and the ray parameter of a grid line the ray never meets.
SSR_BIG = 1e30


def defines() -> dict:
    """The ``#define``s ``trace.glsl`` needs."""
    return {"TRACER_LINEAR": TRACERS["linear"], "TRACER_HIZ": TRACERS["hiz"],
            "SSR_HIZ_UNIT": SSR_HIZ_UNIT, "SSR_BIG": SSR_BIG}

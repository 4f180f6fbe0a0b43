"""What every shader that includes ``trace.glsl`` is given: the tracer ids, the pyramid's
texture units, how much of it the walk holds, and the tracers' stand-in for infinity.

The SSR pass (``pass_.py``), the ray-traced GI (:mod:`renderer.raygi`) and the test harness
(:mod:`renderer.ssr_harness`) inject :func:`defines`; ``trace.glsl`` declares ``u_hiz`` at
``SSR_HIZ_UNIT`` (and ``u_quads`` at ``SSR_QUADS_UNIT``) and selects on the ``TRACER_*`` values.
Defined here, once, and never restated in GLSL.
"""
from __future__ import annotations

TRACERS = {"linear": 0, "hiz": 1}  # tracer name -> TRACER_LINEAR / TRACER_HIZ
SSR_HIZ_UNIT = 1  # texture unit of the min/max pyramid (trace.glsl's u_hiz)
SSR_QUADS_UNIT = 7  # texture unit of its children bounds (u_quads; the passes use 2..6)
# What the walk reads (renderer/hiz): "rg", the RG32F pyramid, one cell per fetch; "quads", the
# coarse cells' children bounds, 4 cells per fetch (rounded outwards; level 0 and the top read
# exactly), holding the last SSR_HELD_TEXELS texels it read. The hits are the same while
# max_iterations does not cut a walk short (the rounding adds iterations: at 8-32 the two
# differ on some pixels, from 64 on none at 128x128). "rg" is the default: on llvmpipe the
# quads walk makes ~21-33 % fewer fetches yet runs slower (renderer/ssr_harness/layouts.py).
PYRAMIDS = ("rg", "quads")
SSR_HELD_TEXELS = 3
# A finite stand-in for infinity (GLSL has no Inf literal, and Inf arithmetic risks NaN): an
# "infinite" thickness or hit depth, and the ray parameter of a grid line the ray never meets.
SSR_BIG = 1e30


def defines(pyramid: str = "rg") -> dict:
    """The ``#define``s ``trace.glsl`` needs, for a walk over ``pyramid`` (:data:`PYRAMIDS`)."""
    if pyramid not in PYRAMIDS:
        raise ValueError(f"pyramid must be one of {', '.join(PYRAMIDS)}; got {pyramid!r}")
    out = {"TRACER_LINEAR": TRACERS["linear"], "TRACER_HIZ": TRACERS["hiz"],
           "SSR_HIZ_UNIT": SSR_HIZ_UNIT, "SSR_BIG": SSR_BIG}
    if pyramid == "quads":
        out.update(SSR_QUADS=1, SSR_QUADS_UNIT=SSR_QUADS_UNIT, SSR_HELD_TEXELS=SSR_HELD_TEXELS)
    return out


def bind(hiz) -> None:
    """Binds ``hiz`` where ``trace.glsl`` reads it (its children bounds, when it has them)."""
    hiz.use(SSR_HIZ_UNIT, SSR_QUADS_UNIT if hiz.quads is not None else None)

"""llvmpipe's loop limit, found rather than suffered.

Mesa's CPU driver ends every loop of a shader invocation once that invocation has run 65,535
loop iterations in all (gallivm's ``LP_MAX_TGSI_LOOP_ITERATIONS``), and the shader then goes on
with what it had summed: ssr-linear at 1,024 rays on glossy-ramp at 64x64 lost 8.6 % of its
reflection, and a user's AO of 10,000 samples read a mean bias of -0.43 instead of -0.12, each
with exit 0. Every fragment and compute shader's ``main`` is therefore wrapped
(:func:`renderer.glsl.source`), but for the G-buffer's and the shadow maps' (no loops, and a
buffer write would turn off a GPU's early depth test in those depth-tested passes): after the
pass's own, ``common/loop_limit.glsl`` runs a loop of
:data:`LOOP_LIMIT_PROBE` iterations read from a buffer (no compiler can fold it) and counts the
invocations in which fewer ran. :meth:`renderer.pipeline.Renderer.render` zeroes the count
before its runs and fails the render when it is not 0. On a GPU's driver nothing is ever
counted.
"""
from __future__ import annotations

import numpy as np

from .errors import RendererError

#: The SSBO binding point of the count (the passes' own take 0-5).
LOOP_LIMIT_BINDING = 7
#: Iterations of the probe loop: two, so that a limit reached leaves it at one.
LOOP_LIMIT_PROBE = 2
#: llvmpipe's loop iterations per shader invocation, for the message.
LLVMPIPE_ITERATIONS = 65535
GLSL = "common/loop_limit.glsl"

_buffers: dict = {}  # id(ctx) -> (ctx, buffer)


def defines() -> dict:
    return {"LOOP_LIMIT_BINDING": LOOP_LIMIT_BINDING}  # the probe's count is in the buffer


def _buffer(ctx):
    entry = _buffers.get(id(ctx))
    if entry is None or entry[0] is not ctx:
        entry = _buffers[id(ctx)] = (ctx, ctx.buffer(reserve=8))
    return entry[1]


def arm(ctx) -> None:
    """Zero the count and bind it where every shader reads it."""
    buf = _buffer(ctx)
    buf.write(np.array([0, LOOP_LIMIT_PROBE], dtype=np.uint32).tobytes())
    buf.bind_to_storage_buffer(LOOP_LIMIT_BINDING)


def hits(ctx) -> int:
    """Shader invocations that reached the limit since :func:`arm`."""
    return int(np.frombuffer(_buffer(ctx).read(4), dtype=np.uint32)[0])


def check(ctx, method: str) -> None:
    """Fail a render in which some invocation reached the limit."""
    n = hits(ctx)
    if n:
        raise RendererError(
            f"render {method}: {n} shader invocations reached llvmpipe's "
            f"{LLVMPIPE_ITERATIONS:,} loop iterations, after which Mesa ends their loops and "
            "the shader goes on with partial sums: lower the settings that multiply its loops "
            "(rays, samples, steps, directions), or run on a GPU's driver")

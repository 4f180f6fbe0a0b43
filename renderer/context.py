"""One headless EGL OpenGL context per process, with GL errors checked after every pass.

Mesa's llvmpipe gives GL 4.5 core through EGL on CPU-only machines; NVIDIA's EGL does the same
on a GPU. Compute shaders need GL 4.3.
"""
from __future__ import annotations

import functools
import os

from .errors import GLError, RendererError

REQUIRED_GL = 430
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"


def debug_enabled() -> bool:
    """GL error checks after every pass: on in tests and with SSGI_GL_DEBUG=1."""
    return os.environ.get("SSGI_GL_DEBUG", "0") not in ("", "0") or "PYTEST_CURRENT_TEST" in os.environ


@functools.cache
def get_context():
    """The process-wide moderngl context (created on first use)."""
    import moderngl

    try:
        ctx = moderngl.create_context(standalone=True, backend="egl", require=REQUIRED_GL)
    except Exception as exc:  # noqa: BLE001 - moderngl raises bare Exception for EGL failures
        raise RendererError(f"cannot create a headless OpenGL {REQUIRED_GL // 100}."
                            f"{REQUIRED_GL % 100 // 10} context through EGL ({' '.join(str(exc).split())}); "
                            f"install the Debian packages {DEBIAN_PACKAGES}") from None
    check(ctx, "context creation")
    # moderngl's default frees no GL object with its Python object, and llvmpipe's textures are
    # host memory: every dropped renderer kept its G-buffer and shadow atlas (env-sky's 170 MB
    # a renderer at 128x128). The context collects the dead ones; release_dead() frees them on
    # this thread, the context's, never a finalizer on an evaluation thread.
    ctx.gc_mode = "context_gc"
    from . import loop_limit

    loop_limit.arm(ctx)  # every guarded shader reads its buffer, whoever runs it (the bench too)
    return ctx


def release_dead() -> int:
    """Free the GL objects whose Python objects are gone; call it on the context's thread (a
    renderer evicted, forgotten or about to be built). Returns how many.

    Not ``ctx.gc()``: an object released by hand leaves moderngl 5.13's ``InvalidObject`` in
    the queue when it dies, which has no ``release`` and made ``gc()`` raise."""
    dead, count = get_context().objects, 0
    while dead:
        release = getattr(dead.popleft(), "release", None)
        if release is not None:
            release()
            count += 1
    return count


def check(ctx, where: str) -> None:
    """Raise :class:`GLError` if GL has recorded an error (reading it also clears it)."""
    err = ctx.error
    if err != "GL_NO_ERROR":
        raise GLError(f"OpenGL error {err} after {where}")


def check_debug(ctx, where: str) -> None:
    if debug_enabled():
        check(ctx, where)


def info() -> dict:
    """Renderer, vendor and version strings, for benchmarks and reports."""
    ctx = get_context()
    return {k: ctx.info.get(k) for k in ("GL_RENDERER", "GL_VENDOR", "GL_VERSION")}


def max_texture_size() -> int:
    return int(get_context().info["GL_MAX_TEXTURE_SIZE"])


def check_size(width: int, height: int) -> None:
    limit = max_texture_size()
    if not (1 <= width <= limit and 1 <= height <= limit):
        raise RendererError(f"render size must be 1..{limit} per side (GL_MAX_TEXTURE_SIZE); "
                            f"got {width}x{height}")

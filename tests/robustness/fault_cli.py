"""``python -m tests.robustness.fault_cli FAULT ssgi-args...``: the real ``ssgi`` CLI with one
fault of the machine installed, for faults a test cannot provoke for real on any machine:

``gl-out-of-memory``
    every moderngl texture allocation raises ``moderngl.Error`` as a driver out of GPU memory
    does (``GL_OUT_OF_MEMORY``);
``gl-error``
    the same allocation raises another ``moderngl.Error`` (a driver fault: an internal error);
``bug``
    the scene translator raises a ``ZeroDivisionError`` (stands for any bug: an internal
    error, its traceback only with ``SSGI_DEBUG=1``).

Out of memory and a full disk are provoked for real (``ulimit -v`` / ``ulimit -f`` in the
subprocess: tests/robustness/test_resources.py).
"""
from __future__ import annotations

import os
import sys


def _install(fault: str) -> None:
    if fault in ("gl-out-of-memory", "gl-error"):
        import moderngl

        message = ("GL_OUT_OF_MEMORY: cannot allocate the texture" if fault == "gl-out-of-memory"
                   else "the framebuffer is not complete")

        def texture(self, *args, **kwargs):
            raise moderngl.Error(message)

        moderngl.Context.texture = texture
    elif fault == "bug":
        import scenes.loader

        def translate(*args, **kwargs):
            return 1 / 0

        scenes.loader.translate = translate
    else:
        raise SystemExit(f"fault_cli: unknown fault {fault!r}")


def main() -> None:
    fault, args = sys.argv[1], sys.argv[2:]
    _install(fault)
    from ssgi import main as ssgi_main

    ssgi_main(args)  # exits through os._exit, as the real command does


if __name__ == "__main__":
    main()
    os._exit(0)

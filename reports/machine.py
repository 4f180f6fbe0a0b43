"""What machine produced a number: benchmarks and reports record it."""
from __future__ import annotations

import os
import platform


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe(with_gl: bool = True) -> dict:
    info = {"cpu": cpu_model(), "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version()}
    if with_gl:
        try:
            from renderer.context import info as gl_info

            gl = gl_info()
            info.update(gl_renderer=gl.get("GL_RENDERER"), gl_version=gl.get("GL_VERSION"))
        except Exception as exc:  # noqa: BLE001 - the description must not fail the run
            info.update(gl_renderer=f"unavailable ({type(exc).__name__})", gl_version=None)
    try:
        from scenes.mitsuba_variant import choose_variant

        info["mitsuba_variant"] = choose_variant()
    except Exception:  # noqa: BLE001
        info["mitsuba_variant"] = None
    return info

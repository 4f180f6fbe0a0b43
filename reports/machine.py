"""What machine produced a number: benchmarks and reports record it."""
from __future__ import annotations

import os
import platform


def _cpuinfo(field: str) -> str | None:
    """The first ``field`` line's value in Linux's /proc/cpuinfo; None where there is none."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith(field):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def cpu_model() -> str:
    return _cpuinfo("model name") or platform.processor() or platform.machine()


#: The CPU's vector instructions a record names (Linux's /proc/cpuinfo flags): two machines of
#: one model string ("AMD EPYC" in a VM) may differ here, and what is compiled for the host
#: (Dr.Jit's kernels, llvmpipe's shaders) with them. The pixel-centre references once differed
#: between two such machines, one of them with AVX-512 (groundtruth.footprint.CENTRE_SQUARE).
SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512dq", "avx512vl")


def simd() -> str | None:
    """The :data:`SIMD_FLAGS` the CPU has, space-separated in that order ("" for none of them);
    None where the flags cannot be read (not Linux)."""
    flags = _cpuinfo("flags")
    if flags is None:
        return None
    have = set(flags.split())
    return " ".join(f for f in SIMD_FLAGS if f in have)


def describe(with_gl: bool = True) -> dict:
    info = {"cpu": cpu_model(), "simd": simd(), "cores": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version()}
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

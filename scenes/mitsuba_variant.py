"""Choosing the Mitsuba variant once per process.

``llvm_ad_rgb`` by default, ``cuda_ad_rgb`` when a CUDA GPU is usable, ``scalar_rgb`` as the
fallback with a warning that says why. Dr.Jit 1.5 aborts the process inside LLVM 15 ("Cannot
select ... fminimum"), which no ``try`` can catch, so the LLVM version is checked *before* the
variant is used. ``SSGI_VARIANT`` overrides the choice.
"""
from __future__ import annotations

import functools
import os
import warnings

from .errors import InputError

SUPPORTED_VARIANTS = ("llvm_ad_rgb", "cuda_ad_rgb", "scalar_rgb")
MIN_LLVM_MAJOR = 16  # Dr.Jit 1.5 needs the fminimum intrinsic that LLVM 15 cannot select


class VariantWarning(UserWarning):
    """The preferred Mitsuba variant is not usable and a slower one is used."""


def _llvm_problem() -> str | None:
    import drjit as dr

    if not dr.has_backend(dr.JitBackend.LLVM):
        return "Dr.Jit found no libLLVM (install Debian's libllvm19 or set DRJIT_LIBLLVM_PATH)"
    major = dr.detail.llvm_version()[0]
    if major < MIN_LLVM_MAJOR:
        return (f"Dr.Jit loaded LLVM {major}, which crashes Dr.Jit 1.5; LLVM >= {MIN_LLVM_MAJOR} "
                "is needed (install Debian's libllvm19)")
    return None


def _cuda_usable() -> bool:
    import drjit as dr

    try:
        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # noqa: BLE001 - probing a driver; any failure means "no CUDA"
        return False


@functools.cache
def choose_variant() -> str:
    """The variant this process uses (decided once)."""
    forced = os.environ.get("SSGI_VARIANT")
    if forced:
        if forced not in SUPPORTED_VARIANTS:
            raise InputError(f"SSGI_VARIANT must be one of {', '.join(SUPPORTED_VARIANTS)}; "
                             f"got {forced!r}")
        # A forced variant this machine cannot run is bad input: CUDA's had been an internal
        # error at the first render, LLVM 15's an abort inside LLVM that no try can catch.
        if forced == "cuda_ad_rgb" and not _cuda_usable():
            raise InputError("SSGI_VARIANT=cuda_ad_rgb needs a CUDA device Dr.Jit can use; "
                             "none is usable here (unset SSGI_VARIANT to choose by itself)")
        problem = _llvm_problem() if forced == "llvm_ad_rgb" else None
        if problem is not None:
            raise InputError(f"SSGI_VARIANT=llvm_ad_rgb cannot run here: {problem}")
        return forced
    if _cuda_usable():
        return "cuda_ad_rgb"
    problem = _llvm_problem()
    if problem is None:
        return "llvm_ad_rgb"
    warnings.warn(f"using scalar_rgb (slow): {problem}", VariantWarning, stacklevel=2)
    return "scalar_rgb"


def mitsuba():
    """The ``mitsuba`` module with the chosen variant set."""
    import mitsuba as mi

    variant = choose_variant()
    if mi.variant() != variant:
        mi.set_variant(variant)
    return mi

"""Rendering one component of one scene as K independent passes, with per-pixel statistics.

Each pass renders ``spp / K`` samples per pixel with its own seed; the reference is the mean of
the passes and its variance estimate is the variance *of that mean*: the sample variance across
passes (ddof=1) divided by K, per pixel and channel. The built-in scenes use a box
reconstruction filter, so pixels are independent and this is an honest per-pixel error bar.
Aggregate ``indirect1`` layers are summed inside each pass before the statistics.

The footprint (:mod:`groundtruth.footprint`) decides where the camera rays cross each pixel:
``area`` renders through the scene's own sensor, ``centre`` through pixel centres.
"""
from __future__ import annotations

import hashlib
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from scenes.errors import InputError
from scenes.model import FLOAT32_MAX
from scenes.registry import method_radius

from . import footprint as footprints
from . import integrators, layers, spp_plan
from .samples import DEFAULT_PASSES, DEFAULT_SPP  # noqa: F401 - DEFAULT_SPP re-exported

MAX_SPP = 1 << 20
MAX_SEED = (1 << 31) - 1
#: Lanes of one JIT wavefront (pixels x samples of one pass); Dr.Jit's limit is 2**32.
MAX_PASS_SAMPLES = 1 << 31
#: Host memory the per-layer statistics may take (float64 mean and M2 plus float32 outputs).
MAX_STATISTICS_BYTES = 8 << 30


@dataclass(frozen=True)
class RenderSettings:
    component: str
    spp: int  # total, = passes * spp_per_pass
    passes: int
    seed: int
    params: dict  # the component's own parameters (radius, max_depth, depth_tolerance)
    footprint: str  # "centre" | "area" (groundtruth.footprint)
    #: where ``spp`` came from (groundtruth.spp_plan FROM_*); not part of the cache key
    spp_from: str = spp_plan.FROM_DEFAULT

    @property
    def spp_per_pass(self) -> int:
        return self.spp // self.passes


def settings(loaded, component: str, *, spp=None, seed=0, passes=None, method_params=None,
             max_depth=None, footprint=None) -> RenderSettings:
    """Validate the request and fix every number that goes into the render and the cache key.
    ``spp`` None: the library's sample plan where it applies (:mod:`groundtruth.spp_plan`: a
    built-in scene at its own parameters, film, radius and passes, pixel centres), else
    :data:`DEFAULT_SPP`; ``spp_from`` says which."""
    layers.check_component(component)
    footprint = footprints.check_footprint(
        footprints.DEFAULT_FOOTPRINT if footprint is None else footprint)
    passes = DEFAULT_PASSES if passes is None else passes
    if not isinstance(passes, int) or isinstance(passes, bool) or not 2 <= passes <= 1024:
        raise InputError(f"passes must be a whole number in 2..1024 (the variance needs two); "
                         f"got {passes!r}")
    params = component_params(loaded, component, method_params, max_depth)
    if spp is None:
        # The plan was measured at the scene's own parameters and the default passes only.
        plan = spp_plan.planned(loaded, component, footprint) if passes == DEFAULT_PASSES else None
        if plan is not None and params != component_params(loaded, component):
            plan = None
        spp, spp_from = ((DEFAULT_SPP[component], spp_plan.FROM_DEFAULT) if plan is None
                         else (plan.spp, spp_plan.FROM_PLAN))
    else:
        spp_from = spp_plan.FROM_GIVEN
    if not isinstance(spp, int) or isinstance(spp, bool) or not 1 <= spp <= MAX_SPP:
        raise InputError(f"spp must be a whole number in 1..{MAX_SPP}; got {spp!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed must be a whole number in 0..{MAX_SEED} (it is stored as a "
                         f"32-bit EXR attribute); got {seed!r}")
    per_pass = rendered_spp(loaded, spp, passes) // passes
    w, h = loaded.resolution
    if w * h * per_pass > MAX_PASS_SAMPLES:
        raise InputError(f"{w}x{h} pixels x {per_pass} spp per pass exceeds {MAX_PASS_SAMPLES} "
                         "samples per pass; lower --spp or the resolution")
    need = w * h * 3 * len(layers.layer_names(component)) * (8 + 8 + 4 + 4)
    if need > MAX_STATISTICS_BYTES:
        raise InputError(f"{component} at {w}x{h} needs {need / 2**30:.1f} GiB for its layer "
                         f"statistics (limit {MAX_STATISTICS_BYTES / 2**30:.0f} GiB); "
                         "lower the resolution")
    return RenderSettings(component, per_pass * passes, passes, seed, params, footprint,
                          spp_from)


def rendered_spp(loaded, spp: int, passes: int = DEFAULT_PASSES) -> int:
    """The samples per pixel a request for ``spp`` renders, and so records: rounded up to equal
    passes of a count the scene's sampler takes as it is (a multijitter pass of 32 renders 35)."""
    return passes * loaded.sample_count(-(-spp // passes))


#: The components a radius shapes (the near field); ``full`` and ``direct`` take none.
RADIUS_COMPONENTS = ("ao", "indirect1", "env")


def component_params(loaded, component, method_params=None, max_depth=None) -> dict:
    """Only the parameters that change this component's image (so they key the cache)."""
    given = dict(method_params or {})
    unknown = set(given) - {"radius"}
    if unknown:
        raise InputError(f"unknown method parameter(s) {', '.join(sorted(unknown))}; "
                         "the references take: radius")
    # The camera's view of the emitters (Mitsuba's hide_emitters), in the key only where set so
    # that every other scene keeps its entries
    hidden = {"hide_emitters": True} if getattr(loaded.data, "hide_emitters", False) else {}
    if component == "full":
        depth = max_depth if max_depth is not None else loaded.data.max_depth
        depth = 8 if depth is None else depth
        if not isinstance(depth, int) or isinstance(depth, bool) or not (depth == -1 or depth >= 1):
            raise InputError(f"max_depth must be -1 (unlimited) or >= 1; got {depth!r}")
        return {"max_depth": int(depth), **hidden}
    if component == "direct":
        return hidden
    radius = given["radius"] if "radius" in given else method_radius(loaded.source.info,
                                                                      loaded.data)
    try:
        radius = float(radius)
    except (TypeError, ValueError):
        raise InputError(f"radius must be a number; got {radius!r}") from None
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius must be finite and > 0; got {radius!r}")
    if radius > FLOAT32_MAX:  # Mitsuba's and the shaders' floats: inf there
        raise InputError(f"radius must fit a 32-bit float, at most {FLOAT32_MAX!r}; "
                         f"got {radius!r}")
    if component == "ao":
        return {"radius": radius}
    return {"radius": radius, "depth_tolerance": integrators.DEPTH_TOLERANCE}


def pass_seed(seed: int, k: int) -> int:
    """A 32-bit seed for pass k, distinct across (seed, k) pairs in practice."""
    digest = hashlib.sha256(f"ssgi-pass:{seed}:{k}".encode()).digest()
    return int.from_bytes(digest[:4], "little")


class SlowIntegratorWarning(UserWarning):
    """A Python integrator runs one sample at a time (scalar variant): expect it to be slow."""


def make_integrator(mi, s: RenderSettings, near_clip: float = 0.0):
    integrators.register(mi)
    if s.component in ("ao", "indirect1", "env") and mi.variant().startswith("scalar"):
        # Mitsuba logs its own warning about this to *stdout*, which would corrupt --json.
        logger = mi.logger()
        level = logger.log_level()
        logger.set_log_level(mi.LogLevel.Error)
        try:
            integrator = _make(mi, s, near_clip)
        finally:
            logger.set_log_level(level)
        warnings.warn(f"{mi.variant()} runs the Python '{s.component}' integrator one sample at "
                      "a time (measured: some 200-400x slower than llvm_ad_rgb)",
                      SlowIntegratorWarning, stacklevel=3)
        return integrator
    return _make(mi, s, near_clip)


def _make(mi, s: RenderSettings, near_clip: float):
    hide = bool(s.params.get("hide_emitters", False))
    if s.component == "full":
        return mi.load_dict({"type": "path", "max_depth": s.params["max_depth"],
                             "hide_emitters": hide})
    if s.component == "direct":
        # path with max_depth=2: emission seen by the camera + at the first hit emitter sampling
        # and BSDF sampling of emitters, MIS-combined (see groundtruth/__init__.py).
        return mi.load_dict({"type": "path", "max_depth": 2, "hide_emitters": hide})
    if s.component == "ao":
        return mi.load_dict({"type": integrators.AO_NAME, "radius": s.params["radius"]})
    if s.component == "env":
        return mi.load_dict({"type": integrators.ENV_NAME, "radius": s.params["radius"],
                             "depth_tolerance": s.params["depth_tolerance"],
                             "near_clip": float(near_clip)})
    return mi.load_dict({"type": integrators.INDIRECT1_NAME, "radius": s.params["radius"],
                         "depth_tolerance": s.params["depth_tolerance"],
                         "near_clip": float(near_clip)})


def _split(component: str, img: np.ndarray) -> dict[str, np.ndarray]:
    """One pass's developed film -> {layer: (H, W, 3) float64}."""
    # The film develops RGB (+ alpha for an rgba film) followed by the AOVs, in order.
    if component in ("full", "direct"):
        return {component: img[..., :3]}
    if component == "ao":
        ao = img[..., -1:]
        return {"ao": np.repeat(ao, 3, axis=2)}
    if component == "env":
        n = len(layers.ENV_LAYERS)
        parts = img[..., -3 * n:].reshape(img.shape[0], img.shape[1], n, 3)
        return {name: parts[:, :, i] for i, name in enumerate(layers.ENV_LAYERS)}
    k, ks = len(layers.ELEMENTARY), len(layers.SCREEN_ELEMENTARY)
    parts = img[..., -3 * (k + ks):].reshape(img.shape[0], img.shape[1], k + ks, 3)
    partition, screen = parts[:, :, :k], parts[:, :, k:]
    out = {}
    for name in layers.indirect1_names():
        idx = layers.screen_members(name)
        src, idx = (partition, layers.members(name)) if idx is None else (screen, idx)
        out[name] = src[:, :, list(idx), :].sum(axis=2)
    return out


@dataclass
class Rendered:
    means: dict[str, np.ndarray]  # (H, W, 3) float32
    variances: dict[str, np.ndarray]  # of the mean, (H, W, 3) float32
    seconds: float
    variant: str


def render(loaded, s: RenderSettings, *, progress: Callable[[int, int], None] | None = None
           ) -> Rendered:
    """Render ``s.passes`` passes and return per-layer means and variances of the mean."""
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    integrator = make_integrator(mi, s, loaded.data.camera.near)
    scene = loaded.mitsuba  # once: the passes render one mi.Scene, even if it is released
    sensor = footprints.render_sensor(loaded, s.footprint)
    mean: dict[str, np.ndarray] = {}
    m2: dict[str, np.ndarray] = {}
    start = time.perf_counter()
    for k in range(s.passes):
        img = np.asarray(mi.render(scene, integrator=integrator, sensor=sensor,
                                   seed=pass_seed(s.seed, k), spp=s.spp_per_pass),
                         dtype=np.float64)
        for name, x in _split(s.component, img).items():
            if k == 0:  # Welford's update, float64
                mean[name], m2[name] = x.copy(), np.zeros_like(x)
                continue
            delta = x - mean[name]
            mean[name] += delta / (k + 1)
            m2[name] += delta * (x - mean[name])
        if progress is not None:
            progress(k + 1, s.passes)
    seconds = time.perf_counter() - start
    K = s.passes
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is checked right below
        means = {n: v.astype(np.float32) for n, v in mean.items()}
        variances = {n: (m2[n] / (K - 1) / K).astype(np.float32) for n in mean}
    # Variances too: the cache refuses a non-finite variance on read, so writing one would make
    # the entry re-render on every use.
    for kind, table in (("mean", means), ("variance", variances)):
        for n, v in table.items():
            if not np.isfinite(v).all():
                bad = int((~np.isfinite(v)).sum())
                raise RenderOverflowError(
                    f"{loaded.source.path}: the {s.component} reference overflows float32 "
                    f"({bad} non-finite {kind} values in layer {n}): the scene's light is too "
                    "strong or too concentrated for the statistics; scale its emitters down")
    return Rendered(means, variances, seconds, mi.variant())


class RenderOverflowError(InputError):
    """A render whose values (or their variance) do not fit float32: caused by the scene's
    numbers, so bad input (exit code 2) with one line naming the file, never a traceback."""

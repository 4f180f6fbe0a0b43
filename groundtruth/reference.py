"""``get_reference``: a cached Mitsuba reference of one component of one scene."""
from __future__ import annotations

import datetime
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenes.errors import InputError

from . import exr, layers, render
from .cache import CACHE_FORMAT_VERSION, Cache, CacheWarning, cache_key, key_fields

#: Header fields every entry carries (``ssgi:<field>`` in the EXR).
META_FIELDS = ("key", "cache_format", "scene", "scene_path", "scene_hash", "component",
               "width", "height", "spp", "spp_per_pass", "seed", "passes", "method_params",
               "variant", "variant_family", "mitsuba_version", "drjit_version",
               "render_seconds", "samples_per_second", "created", "layers")


@dataclass
class Reference:
    """A loaded reference: per-layer mean and variance-of-the-mean images, and metadata."""

    path: Path
    meta: dict
    cache_hit: bool
    _means: dict = field(repr=False)
    _variances: dict = field(repr=False)
    load_seconds: float = 0.0

    def __post_init__(self):
        for table in (self._means, self._variances):
            for image in table.values():
                image.flags.writeable = False  # shared by every caller: copy to modify

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._means)

    @property
    def component(self) -> str:
        return self.meta["component"]

    @property
    def render_seconds(self) -> float:
        return float(self.meta["render_seconds"])

    @property
    def samples_per_second(self) -> float:
        return float(self.meta["samples_per_second"])

    @property
    def resolution(self) -> tuple[int, int]:
        return int(self.meta["width"]), int(self.meta["height"])

    def _get(self, table, name):
        if name not in table:
            raise InputError(f"reference {self.component} has no layer {name!r}; it has: "
                             f"{', '.join(self.names)}")
        return table[name]

    def layer(self, name: str | None = None) -> np.ndarray:
        """Mean radiance (or AO) of layer ``name`` (default: the component), (H, W, 3) float32."""
        return self._get(self._means, name or self.component)

    def variance(self, name: str | None = None) -> np.ndarray:
        """Variance of the mean of layer ``name``, (H, W, 3) float32."""
        return self._get(self._variances, name or self.component)

    def std_error(self, name: str | None = None) -> np.ndarray:
        return np.sqrt(self.variance(name))


def _load_scene(spec_or_loaded, resolution, parameters):
    import scenes

    if isinstance(spec_or_loaded, scenes.LoadedScene):
        loaded = spec_or_loaded
        same_res = resolution is None or tuple(resolution) == loaded.resolution
        same_par = not parameters or all(loaded.parameters.get(k) == str(v)
                                         for k, v in parameters.items())
        if same_res and same_par:
            return loaded
        merged = {**loaded.parameters, **(parameters or {})}
        return scenes.load(loaded.source, resolution=resolution or loaded.resolution,
                           parameters=merged)
    return scenes.load(spec_or_loaded, resolution=resolution, parameters=parameters)


def _mismatch(meta: dict, expected: dict) -> str | None:
    for name, want in expected.items():
        have = meta.get(name)
        if isinstance(want, dict):
            same = isinstance(have, dict) and have == want
        else:
            same = have == want
        if not same:
            return f"header {name}={have!r}, expected {want!r}"
    return None


def get_reference(spec_or_loaded, component: str, *, resolution=None, parameters=None,
                  spp: int | None = None, seed: int = 0, passes: int | None = None,
                  method_params: dict | None = None, max_depth: int | None = None,
                  cache_dir=None, force: bool = False, progress=None) -> Reference:
    """The reference of ``component`` for a scene, from the cache or rendered now.

    ``spec_or_loaded`` is a built-in scene name, a Mitsuba XML path or a
    :class:`scenes.LoadedScene`. ``spp`` defaults to :data:`DEFAULT_SPP` per component and is
    rounded up to a multiple of ``passes`` (default 8). ``method_params`` may set ``radius``
    (default: the scene's ``method_params['radius']``, else :data:`DEFAULT_RADIUS`); ``max_depth``
    overrides the scene integrator's for ``full``. ``force`` re-renders even on a valid entry.
    ``progress(done, total)`` is called after each pass.
    """
    cache = Cache(cache_dir)  # refuse an unwritable cache before any work
    layers.check_component(component)
    loaded = _load_scene(spec_or_loaded, resolution, parameters)
    s = render.settings(loaded, component, spp=spp, seed=seed, passes=passes,
                        method_params=method_params, max_depth=max_depth)
    from scenes.mitsuba_variant import choose_variant

    variant = choose_variant()
    fields = key_fields(loaded.content_hash, s, variant)
    key = cache_key(fields)
    path = cache.entry(key)
    w, h = loaded.resolution
    expected = {"key": key, **fields, "width": w, "height": h}
    with cache.locked(key):
        if path.exists() and not force:
            t0 = time.perf_counter()
            problem = None
            try:
                means, variances, meta = exr.read(path, META_FIELDS)
                problem = _mismatch(meta, expected)
                if problem is None and next(iter(means.values())).shape != (h, w, 3):
                    problem = "image size differs from the header"
            except exr.ExrError as exc:
                problem = str(exc)
            if problem is None:
                return Reference(path, meta, True, means, variances,
                                 load_seconds=time.perf_counter() - t0)
            warnings.warn(f"cache entry {path} is unusable ({problem}); re-rendering",
                          CacheWarning, stacklevel=2)
        out = render.render(loaded, s, progress=progress)
        meta = _metadata(loaded, s, fields, key, out)
        exr.write(path, out.means, out.variances, meta)
    return Reference(path, meta, False, out.means, out.variances)


def _metadata(loaded, s, fields, key, out) -> dict:
    import drjit as dr

    w, h = loaded.resolution
    samples = w * h * s.spp
    return {"key": key, **fields, "scene": loaded.name, "scene_path": str(loaded.source.path),
            "width": w, "height": h, "spp_per_pass": s.spp_per_pass, "variant": out.variant,
            "drjit_version": dr.__version__, "render_seconds": float(out.seconds),
            "samples_per_second": float(samples / max(out.seconds, 1e-9)),
            "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "layers": list(out.means)}


__all__ = ["Reference", "get_reference", "CacheWarning", "CACHE_FORMAT_VERSION", "META_FIELDS"]

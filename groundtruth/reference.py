"""``get_reference``: a cached Mitsuba reference of one component of one scene."""
from __future__ import annotations

import contextvars
import datetime
import errno
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenes import atomic
from scenes.errors import InputError

from . import exr, layers, render
from .footprint import check_footprint
from .cache import CACHE_FORMAT_VERSION, Cache, CacheWarning, cache_key, key_fields

#: Header fields every entry carries (``ssgi:<field>`` in the EXR).
META_FIELDS = ("key", "cache_format", "scene", "scene_path", "scene_hash", "component",
               "integrator_version", "width", "height", "spp", "spp_per_pass", "seed", "passes", "footprint",
               "method_params",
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
    def footprint(self) -> str:
        return self.meta["footprint"]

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


@dataclass(frozen=True)
class Prepared:
    """A validated reference request: everything that fixes its cache entry, before any work."""

    loaded: object  # scenes.LoadedScene
    settings: render.RenderSettings
    fields: dict
    key: str
    cache: Cache

    @property
    def path(self) -> Path:
        return self.cache.entry(self.key)

    @property
    def expected(self) -> dict:
        w, h = self.loaded.resolution
        return {"key": self.key, **self.fields, "width": w, "height": h}


def prepare(spec_or_loaded, component: str, *, resolution=None, parameters=None,
            spp: int | None = None, seed: int = 0, passes: int | None = None,
            method_params: dict | None = None, max_depth: int | None = None,
            footprint: str | None = None, cache_dir=None) -> Prepared:
    """Validate a request and fix its key (arguments as for :func:`get_reference`)."""
    cache = Cache(cache_dir)  # refuse an unwritable cache before any work
    layers.check_component(component)
    if footprint is not None:
        check_footprint(footprint)  # before the scene loads: bad input first
    loaded = _load_scene(spec_or_loaded, resolution, parameters)
    s = render.settings(loaded, component, spp=spp, seed=seed, passes=passes,
                        method_params=method_params, max_depth=max_depth, footprint=footprint)
    from scenes.mitsuba_variant import choose_variant

    fields = key_fields(loaded.content_hash, s, choose_variant())
    return Prepared(loaded, s, fields, cache_key(fields), cache)


#: Decoded entries by file identity (path, inode, size, modification time): a report reads each
#: reference several times (every method of its component, the budget's other footprint). An
#: entry rewritten or replaced is another identity, so it is read again; the images are
#: read-only (Reference), so no caller can change what the next one gets.
_DECODED: dict = {}
DECODED_ENTRIES = 24


def _read_entry(path: Path, memo: bool):
    try:
        st = os.stat(path)
    except OSError:
        memo = False  # exr.read says why
    if not memo:
        return exr.read(path, META_FIELDS)
    key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    if key not in _DECODED:
        if len(_DECODED) >= DECODED_ENTRIES:
            _DECODED.pop(next(iter(_DECODED)))
        _DECODED[key] = exr.read(path, META_FIELDS)
    means, variances, meta = _DECODED[key]
    return dict(means), dict(variances), dict(meta)


def _read_checked(p: Prepared, path: Path, *, memo: bool = True):
    """(Reference, None) for a complete entry matching ``p`` field by field, else (None, why).
    ``memo``: reuse this process's decoding of the same file (never for a temporary, which is
    checked once and renamed)."""
    t0 = time.perf_counter()
    w, h = p.loaded.resolution
    try:
        means, variances, meta = _read_entry(path, memo)
    except exr.ExrError as exc:
        return None, str(exc)
    problem = _mismatch(meta, p.expected)
    if problem is None and next(iter(means.values())).shape != (h, w, 3):
        problem = "image size differs from the header"
    if problem is not None:
        return None, problem
    return Reference(p.path, meta, True, means, variances,
                     load_seconds=time.perf_counter() - t0), None


def lookup(p: Prepared, *, stacklevel: int = 2) -> Reference | None:
    """The valid cache entry of ``p`` (call with ``p.cache.locked(p.key)`` held), else None
    (an unusable entry is reported with a :class:`CacheWarning`)."""
    if not p.path.exists():
        return None
    ref, problem = _read_checked(p, p.path)
    if ref is None:
        warnings.warn(f"cache entry {p.path} is unusable ({problem}); re-rendering",
                      CacheWarning, stacklevel=stacklevel + 1)
    return ref


def store_exr_bytes(p: Prepared, data: bytes) -> Reference:
    """Put an entry rendered elsewhere (:func:`render_exr_bytes`) into the cache: written to a
    temporary, read back and checked against ``p`` field by field, then renamed into place,
    so an entry that is incomplete or of another request never reaches the cache."""
    checked = []

    def check(tmp: Path) -> None:
        ref, problem = _read_checked(p, tmp, memo=False)
        if ref is None:
            raise RuntimeError(f"the {p.settings.component} reference of {p.loaded.name} "
                               f"that came back is unusable ({problem})")
        checked.append(ref)

    with p.cache.locked(p.key):
        p.cache.require_writable(f"the {p.settings.component} reference of {p.loaded.name}")
        atomic.write_bytes(p.path, data, check=check)
    ref = checked[0]
    ref.path, ref.cache_hit, ref.load_seconds = p.path, False, 0.0
    return ref


def render_exr_bytes(p: Prepared, progress=None) -> bytes:
    """Render ``p`` and return its complete cache entry as EXR bytes (what a worker sends back:
    ZIP-compressed, with the metadata, and no cache or shared folder needed)."""
    import tempfile

    out = render.render(p.loaded, p.settings, progress=progress)
    meta = _metadata(p.loaded, p.settings, p.fields, p.key, out)
    with tempfile.TemporaryDirectory(prefix="ssgi-ref-") as tmp:
        path = Path(tmp) / f"{p.key}.exr"
        exr.write(path, out.means, out.variances, meta)
        return path.read_bytes()


#: Key -> Reference (or the exception its render raised), resolved ahead by the task layer
#: (:mod:`groundtruth.tasks`); :func:`get_reference` serves these before it looks at the cache.
_PROVIDED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("ssgi_provided",
                                                                        default=None)


@contextmanager
def provided(table: dict):
    """Within the block, :func:`get_reference` answers the keys of ``table`` from it."""
    token = _PROVIDED.set(table)
    try:
        yield table
    finally:
        _PROVIDED.reset(token)


def get_reference(spec_or_loaded, component: str, *, resolution=None, parameters=None,
                  spp: int | None = None, seed: int = 0, passes: int | None = None,
                  method_params: dict | None = None, max_depth: int | None = None,
                  footprint: str | None = None, cache_dir=None, force: bool = False,
                  progress=None) -> Reference:
    """The reference of ``component`` for a scene, from the cache or rendered now.

    ``spec_or_loaded`` is a built-in scene name, a Mitsuba XML path or a
    :class:`scenes.LoadedScene`. ``spp`` defaults to the library's sample plan where it
    applies (:mod:`groundtruth.spp_plan`), else :data:`DEFAULT_SPP` per component, and is
    rounded up to a multiple of ``passes`` (default 8). ``method_params`` may set ``radius``
    (default: the scene's ``method_params['radius']``, else :data:`DEFAULT_RADIUS`); ``max_depth``
    overrides the scene integrator's for ``full``. ``footprint`` is ``"centre"`` (rays through
    pixel centres, what a rasterizer samples) or ``"area"`` (the box-filtered pixel; the
    default, :data:`groundtruth.footprint.DEFAULT_FOOTPRINT`); it keys the cache and is in the
    header. ``force`` re-renders even on a valid entry.
    ``progress(done, total)`` is called after each pass.
    """
    p = prepare(spec_or_loaded, component, resolution=resolution, parameters=parameters,
                spp=spp, seed=seed, passes=passes, method_params=method_params,
                max_depth=max_depth, footprint=footprint, cache_dir=cache_dir)
    return get_prepared(p, force=force, progress=progress, _stacklevel=3)


def get_prepared(p: Prepared, *, force: bool = False, progress=None,
                 _stacklevel: int = 2) -> Reference:
    """:func:`get_reference` of a prepared request: what the task layer resolved ahead
    (:func:`provided`), else the valid cache entry, else rendered now under the key's lock."""
    table = _PROVIDED.get()
    if table is not None and not force and p.key in table:
        found = table[p.key]
        if isinstance(found, BaseException):
            raise found
        return found
    with p.cache.locked(p.key):
        if not force:
            ref = lookup(p, stacklevel=_stacklevel + 1)
            if ref is not None:
                return ref
        p.cache.require_writable(f"the {p.settings.component} reference of {p.loaded.name}")
        out = render.render(p.loaded, p.settings, progress=progress)
        meta = _metadata(p.loaded, p.settings, p.fields, p.key, out)
        exr.write(p.path, out.means, out.variances, meta, check=lambda tmp: _check_written(p, tmp))
    return Reference(p.path, meta, False, out.means, out.variances)


def _check_written(p: Prepared, tmp: Path) -> None:
    """The entry just written reads back complete and matching its key, field by field, or it
    never reaches the cache."""
    ref, problem = _read_checked(p, tmp, memo=False)
    if ref is None:
        raise atomic.WriteError(errno.EIO, f"cannot write {p.path}: the entry reads back unusable "
                                   f"({problem})", str(p.path))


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


__all__ = ["Reference", "get_reference", "Prepared", "prepare", "get_prepared", "lookup",
           "provided",
           "render_exr_bytes", "store_exr_bytes", "CacheWarning", "CACHE_FORMAT_VERSION", "META_FIELDS"]
